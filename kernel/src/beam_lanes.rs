//! The beam law of [`crate::beam::respond_rotated`] for four beams at once,
//! one per lane of a four-lane vector (`lanes.rs`; the lane paths of the
//! beam phase, issue 19).
//!
//! Why: the beam phase is the largest share of a step, and its arithmetic
//! is the same straight-line code for every intact beam in the common case
//! of small end rotations. Four beams in the lanes of a vector register do
//! that work in a quarter of the instructions.
//!
//! Why it gives the same bits: every lane performs exactly the IEEE 754
//! operations of the scalar law, in the same order, each rounded once
//! (nalgebra's orders included: `dot` is `(x x' + y y') + z z'`,
//! `norm_squared` is `0 + dot`, `norm` is its square root, `cross` is
//! `y z' - z y'`, ..., a vector times a scalar is `component * scalar`).
//! Element-wise vector add, multiply, divide and square root round exactly
//! as their scalar forms, and no multiply-add is fused. The lanes take
//! only the small-angle branches of the scalar law (both end bendings and
//! the twist: `c > 0 && s < 0.03 c`); a lane outside them is flagged in
//! the block's `ok` mask and its beam is evaluated by the scalar law instead, so
//! `atan2` and the degenerate cases stay scalar.
//!
//! [`respond_block`] is the public entry for tests: four beams on a chosen
//! [`BeamPath`], each either from the lanes (bit for bit the scalar law) or
//! from the scalar law.

use crate::beam::{self, BeamAxes, BeamConstants, BeamResponse};
use crate::breaking::Deformation;
use crate::exec::BeamPath;
use crate::lanes::{F4, Lane, V3};
use crate::math::{Rotation, Vec3};
use crate::params::{AngleRule, BreakingParams, CompressionRule, StrainRule};

/// The results of four beams, one per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lanes4<L: Lane> {
    /// Forces on the j ends \[N\].
    pub f_j: V3<L>,
    /// Torques on the i ends (lab frame) \[N m\].
    pub t_i: V3<L>,
    /// Torques on the j ends (lab frame) \[N m\].
    pub t_j: V3<L>,
    /// Elastic energies \[J\].
    pub energy: L,
    /// Axial strains \[-\].
    pub strain: L,
    /// End bending angles |theta_i| \[rad\].
    pub angle_i: L,
    /// End bending angles |theta_j| \[rad\].
    pub angle_j: L,
    /// Twists \[rad\].
    pub twist: L,
    /// End bending rotation vectors theta_i \[rad\].
    pub theta_i: V3<L>,
    /// End bending rotation vectors theta_j \[rad\].
    pub theta_j: V3<L>,
    /// (2 - Phi)/(4 + Phi) \[-\].
    pub coupling: L,
    /// The lanes whose beams took the small-angle branches everywhere:
    /// only these lanes hold the scalar law's results.
    pub ok: L::Mask,
}

impl<L: Lane> Lanes4<L> {
    /// The four lanes as the scalar law's [`BeamResponse`]s (meaningful
    /// where `ok` holds).
    #[inline(always)]
    pub fn responses(&self) -> [BeamResponse; 4] {
        let (f_j, t_i, t_j) = (self.f_j.lanes(), self.t_i.lanes(), self.t_j.lanes());
        let (theta_i, theta_j) = (self.theta_i.lanes(), self.theta_j.lanes());
        let (energy, strain, coupling) = (self.energy.to_array(), self.strain.to_array(), self.coupling.to_array());
        let (angle_i, angle_j, twist) = (self.angle_i.to_array(), self.angle_j.to_array(), self.twist.to_array());
        core::array::from_fn(|k| BeamResponse {
            f_j: f_j[k],
            t_i: t_i[k],
            t_j: t_j[k],
            energy: energy[k],
            deformation: Deformation {
                strain: strain[k],
                angle_i: angle_i[k],
                angle_j: angle_j[k],
                twist: twist[k],
                theta_i: theta_i[k],
                theta_j: theta_j[k],
                coupling: coupling[k],
            },
        })
    }
}

/// Four rotation matrices by columns, one per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rot4<L> {
    /// The lab images of the body axes.
    pub cols: [V3<L>; 3],
}

impl<L: Lane> Rot4<L> {
    /// The lanes `r[0]`..`r[3]`.
    #[inline(always)]
    pub fn gather(r: [&Rotation; 4]) -> Self {
        let col = |c: usize| V3::gather([&r[0].cols[c], &r[1].cols[c], &r[2].cols[c], &r[3].cols[c]]);
        Self { cols: [col(0), col(1), col(2)] }
    }

    /// R v as [`Rotation::apply`]: `(c0 v.x + c1 v.y) + c2 v.z`.
    #[inline(always)]
    fn apply(&self, v: &V3<L>) -> V3<L> {
        self.cols[0].scale(v.x) + self.cols[1].scale(v.y) + self.cols[2].scale(v.z)
    }
}

/// The constants of four beams, one per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Constants4<L> {
    l0: L,
    inv_l0: L,
    ka: L,
    k_own: L,
    k_cross: L,
    kt: L,
    coupling: L,
}

impl<L: Lane> Constants4<L> {
    /// The lanes `k[0]`..`k[3]`.
    #[inline(always)]
    pub fn gather(k: [&BeamConstants; 4]) -> Self {
        let f = |g: fn(&BeamConstants) -> f64| L::from_array([g(k[0]), g(k[1]), g(k[2]), g(k[3])]);
        Self {
            l0: f(|c| c.l0),
            inv_l0: f(|c| c.inv_l0),
            ka: f(|c| c.ka),
            k_own: f(|c| c.k_own),
            k_cross: f(|c| c.k_cross),
            kt: f(|c| c.kt),
            coupling: f(|c| c.coupling),
        }
    }
}

/// The small-angle branch of the scalar `EndBending` (crate::beam), with
/// the lanes that took it.
struct End4<L: Lane> {
    theta: V3<L>,
    angle: L,
    back: V3<L>,
    inv_one_plus_cos: L,
    ok: L::Mask,
}

impl<L: Lane> End4<L> {
    #[inline(always)]
    fn new(n: &V3<L>, m: &V3<L>) -> Self {
        let one = L::splat(1.0);
        let w = n.cross(m);
        let s = w.norm();
        let c = n.dot(m);
        let ok = L::and(c.gt(L::splat(0.0)), s.lt(L::splat(0.03) * c));
        let r = one / (c * (one + c));
        let inv_c = (one + c) * r;
        let t = s * inv_c;
        let t2 = t * t;
        let p = one
            - t2 * (L::splat(1.0 / 3.0)
                - t2 * (L::splat(1.0 / 5.0) - t2 * (L::splat(1.0 / 7.0) - t2 * L::splat(1.0 / 9.0))));
        Self { theta: w.scale(inv_c * p), angle: t * p, back: -w, inv_one_plus_cos: c * r, ok }
    }

    #[inline(always)]
    fn unbend(&self, v: &V3<L>) -> V3<L> {
        let wv = self.back.cross(v);
        *v + wv + self.back.cross(&wv).scale(self.inv_one_plus_cos)
    }
}

/// The small-angle branch of [`crate::math::signed_angle`], with the lanes
/// that took it.
#[inline(always)]
fn signed_angle4<L: Lane>(s: L, c: L) -> (L, L::Mask) {
    let one = L::splat(1.0);
    let a = s.abs();
    let ok = L::and(c.gt(L::splat(0.0)), a.lt(L::splat(0.03) * c));
    let t = a / c;
    let t2 = t * t;
    let angle = t
        * (one
            - t2 * (L::splat(1.0 / 3.0)
                - t2 * (L::splat(1.0 / 5.0) - t2 * (L::splat(1.0 / 7.0) - t2 * L::splat(1.0 / 9.0)))));
    (angle.neg_where(s.lt(L::splat(0.0))), ok)
}

/// [`beam::respond_rotated`] for four beams, one per lane: the same
/// operations in the same order in every lane that [`Lanes4::ok`] marks.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn respond4<L: Lane>(
    x_i: &V3<L>,
    x_j: &V3<L>,
    r_i: &Rot4<L>,
    r_j: &Rot4<L>,
    b_i: &V3<L>,
    b_j: &V3<L>,
    c_i: &V3<L>,
    c_j: &V3<L>,
    k: &Constants4<L>,
) -> Lanes4<L> {
    let d = *x_j - *x_i;
    let len = d.norm();
    let inv_len = L::splat(1.0) / len;
    let n = d.scale(inv_len);

    let end_i = End4::new(&n, &r_i.apply(b_i));
    let end_j = End4::new(&n, &r_j.apply(b_j));
    let (theta_i, theta_j) = (end_i.theta, end_j.theta);

    let u_i = end_i.unbend(&r_i.apply(c_i));
    let u_j = end_j.unbend(&r_j.apply(c_j));
    let (twist, ok_twist) = signed_angle4(n.dot(&u_i.cross(&u_j)), u_i.dot(&u_j));

    let (k_own, k_cross) = (k.k_own, k.k_cross);
    let half = L::splat(0.5);
    let stretch = len - k.l0;
    let tb_i = -(theta_i.scale(k_own) + theta_j.scale(k_cross));
    let tb_j = -(theta_i.scale(k_cross) + theta_j.scale(k_own));
    let f_axial = n.scale(-k.ka * stretch);
    let f_shear = n.cross(&(tb_i + tb_j)).scale(inv_len);
    let tt_j = n.scale(-k.kt * twist);

    let energy = half * k.ka * stretch * stretch
        + half * k_own * (theta_i.norm_squared() + theta_j.norm_squared())
        + k_cross * theta_i.dot(&theta_j)
        + half * k.kt * twist * twist;
    Lanes4 {
        f_j: f_axial + f_shear,
        t_i: tb_i - tt_j,
        t_j: tb_j + tt_j,
        energy,
        strain: stretch * k.inv_l0,
        angle_i: end_i.angle,
        angle_j: end_j.angle,
        twist,
        theta_i,
        theta_j,
        coupling: k.coupling,
        ok: L::and(L::and(end_i.ok, end_j.ok), ok_twist),
    }
}

/// The lanes whose beams hold under the breaking rule `p` with
/// thresholds `eps_th` \[-\] and `theta_th` \[rad\]: exactly the lanes for
/// which [`breaking::check`] returns `None` on [`Lanes4::response`] (its
/// strain, its ratios and its sum are the same operations; the maximum of
/// two end angles is `f64::max`'s, NaN rule included, and a signed zero,
/// which `f64::max` leaves open, changes no comparison). `None` for the
/// angle rules other than [`AngleRule::EndBending`]: their callers ask
/// the scalar rule.
#[inline(always)]
pub(crate) fn holds<L: Lane>(l: &Lanes4<L>, eps_th: L, theta_th: L, p: &BreakingParams) -> Option<[bool; 4]> {
    if p.angle_rule != AngleRule::EndBending {
        return None;
    }
    let zero = L::splat(0.0);
    let eps = match p.strain_rule {
        StrainRule::TensionOnly => l.strain.max(zero),
        StrainRule::Squared => l.strain,
    };
    let s = eps / eps_th;
    let a = s * s;
    let theta = match p.compression {
        CompressionRule::Unaffected | CompressionRule::Holds => theta_th,
        // breaking::angle_threshold's operations, in the same order.
        CompressionRule::Friction { mu } => {
            theta_th * (L::splat(1.0) + L::splat(mu) * ((zero - l.strain).max(zero) / eps_th))
        }
    };
    let b = l.angle_i.max(l.angle_j) / theta;
    let below = L::bools((a + b).lt(L::splat(1.0)));
    Some(match p.compression {
        CompressionRule::Holds => {
            let compressed = L::bools(l.strain.lt(zero));
            core::array::from_fn(|k| below[k] | compressed[k])
        }
        _ => below,
    })
}

/// Everything one beam's law reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamInput {
    /// Position of particle i \[m\].
    pub x_i: Vec3,
    /// Position of particle j \[m\].
    pub x_j: Vec3,
    /// Orientation of particle i.
    pub r_i: Rotation,
    /// Orientation of particle j.
    pub r_j: Rotation,
    /// The beam's reference directions in the body frames.
    pub axes: BeamAxes,
    /// The beam's constants.
    pub constants: BeamConstants,
}

#[inline(always)]
fn block<L: Lane>(b: &[BeamInput; 4]) -> ([BeamResponse; 4], [bool; 4]) {
    let v = |g: fn(&BeamInput) -> &Vec3| V3::<L>::gather([g(&b[0]), g(&b[1]), g(&b[2]), g(&b[3])]);
    let l = respond4::<L>(
        &v(|b| &b.x_i),
        &v(|b| &b.x_j),
        &Rot4::gather([&b[0].r_i, &b[1].r_i, &b[2].r_i, &b[3].r_i]),
        &Rot4::gather([&b[0].r_j, &b[1].r_j, &b[2].r_j, &b[3].r_j]),
        &v(|b| &b.axes.b_i),
        &v(|b| &b.axes.b_j),
        &v(|b| &b.axes.c_i),
        &v(|b| &b.axes.c_j),
        &Constants4::gather([&b[0].constants, &b[1].constants, &b[2].constants, &b[3].constants]),
    );
    let scalar = |b: &BeamInput| beam::respond_rotated(&b.x_i, &b.x_j, &b.r_i, &b.r_j, &b.axes, &b.constants);
    let (ok, lanes) = (L::bools(l.ok), l.responses());
    (core::array::from_fn(|k| if ok[k] { lanes[k] } else { scalar(&b[k]) }), ok)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn block_avx2(b: &[BeamInput; 4]) -> ([BeamResponse; 4], [bool; 4]) {
    block::<crate::lanes::Y4>(b)
}

/// The four beams `b` on `path`: their responses, bit for bit those of
/// [`beam::respond_rotated`] on every path, and which of them came from
/// the lanes (none on [`BeamPath::Scalar`]).
pub fn respond_block(path: BeamPath, b: &[BeamInput; 4]) -> ([BeamResponse; 4], [bool; 4]) {
    match path {
        BeamPath::Scalar => (
            core::array::from_fn(|k| {
                beam::respond_rotated(&b[k].x_i, &b[k].x_j, &b[k].r_i, &b[k].r_j, &b[k].axes, &b[k].constants)
            }),
            [false; 4],
        ),
        BeamPath::Lanes => block::<F4>(b),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: an `Avx2` token exists only where the CPU has AVX2
        // (`Avx2::new_unchecked`'s contract).
        BeamPath::Avx2(_) => unsafe { block_avx2(b) },
        #[cfg(not(target_arch = "x86_64"))]
        BeamPath::Avx2(_) => block::<F4>(b),
    }
}
