//! The history-free contact law of [`crate::contacts::respond`] for four
//! contacts at once, one per lane of a four-lane vector (`lanes.rs`), as
//! [`crate::beam_lanes`] does for the beams.
//!
//! Why: a contact's law is short, but it holds four square roots (the
//! distance, the Hertz prefactor's sqrt(R_eff), the force's sqrt(xi), the
//! slip speed; a fifth under damping ratios) and six divisions (the unit
//! normal's three, the reduced radius and mass, the friction's direction).
//! One contact at a time they queue on the one divider of a core (31 % of
//! the scalar phase's samples sat right after them); four in the lanes of
//! a register share each of its operations (BENCHMARKS.md, "The contact
//! law in lanes").
//!
//! Why it gives the same bits: every lane performs the IEEE 754 operations
//! of the scalar law in the scalar law's order, each rounded once
//! (nalgebra's orders as `lanes.rs` states them; `Vec3 / f64` divides each
//! component), and the law's two branches become lane selections: where
//! the slip speed is zero the tangential force is the scalar law's zero
//! vector, and the friction cap is `f64::min`'s (`Lane::min`; of its two
//! operands neither is ever negative or a negative zero, so the choice it
//! leaves open never arises). A lane whose pair does not overlap beyond its
//! initial overlap, or whose centres coincide, is flagged in
//! `Pair4::ok`: its contact is evaluated by the scalar law instead.
//!
//! [`respond_block`] is the public entry for tests: four contacts on a
//! chosen [`BeamPath`], each either from the lanes (bit for bit the scalar
//! law) or from the scalar law.

use crate::contacts::{self, Body, ContactList, Neighbour, PairResponse};
use crate::exec::BeamPath;
use crate::lanes::{F4, Lane, V3};
use crate::math::Vec3;
use crate::params::Damping;

/// Four particles as contacts see them, one per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Body4<L> {
    /// Centres \[m\].
    pub x: V3<L>,
    /// Velocities \[m/s\].
    pub v: V3<L>,
    /// Angular velocities (lab) \[rad/s\].
    pub omega: V3<L>,
    /// Radii \[m\].
    pub r: L,
    /// Masses \[kg\].
    pub m: L,
}

impl<L: Lane> Body4<L> {
    /// The particles `k` of the per-particle arrays, one per lane.
    #[inline(always)]
    pub fn gather(x: &[Vec3], v: &[Vec3], omega: &[Vec3], r: &[f64], m: &[f64], k: [usize; 4]) -> Self {
        Self {
            x: V3::gather(k.map(|k| &x[k])),
            v: V3::gather(k.map(|k| &v[k])),
            omega: V3::gather(k.map(|k| &omega[k])),
            r: L::from_array(k.map(|k| r[k])),
            m: L::from_array(k.map(|k| m[k])),
        }
    }
}

/// The responses of four contacts, one per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pair4<L: Lane> {
    /// Forces on the j sides \[N\].
    pub f_j: V3<L>,
    /// Torques on the i sides \[N m\].
    pub t_i: V3<L>,
    /// Torques on the j sides \[N m\].
    pub t_j: V3<L>,
    /// Elastic energies \[J\].
    pub energy: L,
    /// Dissipated powers \[W\].
    pub power: L,
    /// The lanes whose pairs overlap beyond their initial overlap, with
    /// distinct centres: only these lanes hold the scalar law's results.
    pub ok: L::Mask,
}

impl<L: Lane> Pair4<L> {
    /// The four lanes as the scalar law's [`PairResponse`]s (meaningful
    /// where `ok` holds).
    #[inline(always)]
    pub fn responses(&self) -> [PairResponse; 4] {
        let (f_j, t_i, t_j) = (self.f_j.lanes(), self.t_i.lanes(), self.t_j.lanes());
        let (energy, power) = (self.energy.to_array(), self.power.to_array());
        core::array::from_fn(|k| PairResponse {
            f_j: f_j[k],
            t_i: t_i[k],
            t_j: t_j[k],
            energy: energy[k],
            power: power[k],
        })
    }
}

/// [`contacts::respond`] for four contacts between `a` (the i sides) and
/// `b` (the j sides) with initial overlaps `xi0` \[m\], effective modulus
/// `e_star` \[Pa\], friction `mu` \[-\] and `damping`: the same operations
/// in the same order in every lane that [`Pair4::ok`] marks.
#[inline(always)]
pub(crate) fn respond4<L: Lane>(
    a: &Body4<L>,
    b: &Body4<L>,
    xi0: L,
    e_star: f64,
    mu: f64,
    damping: &Damping,
) -> Pair4<L> {
    let zero = L::splat(0.0);
    // contacts::kinematics
    let d = b.x - a.x;
    let dist = d.norm();
    let overlap = a.r + b.r - dist - xi0;
    let ok = L::and(overlap.gt(zero), dist.gt(zero));
    let n = V3 { x: d.x / dist, y: d.y / dist, z: d.z / dist };
    let dv = b.v - a.v;
    let (arm_i, arm_j) = (n.scale(a.r), n.scale(-b.r));
    let vc = dv + b.omega.cross(&arm_j) - a.omega.cross(&arm_i);
    let overlap_rate = -dv.dot(&n);
    let tangential_velocity = vc - n.scale(vc.dot(&n));
    let r_eff = a.r * b.r / (a.r + b.r);
    let m_eff = a.m * b.m / (a.m + b.m);
    // hertz::normal
    let k_h = L::splat(4.0 / 3.0 * e_star) * r_eff.sqrt();
    let sq = overlap.sqrt();
    let f_el = k_h * overlap * sq;
    let (f_d, gamma_t) = match *damping {
        Damping::Rate { gamma_n, gamma_t } => (L::splat(gamma_n) * m_eff * overlap_rate, L::splat(gamma_t) * m_eff),
        Damping::Ratio { zeta_n, zeta_t } => {
            let crit = L::splat(2.0) * (m_eff * L::splat(1.5) * k_h * sq).sqrt();
            (L::splat(zeta_n) * crit * overlap_rate, L::splat(zeta_t) * crit)
        }
        Damping::Viscoelastic { a, gamma_t } => {
            (L::splat(1.5 * a) * k_h * sq * overlap_rate, L::splat(gamma_t) * m_eff)
        }
    };
    let normal = (f_el + f_d).max(zero);
    // hertz::respond
    let vt = tangential_velocity.norm();
    let mag = (gamma_t * vt).min(L::splat(mu) * normal);
    let slipping = vt.gt(zero);
    let scaled = tangential_velocity.scale(-mag / vt);
    let tangential = V3 {
        x: L::select(slipping, scaled.x, zero),
        y: L::select(slipping, scaled.y, zero),
        z: L::select(slipping, scaled.z, zero),
    };
    let energy = L::splat(0.4) * f_el * overlap;
    let power = (normal - f_el) * overlap_rate - tangential.dot(&tangential_velocity);
    // contacts::pair
    Pair4 {
        f_j: n.scale(normal) + tangential,
        t_i: arm_i.cross(&-tangential),
        t_j: arm_j.cross(&tangential),
        energy,
        power,
        ok,
    }
}

/// Four contacts of the history-free law: the bodies on their i and j
/// sides and the pairs' initial overlaps \[m\].
#[derive(Clone, Copy, Debug)]
pub struct ContactInput {
    /// The particle on the i side.
    pub a: Body,
    /// The particle on the j side.
    pub b: Body,
    /// The pair's initial overlap \[m\].
    pub xi0: f64,
}

/// The law of all four contacts: effective modulus \[Pa\], friction \[-\]
/// and damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Effective modulus E* \[Pa\].
    pub e_star: f64,
    /// Friction coefficient mu \[-\].
    pub mu: f64,
    /// The damping's reading.
    pub damping: Damping,
}

#[inline(always)]
fn block<L: Lane>(c: &[ContactInput; 4], law: &ContactLaw) -> ([PairResponse; 4], [bool; 4]) {
    let body = |side: fn(&ContactInput) -> &Body| {
        let b = c.each_ref().map(side);
        Body4::<L> {
            x: V3::gather(b.map(|b| &b.x)),
            v: V3::gather(b.map(|b| &b.v)),
            omega: V3::gather(b.map(|b| &b.omega)),
            r: L::from_array(b.map(|b| b.r)),
            m: L::from_array(b.map(|b| b.m)),
        }
    };
    let xi0 = L::from_array(c.each_ref().map(|c| c.xi0));
    let l = respond4(&body(|c| &c.a), &body(|c| &c.b), xi0, law.e_star, law.mu, &law.damping);
    let (ok, lanes) = (L::bools(l.ok), l.responses());
    let scalar = |c: &ContactInput| contacts::respond(&c.a, &c.b, c.xi0, law.e_star, law.mu, &law.damping);
    (core::array::from_fn(|k| if ok[k] { lanes[k] } else { scalar(&c[k]) }), ok)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn block_avx2(c: &[ContactInput; 4], law: &ContactLaw) -> ([PairResponse; 4], [bool; 4]) {
    block::<crate::lanes::Y4>(c, law)
}

/// The four contacts `c` on `path`: their responses, bit for bit those of
/// [`contacts::respond`] on every path, and which of them came from the
/// lanes (none on [`BeamPath::Scalar`]).
pub fn respond_block(path: BeamPath, c: &[ContactInput; 4], law: &ContactLaw) -> ([PairResponse; 4], [bool; 4]) {
    match path {
        BeamPath::Scalar => (
            core::array::from_fn(|k| contacts::respond(&c[k].a, &c[k].b, c[k].xi0, law.e_star, law.mu, &law.damping)),
            [false; 4],
        ),
        BeamPath::Lanes => block::<F4>(c, law),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: an `Avx2` token exists only where the CPU has AVX2
        // (`Avx2::new_unchecked`'s contract).
        BeamPath::Avx2(_) => unsafe { block_avx2(c, law) },
        #[cfg(not(target_arch = "x86_64"))]
        BeamPath::Avx2(_) => block::<F4>(c, law),
    }
}

/// [`contacts::filter`] with the touch test of [`contacts::touches`] on
/// four list entries at a time in lanes: the same comparisons of the same
/// values (the squared distance in nalgebra's order, its square root
/// correctly rounded), so the same contacts in the same order; the entries
/// are written at the cursor as there, the remainder by the scalar test.
#[inline(always)]
fn filter_in<L: Lane>(
    positions: &[Vec3],
    radii: &[f64],
    list: &[Neighbour],
    out: &mut ContactList<'_>,
) -> Result<usize, usize> {
    // The three buffers at one length, so that a block's room is one test.
    let mut out = out.at_one_length();
    let cap = out.i.len();
    let mut n = 0;
    let zero = L::splat(0.0);
    // One length for both, so that a radius is read where its position was
    // (one bounds check for the two).
    let len = positions.len().min(radii.len());
    let (positions, radii) = (&positions[..len], &radii[..len]);
    let (blocks, rest) = list.as_chunks::<4>();
    for c in blocks {
        let i = [c[0].i as usize, c[1].i as usize, c[2].i as usize, c[3].i as usize];
        let j = [c[0].j as usize, c[1].j as usize, c[2].j as usize, c[3].j as usize];
        let x_i = V3::<L>::gather(i.map(|i| &positions[i]));
        let x_j = V3::<L>::gather(j.map(|j| &positions[j]));
        let reach = L::from_array(i.map(|i| radii[i])) + L::from_array(j.map(|j| radii[j]));
        let xi0 = L::from_array([c[0].xi0, c[1].xi0, c[2].xi0, c[3].xi0]);
        let d2 = (x_j - x_i).norm_squared();
        // touches: !(d2 >= reach^2 || (xi0 > 0 && reach - sqrt(d2) <= xi0)).
        // The two tests joined in the lanes, then one mask of bits.
        let apart = (reach * reach).le(d2);
        let held = L::and(xi0.gt(zero), (reach - d2.sqrt()).le(xi0));
        let miss = L::bits(L::or(apart, held));
        out.put4(&mut n, c, xi0, !miss & 15);
    }
    for c in rest {
        out.put(&mut n, c, contacts::touches(positions, radii, c));
    }
    if n > cap { Err(n) } else { Ok(n) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn filter_avx2(
    positions: &[Vec3],
    radii: &[f64],
    list: &[Neighbour],
    out: &mut ContactList<'_>,
) -> Result<usize, usize> {
    filter_in::<crate::lanes::Y4>(positions, radii, list, out)
}

/// [`contacts::filter`] on `path`: the same contacts in the same order on
/// every path (the count, or `Err(needed)` when the buffers are short).
pub fn filter(
    path: BeamPath,
    positions: &[Vec3],
    radii: &[f64],
    list: &[Neighbour],
    out: &mut ContactList<'_>,
) -> Result<usize, usize> {
    match path {
        BeamPath::Scalar => contacts::filter(positions, radii, list, out),
        BeamPath::Lanes => filter_in::<F4>(positions, radii, list, out),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: an `Avx2` token exists only where the CPU has AVX2
        // (`Avx2::new_unchecked`'s contract).
        BeamPath::Avx2(_) => unsafe { filter_avx2(positions, radii, list, out) },
        #[cfg(not(target_arch = "x86_64"))]
        BeamPath::Avx2(_) => filter_in::<F4>(positions, radii, list, out),
    }
}
