//! Hertz contact with viscoelastic damping and Coulomb-capped tangential
//! friction (docs/model.md, "Contacts"), for particle pairs and, through [`crate::plate`],
//! for the plate.
//!
//! Normal force F_n = max(0, F_el + F_d) with F_el = (4/3) E* sqrt(R_eff)
//! xi^(3/2); the max() removes the artificial attraction at the end of a
//! collision. The damping F_d follows the chosen reading of gamma_n ([`Damping`]).
//! Tangential force (Haff & Werner, the default form, which keeps
//! no history): F_t = -min(gamma_t' |v_t|, mu F_n) v_t/|v_t|; or the
//! Cundall-Strack spring of [`respond_spring`].

use crate::math::{self, Vec3};
use crate::params::Damping;

/// The kinematics of one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKinematics {
    /// Overlap xi > 0 \[m\] (the initial overlap of a bonded pair removed).
    pub overlap: f64,
    /// Overlap rate xi_dot = -(v_j - v_i).n \[m/s\] (positive when approaching).
    pub overlap_rate: f64,
    /// Tangential velocity of j relative to i at the contact point \[m/s\].
    pub tangential_velocity: Vec3,
    /// Effective radius R_eff \[m\].
    pub r_eff: f64,
    /// Effective mass m_eff \[kg\].
    pub m_eff: f64,
    /// Effective modulus E* \[Pa\].
    pub e_star: f64,
}

/// The contact's forces, energy and dissipation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactResponse {
    /// Repulsive normal force magnitude F_n >= 0 \[N\], along n on j.
    pub normal: f64,
    /// Tangential force on j \[N\] (on i: its negative).
    pub tangential: Vec3,
    /// Hertz elastic energy (8/15) E* sqrt(R_eff) xi^(5/2) \[J\].
    pub energy: f64,
    /// Power dissipated by damping and friction \[W\] (>= 0).
    pub power: f64,
}

/// The normal part of a contact: the normal force F_n \[N\], its elastic
/// part F_el \[N\], the tangential damping coefficient gamma_t' \[kg/s\] and
/// the normal stiffness k_n = dF_el/dxi = 2 E* sqrt(R_eff xi) \[N/m\].
#[inline(always)]
fn normal(c: &ContactKinematics, damping: &Damping) -> (f64, f64, f64, f64) {
    let k_h = 4.0 / 3.0 * c.e_star * math::sqrt(c.r_eff);
    let sq = math::sqrt(c.overlap);
    let f_el = k_h * c.overlap * sq;
    let (f_d, gamma_t) = match *damping {
        Damping::Rate { gamma_n, gamma_t } => (gamma_n * c.m_eff * c.overlap_rate, gamma_t * c.m_eff),
        Damping::Ratio { zeta_n, zeta_t } => {
            // k_n = dF_el/dxi = 2 E* sqrt(R_eff xi) = 1.5 k_H sqrt(xi).
            let crit = 2.0 * math::sqrt(c.m_eff * 1.5 * k_h * sq);
            (zeta_n * crit * c.overlap_rate, zeta_t * crit)
        }
        Damping::Viscoelastic { a, gamma_t } => (1.5 * a * k_h * sq * c.overlap_rate, gamma_t * c.m_eff),
    };
    ((f_el + f_d).max(0.0), f_el, gamma_t, 1.5 * k_h * sq)
}

/// Evaluates a contact with friction coefficient `mu` \[-\].
#[inline(always)]
pub fn respond(c: &ContactKinematics, mu: f64, damping: &Damping) -> ContactResponse {
    let (normal, f_el, gamma_t, _) = normal(c, damping);
    let vt = math::norm(&c.tangential_velocity);
    let tangential = if vt > 0.0 {
        let mag = (gamma_t * vt).min(mu * normal);
        c.tangential_velocity * (-mag / vt)
    } else {
        Vec3::zeros()
    };
    ContactResponse {
        normal,
        tangential,
        energy: 0.4 * f_el * c.overlap,
        power: (normal - f_el) * c.overlap_rate - tangential.dot(&c.tangential_velocity),
    }
}

/// The Cundall-Strack tangential law (docs/model.md, "Contacts"), with
/// friction coefficient `mu` \[-\] and k_t = `ratio` k_n(xi): the spring
/// `spring` \[m\] of the last step, already turned into the current tangent
/// plane, is advanced by v_t `advance` (`advance` \[s\] is dt in a step and 0
/// when the forces are evaluated at the current state), F_t = -k_t s -
/// gamma_t' v_t, and where |F_t| > mu F_n the contact slides: F_t is scaled
/// to mu F_n and the spring set to the one of that force, s = -(F_t +
/// gamma_t' v_t)/k_t. Returns the response, the new spring \[m\] and its
/// energy U = k_t |s|^2/2 \[J\]. The response's energy includes U; in a step
/// (`advance` > 0) its power is the work of F_t less the spring's gain
/// over the step, (-F_t.v_t dt - (U - `energy`))/dt with `energy` the
/// spring's energy after the last step \[J\]: what the dashpot and sliding
/// dissipate, and what the spring loses when k_t falls as the contact
/// unloads (Mindlin's micro-slip; it gains where k_t rises). At the
/// current state (`advance` = 0) it is the dashpot's gamma_t' |v_t|^2.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn respond_spring(
    c: &ContactKinematics,
    spring: Vec3,
    energy: f64,
    advance: f64,
    dt: f64,
    mu: f64,
    ratio: f64,
    damping: &Damping,
) -> (ContactResponse, Vec3, f64) {
    let (normal, f_el, gamma_t, k_n) = normal(c, damping);
    let k_t = ratio * k_n;
    let vt = c.tangential_velocity;
    let trial = spring + vt * advance;
    let f_trial = trial * -k_t - vt * gamma_t;
    let limit = mu * normal;
    let f2 = f_trial.norm_squared();
    let (tangential, s) = if f2 > limit * limit {
        let f = f_trial * (limit / math::sqrt(f2));
        (f, if k_t > 0.0 { (f + vt * gamma_t) * (-1.0 / k_t) } else { Vec3::zeros() })
    } else {
        (f_trial, trial)
    };
    let u = 0.5 * k_t * s.norm_squared();
    let power_t = if advance > 0.0 { -tangential.dot(&vt) - (u - energy) / dt } else { gamma_t * vt.norm_squared() };
    let response = ContactResponse {
        normal,
        tangential,
        energy: 0.4 * f_el * c.overlap + u,
        power: (normal - f_el) * c.overlap_rate + power_t,
    };
    (response, s, u)
}

/// `s` turned into the plane normal to the unit vector `n`, its length kept
/// (the spring follows the contact as the pair rolls).
#[inline(always)]
pub fn onto_plane(s: &Vec3, n: &Vec3) -> Vec3 {
    let len2 = s.norm_squared();
    if len2 == 0.0 {
        return *s;
    }
    let p = s - n * n.dot(s);
    let p2 = p.norm_squared();
    if p2 > 0.0 { p * math::sqrt(len2 / p2) } else { Vec3::zeros() }
}
