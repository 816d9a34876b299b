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
//! the small-angle branches of the scalar law (both end bendings and the
//! twist: `c > 0 && s < 0.03 c`) and, beyond them, the part of its `atan2`
//! branch where libm's `atan2(s, c)` is its `atan(s/c)` on atan's first
//! range, `2^-27 <= s/c < 0.4375` (angles up to 23.6 degrees): there libm
//! evaluates one polynomial with no table and no branch, which
//! `atan_first_range` repeats operation for operation. A lane outside
//! both is flagged in the block's `ok` mask and its beam is evaluated by
//! the scalar law instead, so the larger angles and the degenerate cases
//! stay scalar. Why the second branch: in a fragmenting run the beams
//! about to break bend past 0.03 rad, and on the 8 mm sphere at 200 m/s
//! the scalar law's `atan2` was called 3,650 times a step (14,273 beams),
//! and the scalar law and its `atan2` were 17 % of the beam phase's
//! instructions (BENCHMARKS.md).
//!
//! [`respond_block`] is the public entry for tests: four beams on a chosen
//! [`BeamPath`], each either from the lanes (bit for bit the scalar law) or
//! from the scalar law.

use crate::beam::{self, BeamAxes, BeamConstants, BeamResponse, BeamStiffness};
use crate::breaking::Deformation;
use crate::exec::BeamPath;
use crate::lanes::{F4, Lane, Q4, V3};
use crate::math::{Quat, Rotation, Vec3};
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
    /// The lanes whose beams took the branches the lanes have everywhere
    /// (the small angles and atan's first range): only these lanes hold the
    /// scalar law's results.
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

    /// R(q) of the unit quaternions `q[0]`..`q[3]`, by the operations of
    /// [`Rotation::from_unit`] in each lane (the same bits). Each quaternion
    /// is one vector load, the four turned into component lanes by a
    /// transpose. Why: the step's beam law reads the ends' orientations
    /// this way, 32 bytes an end where a formed matrix is 72, and the
    /// predictor then forms no matrices.
    #[inline(always)]
    pub fn from_unit(q: [&Quat; 4]) -> Self {
        let [x, y, z, w] = Q4::<L>::gather(q).c;
        let (x2, y2, z2) = (x + x, y + y, z + z);
        let (xx, yy, zz) = (x * x2, y * y2, z * z2);
        let (xy, xz, yz) = (x * y2, x * z2, y * z2);
        let (wx, wy, wz) = (w * x2, w * y2, w * z2);
        let one = L::splat(1.0);
        Self {
            cols: [
                V3 { x: one - (yy + zz), y: xy + wz, z: xz - wy },
                V3 { x: xy - wz, y: one - (xx + zz), z: yz + wx },
                V3 { x: xz + wy, y: yz - wx, z: one - (xx + yy) },
            ],
        }
    }

    /// An end's body axes `b` and `c` in the lab frame, R b and R c. Why
    /// here, before the law: the rotation is dead once both are formed, so
    /// its nine lanes are not live through the law's ends.
    #[inline(always)]
    fn lab_axes(&self, b: &V3<L>, c: &V3<L>) -> [V3<L>; 2] {
        [self.apply(b), self.apply(c)]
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

impl<L: Lane> Constants4<L> {
    /// The lanes of a [`BeamBlock`]: seven straight loads.
    #[inline(always)]
    pub fn load(k: &[[f64; 4]; 7]) -> Self {
        let f = |c: usize| L::from_array(k[c]);
        Self { l0: f(0), inv_l0: f(1), ka: f(2), k_own: f(3), k_cross: f(4), kt: f(5), coupling: f(6) }
    }
}

/// What the law reads of four consecutive beams that does not change
/// while they stand (their reference axes and the constants of their
/// law), lane by lane, so that the lane paths load each quantity of the
/// four beams with one vector load instead of gathering it entry by entry
/// from per-beam records. The stepper forms these blocks from the beam set whenever the
/// beams or their material change; the beam set's own per-beam arrays
/// stay the record that files and checkpoints hold.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct BeamBlock {
    /// [`BeamAxes`]' b_i, b_j, c_i and c_j, each as its x, y and z lanes \[-\].
    pub axes: [[[f64; 4]; 3]; 4],
    /// [`BeamConstants`]' l0, inv_l0, ka, k_own, k_cross, kt and coupling,
    /// each as its four lanes (units as there).
    pub constants: [[f64; 4]; 7],
}

impl BeamBlock {
    /// A block of four beams that carry nothing.
    pub const ZERO: Self = Self { axes: [[[0.0; 4]; 3]; 4], constants: [[0.0; 4]; 7] };

    /// Sets lane `k` to a beam's axes.
    #[inline(always)]
    pub fn set_axes(&mut self, k: usize, a: &BeamAxes) {
        for (v, lanes) in [a.b_i, a.b_j, a.c_i, a.c_j].iter().zip(self.axes.iter_mut()) {
            for (d, lane) in lanes.iter_mut().enumerate() {
                lane[k] = v[d];
            }
        }
    }

    /// Sets lane `k` to a beam's constants.
    #[inline(always)]
    pub fn set_constants(&mut self, k: usize, c: &BeamConstants) {
        let cs = [c.l0, c.inv_l0, c.ka, c.k_own, c.k_cross, c.kt, c.coupling];
        for (lane, v) in self.constants.iter_mut().zip(cs) {
            lane[k] = v;
        }
    }

    /// Sets all four lanes' constants to those of beams of rest lengths
    /// `l0` \[m\] with stiffnesses `k`: [`BeamConstants::new`]'s operations
    /// in its order, in lanes, so its bits, four beams at a time (the
    /// stiffening ramp forms them again at every step).
    #[inline(always)]
    pub fn set_constants_of(&mut self, l0: [f64; 4], k: &BeamStiffness) {
        let s = F4::splat;
        let l = F4::from_array(l0);
        let inv_l0 = s(1.0) / l;
        let phi = s(k.shear_flexibility) * inv_l0 * inv_l0;
        let kb = s(k.ei) * inv_l0 / (s(1.0) + phi);
        let rows = [
            l,
            inv_l0,
            s(k.ea) * inv_l0,
            (s(4.0) + phi) * kb,
            (s(2.0) - phi) * kb,
            s(k.gj) * inv_l0,
            (s(2.0) - phi) / (s(4.0) + phi),
        ];
        for (lane, row) in self.constants.iter_mut().zip(rows) {
            *lane = row.to_array();
        }
    }

    /// The axes of lane `k`.
    #[inline(always)]
    pub fn axes(&self, k: usize) -> BeamAxes {
        let v = |a: &[[f64; 4]; 3]| Vec3::new(a[0][k], a[1][k], a[2][k]);
        BeamAxes { b_i: v(&self.axes[0]), b_j: v(&self.axes[1]), c_i: v(&self.axes[2]), c_j: v(&self.axes[3]) }
    }

    /// The constants of lane `k`.
    #[inline(always)]
    pub fn constants(&self, k: usize) -> BeamConstants {
        let c = |q: usize| self.constants[q][k];
        BeamConstants { l0: c(0), inv_l0: c(1), ka: c(2), k_own: c(3), k_cross: c(4), kt: c(5), coupling: c(6) }
    }

    /// Lane `k`'s loads by the scalar law ([`beam::respond_rotated`]) for
    /// ends at `x_i`, `x_j` \[m\] with orientations `r_i`, `r_j`: the force
    /// on j \[N\], the torques on i and on j \[N m\].
    #[inline(always)]
    pub fn scalar_loads(&self, k: usize, x_i: &Vec3, x_j: &Vec3, r_i: &Rotation, r_j: &Rotation) -> [Vec3; 3] {
        let s = beam::respond_rotated(x_i, x_j, r_i, r_j, &self.axes(k), &self.constants(k));
        [s.f_j, s.t_i, s.t_j]
    }

    /// The lanes of one of the axes (0 b_i, 1 b_j, 2 c_i, 3 c_j): three
    /// straight loads.
    #[inline(always)]
    pub(crate) fn axis<L: Lane>(&self, a: usize) -> V3<L> {
        let v = &self.axes[a];
        V3 { x: L::from_array(v[0]), y: L::from_array(v[1]), z: L::from_array(v[2]) }
    }
}

/// The scalar `EndBending` (crate::beam) on its small-angle branch and on
/// the part of its `atan2` branch that is atan's first range, with the
/// lanes that took either.
struct End4<L: Lane> {
    theta: V3<L>,
    angle: L,
    back: V3<L>,
    inv_one_plus_cos: L,
    ok: L::Mask,
}

impl<L: Lane> End4<L> {
    /// `WIDE`: atan's first range too (else the small angles only).
    #[inline(always)]
    fn new<const WIDE: bool>(n: &V3<L>, m: &V3<L>) -> Self {
        let one = L::splat(1.0);
        let w = n.cross(m);
        let s = w.norm();
        let c = n.dot(m);
        let positive = c.gt(L::splat(0.0));
        let small = L::and(positive, s.lt(L::splat(0.03) * c));
        let r = one / (c * (one + c));
        let inv_c = (one + c) * r;
        let t = s * inv_c;
        let t2 = t * t;
        let p = one
            - t2 * (L::splat(1.0 / 3.0)
                - t2 * (L::splat(1.0 / 5.0) - t2 * (L::splat(1.0 / 7.0) - t2 * L::splat(1.0 / 9.0))));
        let end = Self { theta: w.scale(inv_c * p), angle: t * p, back: -w, inv_one_plus_cos: c * r, ok: small };
        if !WIDE {
            return end;
        }
        // The scalar's other branch: angle = atan2(s, c), which for c > 0
        // and s/c on atan's first range is atan(s/c); theta = w (angle/s)
        // (s >= 1e-14 there, or the scalar takes zero); not degenerate
        // (1 + c > 1), so back = -w and 1/(1 + c).
        let (angle, in_range) = atan_first_range(s / c);
        let wide = L::and(L::and(positive, in_range), L::splat(1e-14).le(s));
        Self {
            theta: V3::select(small, end.theta, w.scale(angle / s)),
            angle: L::select(small, end.angle, angle),
            back: end.back,
            inv_one_plus_cos: L::select(small, end.inv_one_plus_cos, one / (one + c)),
            ok: L::or(small, wide),
        }
    }

    #[inline(always)]
    fn unbend(&self, v: &V3<L>) -> V3<L> {
        let wv = self.back.cross(v);
        *v + wv + self.back.cross(&wv).scale(self.inv_one_plus_cos)
    }
}

/// [`crate::math::signed_angle`] on its small-angle branch and on the
/// part of its `atan2` branch that is atan's first range, with the lanes
/// that took either.
#[inline(always)]
fn signed_angle4<L: Lane, const WIDE: bool>(s: L, c: L) -> (L, L::Mask) {
    let one = L::splat(1.0);
    let a = s.abs();
    let positive = c.gt(L::splat(0.0));
    let small = L::and(positive, a.lt(L::splat(0.03) * c));
    let t = a / c;
    let t2 = t * t;
    let series = t
        * (one
            - t2 * (L::splat(1.0 / 3.0)
                - t2 * (L::splat(1.0 / 5.0) - t2 * (L::splat(1.0 / 7.0) - t2 * L::splat(1.0 / 9.0)))));
    let (angle, ok) = if !WIDE {
        (series, small)
    } else {
        // atan2(a, c) = atan(a/c) for c > 0: the same quotient t.
        let (atan, in_range) = atan_first_range(t);
        (L::select(small, series, atan), L::or(small, L::and(positive, in_range)))
    };
    (angle.neg_where(s.lt(L::splat(0.0))), ok)
}

/// The coefficients of libm's `atan` (fdlibm's `s_atan.c`, by way of
/// FreeBSD and musl), by their bits: the lanes must use the very same
/// doubles.
const ATAN: [f64; 11] = [
    f64::from_bits(0x3FD5_5555_5555_550D),
    f64::from_bits(0xBFC9_9999_9998_EBC4),
    f64::from_bits(0x3FC2_4924_9200_83FF),
    f64::from_bits(0xBFBC_71C6_FE23_1671),
    f64::from_bits(0x3FB7_45CD_C54C_206E),
    f64::from_bits(0xBFB3_B0F2_AF74_9A6D),
    f64::from_bits(0x3FB1_0D66_A0D0_3D51),
    f64::from_bits(0xBFAD_DE2D_52DE_FD9A),
    f64::from_bits(0x3FA9_7B4B_2476_0DEB),
    f64::from_bits(0xBFA2_B444_2C6A_6C2F),
    f64::from_bits(0x3F90_AD3A_E322_DA11),
];

/// The ends of atan's first range: libm returns `t` itself below 2^-27 and
/// reduces the argument with a table from 0.4375 (its high-word tests
/// `ix < 0x3e400000` and `ix < 0x3fdc0000`, which for a positive double are
/// these comparisons of its value).
const ATAN_FIRST_RANGE: (f64, f64) = (f64::from_bits(0x3E40_0000_0000_0000), f64::from_bits(0x3FDC_0000_0000_0000));

/// libm's `atan(t)` for `2^-27 <= t < 0.4375`, bit for bit: there it is
/// `t - t (s1 + s2)` with the odd and even halves of its polynomial in
/// `t^2`, in libm's order. The mask gives the lanes in that range (false
/// for NaN); the others hold meaningless values.
#[inline(always)]
pub(crate) fn atan_first_range<L: Lane>(t: L) -> (L, L::Mask) {
    let k = |i: usize| L::splat(ATAN[i]);
    let (low, high) = ATAN_FIRST_RANGE;
    let in_range = L::and(L::splat(low).le(t), t.lt(L::splat(high)));
    let z = t * t;
    let w = z * z;
    let s1 = z * (k(0) + w * (k(2) + w * (k(4) + w * (k(6) + w * (k(8) + w * k(10))))));
    let s2 = w * (k(1) + w * (k(3) + w * (k(5) + w * (k(7) + w * k(9)))));
    (t - t * (s1 + s2), in_range)
}

/// [`beam::respond_rotated`] for four beams, one per lane: the same
/// operations in the same order in every lane that [`Lanes4::ok`] marks;
/// on the small-angle branches, and with `WIDE` on atan's first range as
/// well ([`gathered`]'s callers choose). Each end comes as its two body
/// axes in the lab frame ([`Rot4::lab_axes`]: R b, R c).
#[inline(always)]
pub(crate) fn respond4<L: Lane, const WIDE: bool>(
    x_i: &V3<L>,
    x_j: &V3<L>,
    axes_i: impl FnOnce() -> [V3<L>; 2],
    axes_j: impl FnOnce() -> [V3<L>; 2],
    constants: impl FnOnce() -> Constants4<L>,
) -> Lanes4<L> {
    let d = *x_j - *x_i;
    let len = d.norm();
    let inv_len = L::splat(1.0) / len;
    let n = d.scale(inv_len);

    // One end after the other, each from its axes: what an end leaves
    // for the rest of the law is its angle and its unbent axis, so fewer
    // lanes are live at once than with both ends' axes formed first.
    let [m_i, a_i] = axes_i();
    let end_i = End4::new::<WIDE>(&n, &m_i);
    let u_i = end_i.unbend(&a_i);
    let [m_j, a_j] = axes_j();
    let end_j = End4::new::<WIDE>(&n, &m_j);
    let u_j = end_j.unbend(&a_j);
    let (theta_i, theta_j) = (end_i.theta, end_j.theta);
    let (twist, ok_twist) = signed_angle4::<L, WIDE>(n.dot(&u_i.cross(&u_j)), u_i.dot(&u_j));

    let k = constants();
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

/// [`respond4`] on the gathered inputs of `block`'s beams, lane k joining
/// particles `i[k]` and `j[k]` of the positions `x` \[m\] and orientations
/// `r` (the indices must be in both). Its callers evaluate a block on the
/// small-angle branches first and, where a lane is outside them, once more
/// with `WIDE`, from a second gather. Why twice, and why gathered again:
/// the second branch costs its divisions and selects in every lane, and
/// the paper bench's blocks all have small angles only. Taken inside the
/// first evaluation it made that bench's beam phase 6.7 % dearer in
/// instructions (callgrind), with the gathered inputs kept for a second
/// evaluation 4.7 %. The step's beam task (`stepper/forces.rs`) stores
/// either evaluation by one copy of its code: a copy for each, which
/// saved 1.2 % once, cost 2.0 % of the paper bench's beam phase once the
/// task took its inputs as arrays of four (233.8 M against 238.5 M
/// instructions over 8 steps).
#[inline(always)]
pub(crate) fn gathered<L: Lane, const WIDE: bool, O: Orientations + ?Sized>(
    x: &[Vec3],
    r: &O,
    i: [usize; 4],
    j: [usize; 4],
    block: &BeamBlock,
) -> Lanes4<L> {
    respond4::<L, WIDE>(
        &V3::gather(i.map(|k| &x[k])),
        &V3::gather(j.map(|k| &x[k])),
        || r.rot4(i).lab_axes(&block.axis(0), &block.axis(2)),
        || r.rot4(j).lab_axes(&block.axis(1), &block.axis(3)),
        || Constants4::load(&block.constants),
    )
}

/// The particles' orientations as the lane law reads them: formed
/// rotation matrices (the start-up check's products) or the unit
/// quaternions the predictor leaves (the step, [`Rot4::from_unit`]); the
/// same matrices, bit for bit, either way.
pub(crate) trait Orientations {
    /// The rotations of particles `k[0]`..`k[3]`, one per lane.
    fn rot4<L: Lane>(&self, k: [usize; 4]) -> Rot4<L>;
}

impl Orientations for [Rotation] {
    #[inline(always)]
    fn rot4<L: Lane>(&self, k: [usize; 4]) -> Rot4<L> {
        Rot4::gather([&self[k[0]], &self[k[1]], &self[k[2]], &self[k[3]]])
    }
}

impl Orientations for [Quat] {
    #[inline(always)]
    fn rot4<L: Lane>(&self, k: [usize; 4]) -> Rot4<L> {
        Rot4::from_unit([&self[k[0]], &self[k[1]], &self[k[2]], &self[k[3]]])
    }
}

/// The lanes whose beams hold under the breaking rule `p` with
/// thresholds `eps_th` \[-\] and `theta_th` \[rad\]: exactly the lanes for
/// which [`crate::breaking::check`] returns `None` on [`Lanes4::responses`] (its
/// strain, its ratios and its sum are the same operations; the maximum of
/// two end angles is `f64::max`'s, NaN rule included, and a signed zero,
/// which `f64::max` leaves open, changes no comparison). `None` for the
/// angle rules other than [`AngleRule::EndBending`]: their callers ask
/// the scalar rule.
#[inline(always)]
pub(crate) fn holds<L: Lane>(l: &Lanes4<L>, eps_th: L, theta_th: L, p: &BreakingParams) -> Option<L::Mask> {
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
    let below = (a + b).lt(L::splat(1.0));
    Some(match p.compression {
        CompressionRule::Holds => L::or(below, l.strain.lt(zero)),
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
    /// The lanes' law on the gathered inputs, as [`gathered`] runs it.
    #[inline(always)]
    fn eval<L: Lane, const WIDE: bool>(b: &[BeamInput; 4]) -> Lanes4<L> {
        let v = |g: fn(&BeamInput) -> &Vec3| V3::<L>::gather([g(&b[0]), g(&b[1]), g(&b[2]), g(&b[3])]);
        let r_i = Rot4::gather([&b[0].r_i, &b[1].r_i, &b[2].r_i, &b[3].r_i]);
        let r_j = Rot4::gather([&b[0].r_j, &b[1].r_j, &b[2].r_j, &b[3].r_j]);
        respond4::<L, WIDE>(
            &v(|b| &b.x_i),
            &v(|b| &b.x_j),
            || r_i.lab_axes(&v(|b| &b.axes.b_i), &v(|b| &b.axes.c_i)),
            || r_j.lab_axes(&v(|b| &b.axes.b_j), &v(|b| &b.axes.c_j)),
            || Constants4::gather([&b[0].constants, &b[1].constants, &b[2].constants, &b[3].constants]),
        )
    }
    let l = eval::<L, false>(b);
    let l = if L::bools(l.ok) == [true; 4] { l } else { eval::<L, true>(b) };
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

#[inline(always)]
fn blocked<L: Lane>(x: &[Vec3], r: &[Rotation], i: [usize; 4], j: [usize; 4], block: &BeamBlock) -> [[Vec3; 3]; 4] {
    let l = gathered::<L, false, _>(x, r, i, j, block);
    let l = if L::bools(l.ok) == [true; 4] { l } else { gathered::<L, true, _>(x, r, i, j, block) };
    let ok = L::bools(l.ok);
    let (f_j, t_i, t_j) = (l.f_j.lanes(), l.t_i.lanes(), l.t_j.lanes());
    core::array::from_fn(|k| {
        if ok[k] { [f_j[k], t_i[k], t_j[k]] } else { block.scalar_loads(k, &x[i[k]], &x[j[k]], &r[i[k]], &r[j[k]]) }
    })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn blocked_avx2(x: &[Vec3], r: &[Rotation], i: [usize; 4], j: [usize; 4], block: &BeamBlock) -> [[Vec3; 3]; 4] {
    blocked::<crate::lanes::Y4>(x, r, i, j, block)
}

/// The loads of the four beams of `block` (the force on j \[N\], the
/// torques on i and on j \[N m\]), lane k joining particles `i[k]` and
/// `j[k]` of the positions `x` \[m\] and orientations `r`, on `path`: bit
/// for bit those of [`beam::respond_rotated`]; `None` when an end is past
/// `x` or `r`. For hosts that evaluate the law outside a step (the
/// start-up check's stiffness products), on the blocks the step itself
/// reads.
pub fn loads_blocked(
    path: BeamPath,
    x: &[Vec3],
    r: &[Rotation],
    i: [usize; 4],
    j: [usize; 4],
    block: &BeamBlock,
) -> Option<[[Vec3; 3]; 4]> {
    let n = x.len().min(r.len());
    if i.iter().chain(&j).any(|&p| p >= n) {
        return None;
    }
    Some(match path {
        BeamPath::Scalar => core::array::from_fn(|k| block.scalar_loads(k, &x[i[k]], &x[j[k]], &r[i[k]], &r[j[k]])),
        BeamPath::Lanes => blocked::<F4>(x, r, i, j, block),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: an `Avx2` token exists only where the CPU has AVX2
        // (`Avx2::new_unchecked`'s contract).
        BeamPath::Avx2(_) => unsafe { blocked_avx2(x, r, i, j, block) },
        #[cfg(not(target_arch = "x86_64"))]
        BeamPath::Avx2(_) => blocked::<F4>(x, r, i, j, block),
    })
}

#[cfg(test)]
mod tests {
    use super::{ATAN_FIRST_RANGE, BeamBlock, Constants4, F4, Rot4, V3, atan_first_range};
    use crate::beam::{BeamAxes, BeamConstants, BeamStiffness};
    use crate::lanes::{A4, Lane};
    use crate::math::{Quat, Rotation, Vec3, normalized};

    /// Each lane of [`Rot4::from_unit`] is [`Rotation::from_unit`] of its
    /// quaternion, bit for bit, on every lane type: unit quaternions of
    /// many directions and angles, the identity, a half turn and negative
    /// zeros among them.
    fn rotations_from_quaternions_match<L: Lane>() {
        let mut qs: heapless::Vec<Quat, 64> = heapless::Vec::new();
        for k in 0..60 {
            let t = k as f64;
            let q = Quat::new(libm::cos(0.37 * t), libm::sin(1.1 * t), -0.3 + 0.01 * t, libm::cos(2.3 * t) * 0.7);
            qs.push(normalized(&q)).unwrap();
        }
        qs.push(Quat::identity()).unwrap();
        qs.push(Quat::new(0.0, 0.0, 0.0, 1.0)).unwrap();
        qs.push(Quat::new(-0.0, 1.0, -0.0, 0.0)).unwrap();
        qs.push(Quat::new(1.0, -0.0, 0.0, -0.0)).unwrap();
        for four in qs.chunks(4) {
            let r = Rot4::<L>::from_unit([&four[0], &four[1], &four[2], &four[3]]);
            let cols = r.cols.map(|c| c.lanes());
            for (k, q) in four.iter().enumerate() {
                let expected = Rotation::from_unit(q);
                for (c, (got, want)) in cols.iter().map(|col| col[k]).zip(expected.cols).enumerate() {
                    for (d, (g, w)) in got.iter().zip(want.iter()).enumerate() {
                        assert_eq!(g.to_bits(), w.to_bits(), "lane {k}, column {c}, component {d} of {q:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_lanes_form_the_scalar_rotations() {
        crate::lanes::on_every_lane_type!(rotations_from_quaternions_match);
    }

    /// The lanes' atan is libm's, bit for bit, over its first range, and
    /// the mask holds exactly there: at both ends, next to them, across
    /// the range (a geometric sweep), and not for NaN, zero, negatives or
    /// the values libm reduces by its table.
    #[test]
    fn the_lanes_atan_is_libms_on_its_first_range() {
        let (low, high) = ATAN_FIRST_RANGE;
        assert_eq!((low, high), (2f64.powi(-27), 0.4375));
        let below = |x: f64| f64::from_bits(x.to_bits() - 1);
        let mut inside: heapless::Vec<f64, 2048> = heapless::Vec::new();
        for t in [low, f64::from_bits(low.to_bits() + 1), below(high), 0.03, 0.1, 1.0 / 3.0] {
            inside.push(t).unwrap();
        }
        let mut t = low;
        while t < high {
            inside.push(t).unwrap();
            t *= 1.013;
        }
        let outside = [below(low), high, 0.5, 1.0, 0.0, -0.1, f64::NAN, f64::INFINITY];
        let check = |values: &[f64], expect: bool| {
            for four in values.chunks(4) {
                let mut a = [0.25; 4];
                a[..four.len()].copy_from_slice(four);
                for (l, ok) in [lanes::<F4>(a), lanes::<A4>(a)] {
                    for k in 0..four.len() {
                        assert_eq!(ok[k], expect, "mask at {}", a[k]);
                        if expect {
                            assert_eq!(l[k].to_bits(), libm::atan(a[k]).to_bits(), "atan({})", a[k]);
                        }
                    }
                }
            }
        };
        fn lanes<L: Lane>(a: [f64; 4]) -> ([f64; 4], [bool; 4]) {
            let (v, m) = atan_first_range(L::from_array(a));
            (v.to_array(), L::bools(m))
        }
        check(&inside, true);
        check(&outside, false);
    }

    fn beam(k: usize) -> (BeamAxes, BeamConstants) {
        let f = |c: usize| (10 * k + c) as f64 + 0.25;
        let v = |c: usize| Vec3::new(f(c), -f(c + 1), 0.5 * f(c + 2));
        let axes = BeamAxes { b_i: v(0), b_j: v(3), c_i: v(6), c_j: v(9) };
        let constants =
            BeamConstants { l0: f(1), inv_l0: f(2), ka: f(3), k_own: f(4), k_cross: f(5), kt: f(6), coupling: f(7) };
        (axes, constants)
    }

    #[test]
    fn a_block_gives_back_each_beam_and_loads_the_gathered_lanes() {
        let mut block = BeamBlock::ZERO;
        for k in 0..4 {
            let (a, c) = beam(k);
            block.set_axes(k, &a);
            block.set_constants(k, &c);
        }
        let beams: [_; 4] = core::array::from_fn(beam);
        for (k, (a, c)) in beams.iter().enumerate() {
            assert_eq!(block.axes(k), *a);
            assert_eq!(block.constants(k), *c);
        }
        let gathered = |g: fn(&BeamAxes) -> &Vec3| V3::<F4>::gather(core::array::from_fn(|k| g(&beams[k].0)));
        assert_eq!(block.axis::<F4>(0).lanes(), gathered(|a| &a.b_i).lanes());
        assert_eq!(block.axis::<F4>(1).lanes(), gathered(|a| &a.b_j).lanes());
        assert_eq!(block.axis::<F4>(2).lanes(), gathered(|a| &a.c_i).lanes());
        assert_eq!(block.axis::<F4>(3).lanes(), gathered(|a| &a.c_j).lanes());
        // The four lanes at once give BeamConstants::new's bits.
        let k = BeamStiffness { ea: 3.1e3, ei: 2.7e-4, gj: 1.9e-4, shear_flexibility: 4.4e-8 };
        let l0 = [1.3e-4, 5.2e-4, 4.7e-4, 9.9e-4];
        let mut all = BeamBlock::ZERO;
        all.set_constants_of(l0, &k);
        for (lane, &l) in l0.iter().enumerate() {
            let (a, b) = (all.constants(lane), BeamConstants::new(l, &k));
            let bits =
                |c: &BeamConstants| [c.l0, c.inv_l0, c.ka, c.k_own, c.k_cross, c.kt, c.coupling].map(f64::to_bits);
            assert_eq!(bits(&a), bits(&b), "lane {lane}");
        }
        let loaded = Constants4::<F4>::load(&block.constants);
        let gathered = Constants4::<F4>::gather(core::array::from_fn(|k| &beams[k].1));
        for (l, g) in [
            (loaded.l0, gathered.l0),
            (loaded.inv_l0, gathered.inv_l0),
            (loaded.ka, gathered.ka),
            (loaded.k_own, gathered.k_own),
            (loaded.k_cross, gathered.k_cross),
            (loaded.kt, gathered.kt),
            (loaded.coupling, gathered.coupling),
        ] {
            assert_eq!(l.to_array(), g.to_array());
        }
    }
}
