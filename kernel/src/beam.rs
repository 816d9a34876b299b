//! The co-rotational 3D beam (docs/model.md, "Beam"): elongation, shear and
//! bending in two planes, and torsion, valid for arbitrary rigid rotations.
//! Shear-flexible (Timoshenko) by default, Euler-Bernoulli as the limit
//! Phi = 0.
//!
//! With Phi = 12 E_b I/(kappa G_b A l0^2) the end torques are
//! T_i = -(E_b I/(l0 (1 + Phi))) ((4 + Phi) theta_i + (2 - Phi) theta_j) and
//! symmetrically T_j; the elastic energy is
//! U = 1/2 (E_b A/l0)(L - l0)^2
//!   + E_b I/(2 l0 (1 + Phi)) ((4 + Phi)(|theta_i|^2 + |theta_j|^2) + 2 (2 - Phi) theta_i.theta_j)
//!   + 1/2 (G_b J/l0) psi^2.
//!
//! Static condensation of a Timoshenko element onto its end rotations gives
//! exactly these coefficients; Phi = 1 reproduces the printed shear force of
//! \[W08\] Eq. 3, 3 E I (theta_i + theta_j)/L^2.
//!
//! Each end stores the i-to-j bond direction `b` and a perpendicular twist
//! reference `c` in its particle's body frame. The end bending rotations are
//! measured relative to the current chord, so a rigid motion of the pair
//! produces no force; the shear force follows from moment balance, so
//! action-reaction and the pair's torque balance T_i + T_j + d x F_j = 0 hold
//! exactly.
//!
//! The stepper evaluates most beams four at a time with
//! [`crate::beam_lanes`], which performs exactly the operations of
//! [`respond_rotated`] in each vector lane and so gives the same bits; a
//! change to the arithmetic here must be made there too (the tests
//! `lane_paths_give_the_scalar_bits` and
//! `every_beam_path_gives_identical_bits_for_every_executor` fail until it is).

use crate::breaking::Deformation;
use crate::math::{self, Quat, Rotation, Vec3, signed_angle};
use crate::params::BeamParams;

/// Section stiffnesses of a beam.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamStiffness {
    /// Axial stiffness E_b A \[N\].
    pub ea: f64,
    /// Bending stiffness E_b I \[N m^2\].
    pub ei: f64,
    /// Torsional stiffness G_b J \[N m^2\].
    pub gj: f64,
    /// Phi l0^2 = 12 E_b I/(kappa G_b A) \[m^2\] (0: Euler-Bernoulli).
    pub shear_flexibility: f64,
}

impl BeamStiffness {
    /// Stiffnesses of the beams described by `p`, including its
    /// `stiffness_scale`.
    pub fn from_params(p: &BeamParams) -> Self {
        let s = p.stiffness_scale;
        Self {
            ea: s * p.material.youngs_modulus * p.area(),
            ei: s * p.material.youngs_modulus * p.second_moment(),
            gj: s * p.shear_modulus() * p.polar_moment(),
            // A ratio of moduli: the stiffness scale cancels.
            shear_flexibility: p.shear_flexibility(),
        }
    }
}

/// The reference state of one beam, as the force law needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamFrame {
    /// Rest length l0 \[m\].
    pub l0: f64,
    /// Bond direction in i's body frame \[-\].
    pub b_i: Vec3,
    /// Bond direction in j's body frame \[-\].
    pub b_j: Vec3,
    /// Twist reference in i's body frame \[-\].
    pub c_i: Vec3,
    /// Twist reference in j's body frame \[-\].
    pub c_j: Vec3,
}

/// Forces, torques, energy and deformation measures of one beam.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamResponse {
    /// Force on particle j \[N\]; the force on i is its negative.
    pub f_j: Vec3,
    /// Torque on particle i (lab frame) \[N m\].
    pub t_i: Vec3,
    /// Torque on particle j (lab frame) \[N m\].
    pub t_j: Vec3,
    /// Elastic energy U \[J\].
    pub energy: f64,
    /// The deformation measures the breaking rule reads.
    pub deformation: Deformation,
}

/// The per-beam constants of the force law: what depends on the rest
/// length and the stiffnesses only, formed once per beam instead of in
/// every step (they cost three divisions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamConstants {
    /// Rest length l0 \[m\].
    pub l0: f64,
    /// 1/l0 \[1/m\].
    pub inv_l0: f64,
    /// Axial stiffness E_b A/l0 \[N/m\].
    pub ka: f64,
    /// Own-end bending stiffness (E_b I/l0)(4 + Phi)/(1 + Phi) \[N m/rad\].
    pub k_own: f64,
    /// Cross-end bending stiffness (E_b I/l0)(2 - Phi)/(1 + Phi) \[N m/rad\].
    pub k_cross: f64,
    /// Torsional stiffness G_b J/l0 \[N m/rad\].
    pub kt: f64,
    /// (2 - Phi)/(4 + Phi) \[-\].
    pub coupling: f64,
}

impl BeamConstants {
    /// The constants of a beam of rest length `l0` \[m\] with stiffnesses `k`.
    #[inline(always)]
    pub fn new(l0: f64, k: &BeamStiffness) -> Self {
        let inv_l0 = 1.0 / l0;
        let phi = k.shear_flexibility * inv_l0 * inv_l0;
        let kb = k.ei * inv_l0 / (1.0 + phi);
        Self {
            l0,
            inv_l0,
            ka: k.ea * inv_l0,
            k_own: (4.0 + phi) * kb,
            k_cross: (2.0 - phi) * kb,
            kt: k.gj * inv_l0,
            coupling: (2.0 - phi) / (4.0 + phi),
        }
    }

    /// Placeholder for unused scratch entries.
    pub const ZERO: Self = Self { l0: 0.0, inv_l0: 0.0, ka: 0.0, k_own: 0.0, k_cross: 0.0, kt: 0.0, coupling: 0.0 };
}

/// The beam's reference directions in the body frames (the rest of
/// [`BeamFrame`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamAxes {
    /// Bond direction in i's body frame \[-\].
    pub b_i: Vec3,
    /// Bond direction in j's body frame \[-\].
    pub b_j: Vec3,
    /// Twist reference in i's body frame \[-\].
    pub c_i: Vec3,
    /// Twist reference in j's body frame \[-\].
    pub c_j: Vec3,
}

/// Evaluates the beam between particles at `x_i`, `x_j` \[m\] with unit
/// orientations `q_i`, `q_j`.
#[inline(always)]
pub fn respond(x_i: &Vec3, x_j: &Vec3, q_i: &Quat, q_j: &Quat, f: &BeamFrame, k: &BeamStiffness) -> BeamResponse {
    let axes = BeamAxes { b_i: f.b_i, b_j: f.b_j, c_i: f.c_i, c_j: f.c_j };
    respond_rotated(x_i, x_j, &Rotation::from_unit(q_i), &Rotation::from_unit(q_j), &axes, &BeamConstants::new(f.l0, k))
}

/// [`respond`] with the ends' rotation matrices and the beam's constants
/// formed beforehand: the form the stepper calls, bit for bit the same.
#[inline(always)]
pub fn respond_rotated(
    x_i: &Vec3,
    x_j: &Vec3,
    r_i: &Rotation,
    r_j: &Rotation,
    a: &BeamAxes,
    k: &BeamConstants,
) -> BeamResponse {
    let d = x_j - x_i;
    let len = math::norm(&d);
    let inv_len = 1.0 / len;
    let n = d * inv_len;

    // End bending rotations relative to the chord: theta_k = rotvec(n -> m_k).
    let end_i = EndBending::new(&n, &r_i.apply(&a.b_i));
    let end_j = EndBending::new(&n, &r_j.apply(&a.b_j));
    let (theta_i, theta_j) = (end_i.theta, end_j.theta);

    // Twist: undo each end's bending with the minimal rotation m_k -> n,
    // then compare the twist references about n.
    let u_i = end_i.unbend(&r_i.apply(&a.c_i));
    let u_j = end_j.unbend(&r_j.apply(&a.c_j));
    let twist = signed_angle(n.dot(&u_i.cross(&u_j)), u_i.dot(&u_j));

    let (k_own, k_cross) = (k.k_own, k.k_cross);
    let stretch = len - k.l0;
    let tb_i = -(k_own * theta_i + k_cross * theta_j);
    let tb_j = -(k_cross * theta_i + k_own * theta_j);
    let f_axial = -k.ka * stretch * n;
    let f_shear = inv_len * n.cross(&(tb_i + tb_j));
    let tt_j = -k.kt * twist * n;

    let energy = 0.5 * k.ka * stretch * stretch
        + 0.5 * k_own * (theta_i.norm_squared() + theta_j.norm_squared())
        + k_cross * theta_i.dot(&theta_j)
        + 0.5 * k.kt * twist * twist;
    BeamResponse {
        f_j: f_axial + f_shear,
        t_i: tb_i - tt_j,
        t_j: tb_j + tt_j,
        energy,
        deformation: Deformation {
            strain: stretch * k.inv_l0,
            angle_i: end_i.angle,
            angle_j: end_j.angle,
            twist,
            theta_i,
            theta_j,
            coupling: k.coupling,
        },
    }
}

/// The bending of one end: the rotation from the chord n to the end's
/// material direction m, and what is needed to undo it.
struct EndBending {
    /// Rotation vector rotvec(n -> m) \[rad\].
    theta: Vec3,
    /// Its angle |theta| \[rad\].
    angle: f64,
    /// m x n, the axis of the minimal rotation m -> n (times its sine).
    back: Vec3,
    /// 1/(1 + m.n), or 0 when m and n are antiparallel (undefined).
    inv_one_plus_cos: f64,
}

impl EndBending {
    /// Divisions dominate the beam's cost, so the small-angle branch shares
    /// one reciprocal, 1/(c (1 + c)), between atan(s/c)/s and 1/(1 + c).
    #[inline(always)]
    fn new(n: &Vec3, m: &Vec3) -> Self {
        let w = n.cross(m);
        let s = math::norm(&w);
        let c = n.dot(m);
        if c > 0.0 && s < 0.03 * c {
            let r = 1.0 / (c * (1.0 + c));
            let inv_c = (1.0 + c) * r;
            let t = s * inv_c;
            let t2 = t * t;
            // atan(t)/t, t < 0.03: the first omitted term is below 5e-17.
            let p = 1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0 - t2 * (1.0 / 9.0))));
            Self { theta: w * (inv_c * p), angle: t * p, back: -w, inv_one_plus_cos: c * r }
        } else {
            let angle = libm::atan2(s, c);
            let theta = if s < 1e-14 { Vec3::zeros() } else { w * (angle / s) };
            let degenerate = 1.0 + c < 1e-12;
            Self {
                theta,
                angle,
                back: if degenerate { Vec3::zeros() } else { -w },
                inv_one_plus_cos: if degenerate { 0.0 } else { 1.0 / (1.0 + c) },
            }
        }
    }

    /// Applies the minimal rotation m -> n to `v` (Rodrigues without
    /// trigonometry; `v` unchanged in the antiparallel case).
    #[inline(always)]
    fn unbend(&self, v: &Vec3) -> Vec3 {
        let wv = self.back.cross(v);
        v + wv + self.back.cross(&wv) * self.inv_one_plus_cos
    }
}
