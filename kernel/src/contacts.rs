//! Particle-particle contacts: detection and the kinematics of a pair for
//! the Hertz law of [`crate::hertz`].
//!
//! Detection is two-level: a Verlet neighbour list of all pairs closer than
//! R_i + R_j + skin, built through the [`crate::grid`] and rebuilt only when
//! some particle has moved more than half the skin since, and a per-step
//! filter of that list. The list is kept in canonical order (by i, then j),
//! so the contacts and every sum over them come out the same whenever the
//! list was built; a restored run matches the unbroken one bit for bit.
//!
//! Contacts act between all overlapping pairs, bonded or not (docs/model.md, "Contacts"). A
//! bonded pair's initial overlap xi0 (stored with its beam, kept after the
//! beam breaks) is subtracted for the whole run, so the reference state is
//! force-free. With the history-free Haff-Werner friction the contact list
//! is rebuilt every step and holds no state; the Cundall-Strack springs
//! live in [`crate::ContactHistory`], in the list's canonical order.

use crate::grid::Grid;
use crate::hertz::{self, ContactKinematics};
use crate::lanes::Lane;
use crate::math::{self, Vec3};
use crate::params::Damping;

/// The bonded pairs with a positive initial overlap, as a per-particle
/// table: pairs (i, j), i < j, listed under i.
pub struct OverlapTable<'a> {
    /// `start\[i\]..start\[i + 1\]` indexes i's entries.
    pub start: &'a [u32],
    /// The partner j > i.
    pub partner: &'a [u32],
    /// The pair's initial overlap xi0 \[m\].
    pub xi0: &'a [f64],
}

impl OverlapTable<'_> {
    /// The initial overlap of pair (i, j), i < j, or 0 \[m\].
    #[inline(always)]
    pub fn get(&self, i: usize, j: u32) -> f64 {
        let (a, b) = (self.start[i] as usize, self.start[i + 1] as usize);
        for k in a..b {
            if self.partner[k] == j {
                return self.xi0[k];
            }
        }
        0.0
    }
}

/// A candidate pair of the neighbour list, i < j.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// First particle.
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// The pair's initial overlap (bonded pairs) \[m\].
    pub xi0: f64,
}

impl Neighbour {
    /// An unused entry.
    pub const EMPTY: Self = Self { i: 0, j: 0, xi0: 0.0 };
}

/// What a neighbour-list build reads: the particles, the skin \[m\], the
/// grid they are sorted into and the bonded pairs' initial overlaps.
#[derive(Clone, Copy)]
pub struct Candidates<'a> {
    /// Centre positions \[m\].
    pub positions: &'a [Vec3],
    /// Radii \[m\].
    pub radii: &'a [f64],
    /// Pairs closer than R_i + R_j + skin are listed \[m\].
    pub skin: f64,
    /// The grid built over `positions`.
    pub grid: &'a Grid<'a>,
    /// Initial overlaps of bonded pairs.
    pub bonded: &'a OverlapTable<'a>,
}

impl Candidates<'_> {
    /// Every pair closer than R_i + R_j + skin that the particles of `rows`
    /// find in their half stencils ([`Grid::for_each_in_half_stencil`]),
    /// as [`pair_word`]s into `out`, in no particular order ([`scatter`]
    /// puts them in the list's): the rows of `0..n` in turn find each pair
    /// once. Returns the count, or `Err(needed)` when `out` is too short.
    /// Each candidate is written at the cursor and only a hit advances it
    /// (no branch on the hit, which is as unpredictable as a coin).
    pub fn pairs(&self, rows: core::ops::Range<usize>, out: &mut [u64]) -> Result<usize, usize> {
        let (positions, radii, grid) = (self.positions, self.radii, self.grid);
        let cap = out.len();
        let mut n = 0;
        for i in rows {
            let (x, r, me) = (&positions[i], radii[i], i as u32);
            grid.for_each_in_half_stencil(grid.cells[i], me, |j| {
                let j_us = j as usize;
                // R_i + R_j is R_j + R_i in floating point too, and the
                // squared distance does not depend on the sign: the pair's
                // test is the same from either end.
                let reach = r + radii[j_us] + self.skin;
                let hit = (positions[j_us] - x).norm_squared() < reach * reach;
                if n < cap {
                    out[n] = pair_word(me, j);
                }
                n += hit as usize;
            });
        }
        if n > cap { Err(n) } else { Ok(n) }
    }
}

/// A pair as one word: the lower particle in the high half, so that the
/// word's order is the list's canonical (i, j) order.
#[inline(always)]
pub fn pair_word(a: u32, b: u32) -> u64 {
    (a.min(b) as u64) << 32 | a.max(b) as u64
}

/// The pairs `words` (the spans `(from, count)` of it, in any order) into
/// `out` by a counting sort on their first particle: row i (its pairs
/// (i, j), j > i) ends at `ends\[i\]`, and begins at the end of row i - 1.
/// Within a row the order is still the spans'; [`Candidates::finish_rows`]
/// sorts it. `ends` has one entry per particle, `out` room for every pair.
pub fn scatter(words: &[u64], spans: &[(usize, usize)], ends: &mut [u32], out: &mut [Neighbour]) {
    ends.fill(0);
    for &(from, count) in spans {
        for &w in &words[from..from + count] {
            ends[(w >> 32) as usize] += 1;
        }
    }
    let mut sum = 0;
    for e in ends.iter_mut() {
        (*e, sum) = (sum, sum + *e);
    }
    for &(from, count) in spans {
        for &w in &words[from..from + count] {
            let (i, j) = ((w >> 32) as u32, w as u32);
            let at = &mut ends[i as usize];
            out[*at as usize] = Neighbour { i, j, xi0: 0.0 };
            *at += 1;
        }
    }
}

impl Candidates<'_> {
    /// The rows `rows` of a [`scatter`]ed list, held in `out` (the list's
    /// entries from the start of row `rows.start`): each row sorted by j
    /// and its bonded pairs' initial overlaps filled in, so the list is in
    /// canonical order (by i, then j) however its pairs were found.
    pub fn finish_rows(&self, rows: core::ops::Range<usize>, ends: &[u32], out: &mut [Neighbour]) {
        let base = if rows.start == 0 { 0 } else { ends[rows.start - 1] as usize };
        let mut begin = 0;
        for i in rows {
            let end = ends[i] as usize - base;
            let row = &mut out[begin..end];
            row.sort_unstable_by_key(|c| c.j);
            for c in row {
                c.xi0 = self.bonded.get(i, c.j);
            }
            begin = end;
        }
    }
}

/// The contacts found by [`filter`], in a caller's buffers.
pub struct ContactList<'a> {
    /// First particle (i < j).
    pub i: &'a mut [u32],
    /// Second particle.
    pub j: &'a mut [u32],
    /// Initial overlap to subtract \[m\].
    pub xi0: &'a mut [f64],
}

impl ContactList<'_> {
    /// The same buffers cut to the shortest one's length.
    pub(crate) fn at_one_length(&mut self) -> ContactList<'_> {
        let len = self.i.len().min(self.j.len()).min(self.xi0.len());
        ContactList { i: &mut self.i[..len], j: &mut self.j[..len], xi0: &mut self.xi0[..len] }
    }

    /// Writes `c` at the cursor `n` (if there is room) and advances the
    /// cursor when `hit`: no branch on the hit, whose outcome a dense list
    /// makes unpredictable (the slots past the count hold whatever was
    /// written last).
    #[inline(always)]
    pub(crate) fn put(&mut self, n: &mut usize, c: &Neighbour, hit: bool) {
        if *n < self.i.len() {
            self.i[*n] = c.i;
            self.j[*n] = c.j;
            self.xi0[*n] = c.xi0;
        }
        *n += hit as usize;
    }

    /// Four [`ContactList::put`]s: the entries of `c` whose bit is set in
    /// `keep` (bit k: entry k; `xi0` their initial overlaps in lanes) at
    /// the cursor, in order, with one check of the room for all four and
    /// each array packed by one permutation ([`Lane::compress_into`]); the
    /// slots past the count hold whatever was written last, as there.
    #[inline(always)]
    pub(crate) fn put4<L: Lane>(&mut self, n: &mut usize, c: &[Neighbour; 4], xi0: L, keep: u8) {
        /// Set bits of a four-bit mask (no `popcnt` in the AVX2 feature set).
        const COUNT: [u8; 16] = [0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4];
        let at = *n;
        let window = (
            self.i.get_mut(at..).and_then(|s| s.first_chunk_mut::<4>()),
            self.j.get_mut(at..).and_then(|s| s.first_chunk_mut::<4>()),
            self.xi0.get_mut(at..).and_then(|s| s.first_chunk_mut::<4>()),
        );
        if let (Some(i), Some(j), Some(x)) = window {
            L::compress_u32_into([c[0].i, c[1].i, c[2].i, c[3].i], keep, i);
            L::compress_u32_into([c[0].j, c[1].j, c[2].j, c[3].j], keep, j);
            xi0.compress_into(keep, x);
            *n = at + COUNT[(keep & 15) as usize] as usize;
        } else {
            for (k, c) in c.iter().enumerate() {
                self.put(n, c, keep >> k & 1 != 0);
            }
        }
    }
}

/// The neighbours whose overlap exceeds their initial overlap, in the
/// list's order. Returns the number found, or `Err(needed)` if it exceeds
/// the buffers.
pub fn filter(
    positions: &[Vec3],
    radii: &[f64],
    list: &[Neighbour],
    out: &mut ContactList<'_>,
) -> Result<usize, usize> {
    let cap = out.i.len();
    let mut n = 0;
    for c in list {
        out.put(&mut n, c, touches(positions, radii, c));
    }
    if n > cap { Err(n) } else { Ok(n) }
}

/// Whether the pair `c` overlaps by more than its initial overlap.
#[inline(always)]
pub fn touches(positions: &[Vec3], radii: &[f64], c: &Neighbour) -> bool {
    let (i, j) = (c.i as usize, c.j as usize);
    let reach = radii[i] + radii[j];
    let d2 = (positions[j] - positions[i]).norm_squared();
    !(d2 >= reach * reach || (c.xi0 > 0.0 && reach - math::sqrt(d2) <= c.xi0))
}

/// The state of one particle as a contact sees it.
#[derive(Clone, Copy, Debug)]
pub struct Body {
    /// Centre \[m\].
    pub x: Vec3,
    /// Velocity \[m/s\].
    pub v: Vec3,
    /// Angular velocity (lab) \[rad/s\].
    pub omega: Vec3,
    /// Radius \[m\].
    pub r: f64,
    /// Mass \[kg\].
    pub m: f64,
}

/// Forces, torques, energy and dissipation of one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairResponse {
    /// Force on j \[N\] (on i: its negative).
    pub f_j: Vec3,
    /// Torque on i \[N m\].
    pub t_i: Vec3,
    /// Torque on j \[N m\].
    pub t_j: Vec3,
    /// Elastic energy \[J\].
    pub energy: f64,
    /// Dissipated power \[W\].
    pub power: f64,
}

/// The normal, the kinematics and the lever arms of the contact between
/// `a` (i) and `b` (j) with initial overlap `xi0` \[m\]; `None` when the pair
/// no longer overlaps beyond xi0.
#[inline(always)]
fn kinematics(a: &Body, b: &Body, xi0: f64, e_star: f64) -> Option<(Vec3, ContactKinematics)> {
    let d = b.x - a.x;
    let dist = math::norm(&d);
    let overlap = a.r + b.r - dist - xi0;
    if overlap <= 0.0 || dist <= 0.0 {
        return None;
    }
    let n = d / dist;
    let dv = b.v - a.v;
    let vc = dv + b.omega.cross(&(n * -b.r)) - a.omega.cross(&(n * a.r));
    let c = ContactKinematics {
        overlap,
        overlap_rate: -dv.dot(&n),
        tangential_velocity: vc - n * vc.dot(&n),
        r_eff: a.r * b.r / (a.r + b.r),
        m_eff: a.m * b.m / (a.m + b.m),
        e_star,
    };
    Some((n, c))
}

/// The pair's forces and torques from the Hertz response `h` along `n`.
#[inline(always)]
fn pair(a: &Body, b: &Body, n: &Vec3, h: &hertz::ContactResponse) -> PairResponse {
    PairResponse {
        f_j: n * h.normal + h.tangential,
        t_i: (n * a.r).cross(&-h.tangential),
        t_j: (n * -b.r).cross(&h.tangential),
        energy: h.energy,
        power: h.power,
    }
}

const NO_CONTACT: PairResponse = PairResponse {
    f_j: Vec3::new(0.0, 0.0, 0.0),
    t_i: Vec3::new(0.0, 0.0, 0.0),
    t_j: Vec3::new(0.0, 0.0, 0.0),
    energy: 0.0,
    power: 0.0,
};

/// The contact between `a` (i) and `b` (j) with initial overlap `xi0` \[m\],
/// effective modulus `e_star` \[Pa\] and friction `mu` \[-\] under the
/// history-free tangential law. Zero when the pair no longer overlaps
/// beyond xi0.
#[inline(always)]
pub fn respond(a: &Body, b: &Body, xi0: f64, e_star: f64, mu: f64, damping: &Damping) -> PairResponse {
    match kinematics(a, b, xi0, e_star) {
        None => NO_CONTACT,
        Some((n, c)) => pair(a, b, &n, &hertz::respond(&c, mu, damping)),
    }
}

/// [`respond`] under the Cundall-Strack law of [`hertz::respond_spring`]:
/// `spring` \[m\] and `energy` \[J\] are the pair's spring and its energy
/// after the last step (the spring turned here into the current tangent
/// plane), `advance` and `dt` \[s\] as there, k_t = `ratio` k_n. Returns the
/// response, the new spring \[m\] and its energy \[J\] (zero without
/// contact, where the power books the spring's lost energy).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn respond_spring(
    a: &Body,
    b: &Body,
    xi0: f64,
    e_star: f64,
    mu: f64,
    ratio: f64,
    damping: &Damping,
    spring: &Vec3,
    energy: f64,
    advance: f64,
    dt: f64,
) -> (PairResponse, Vec3, f64) {
    match kinematics(a, b, xi0, e_star) {
        None => {
            let power = if advance > 0.0 { energy / dt } else { 0.0 };
            (PairResponse { power, ..NO_CONTACT }, Vec3::zeros(), 0.0)
        }
        Some((n, c)) => {
            let s = hertz::onto_plane(spring, &n);
            let (h, s, u) = hertz::respond_spring(&c, s, energy, advance, dt, mu, ratio, damping);
            (pair(a, b, &n, &h), s, u)
        }
    }
}
