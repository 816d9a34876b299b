//! The rigid, immovable target plate z = z_w with normal +z (docs/model.md, "Plate"):
//! the Hertz law of [`crate::hertz`] with R_eff = R_i, m_eff = m_i and the
//! plate's own modulus.

use crate::hertz::{self, ContactKinematics};
use crate::math::Vec3;
use crate::params::Damping;

/// Force, torque, energy and dissipation of one particle on the plate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlateResponse {
    /// Force on the particle \[N\].
    pub force: Vec3,
    /// Torque on the particle \[N m\].
    pub torque: Vec3,
    /// Elastic energy \[J\].
    pub energy: f64,
    /// Dissipated power \[W\].
    pub power: f64,
}

/// The plate's action on a particle at `x` \[m\] moving with `v` \[m/s\] and
/// spinning with `omega` \[rad/s\], radius `r` \[m\], mass `m` \[kg\], against the
/// plate at height `z_w` \[m\] with effective modulus `e_star` \[Pa\]. `None`
/// when the particle does not touch the plate.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn respond(
    x: &Vec3,
    v: &Vec3,
    omega: &Vec3,
    r: f64,
    m: f64,
    z_w: f64,
    e_star: f64,
    mu: f64,
    damping: &Damping,
) -> Option<PlateResponse> {
    let overlap = r - (x.z - z_w);
    if overlap <= 0.0 {
        return None;
    }
    let arm = Vec3::new(0.0, 0.0, -r);
    let vc = v + omega.cross(&arm);
    let c = ContactKinematics {
        overlap,
        overlap_rate: -v.z,
        tangential_velocity: Vec3::new(vc.x, vc.y, 0.0),
        r_eff: r,
        m_eff: m,
        e_star,
    };
    let h = hertz::respond(&c, mu, damping);
    Some(PlateResponse {
        force: Vec3::new(0.0, 0.0, h.normal) + h.tangential,
        torque: arm.cross(&h.tangential),
        energy: h.energy,
        power: h.power,
    })
}
