//! Hertz contact with viscoelastic damping and Coulomb-capped tangential
//! friction (docs/model.md, "Contacts"), for particle pairs and, through [`crate::plate`],
//! for the plate.
//!
//! Normal force F_n = max(0, F_el + F_d) with F_el = (4/3) E* sqrt(R_eff)
//! xi^(3/2); the max() removes the artificial attraction at the end of a
//! collision. The damping F_d follows the chosen reading of gamma_n ([`Damping`]).
//! Tangential force (Haff & Werner, the default form, which keeps
//! no history): F_t = -min(gamma_t' |v_t|, mu F_n) v_t/|v_t|.

use crate::math::Vec3;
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

/// Evaluates a contact with friction coefficient `mu` \[-\].
#[inline(always)]
pub fn respond(c: &ContactKinematics, mu: f64, damping: &Damping) -> ContactResponse {
    let k_h = 4.0 / 3.0 * c.e_star * libm::sqrt(c.r_eff);
    let sq = libm::sqrt(c.overlap);
    let f_el = k_h * c.overlap * sq;
    let (f_d, gamma_t) = match *damping {
        Damping::Rate { gamma_n, gamma_t } => (gamma_n * c.m_eff * c.overlap_rate, gamma_t * c.m_eff),
        Damping::Ratio { zeta_n, zeta_t } => {
            // k_n = dF_el/dxi = 2 E* sqrt(R_eff xi) = 1.5 k_H sqrt(xi).
            let crit = 2.0 * libm::sqrt(c.m_eff * 1.5 * k_h * sq);
            (zeta_n * crit * c.overlap_rate, zeta_t * crit)
        }
        Damping::Viscoelastic { a, gamma_t } => (1.5 * a * k_h * sq * c.overlap_rate, gamma_t * c.m_eff),
    };
    let normal = (f_el + f_d).max(0.0);
    let vt = c.tangential_velocity.norm();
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
