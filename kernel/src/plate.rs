//! The rigid, immovable target plate z = z_w with normal +z (docs/model.md, "Plate"):
//! the Hertz law of [`crate::hertz`] with R_eff = R_i, m_eff = m_i and the
//! plate's own modulus.

use crate::contacts::Body;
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

/// The plate's kinematics for particle `b` (see [`respond`]) and its
/// contact lever arm \[m\]; `None` off the plate.
#[inline(always)]
fn kinematics(b: &Body, z_w: f64, e_star: f64) -> Option<(Vec3, ContactKinematics)> {
    let overlap = b.r - (b.x.z - z_w);
    if overlap <= 0.0 {
        return None;
    }
    let arm = Vec3::new(0.0, 0.0, -b.r);
    let vc = b.v + b.omega.cross(&arm);
    let c = ContactKinematics {
        overlap,
        overlap_rate: -b.v.z,
        tangential_velocity: Vec3::new(vc.x, vc.y, 0.0),
        r_eff: b.r,
        m_eff: b.m,
        e_star,
    };
    Some((arm, c))
}

fn response(arm: &Vec3, h: &hertz::ContactResponse) -> PlateResponse {
    PlateResponse {
        force: Vec3::new(0.0, 0.0, h.normal) + h.tangential,
        torque: arm.cross(&h.tangential),
        energy: h.energy,
        power: h.power,
    }
}

/// The plate's action on particle `b` against the plate at height `z_w`
/// \[m\] with effective modulus `e_star` \[Pa\] and friction `mu` \[-\], under
/// the history-free tangential law. `None` when the particle does not touch
/// the plate.
#[inline(always)]
pub fn respond(b: &Body, z_w: f64, e_star: f64, mu: f64, damping: &Damping) -> Option<PlateResponse> {
    let (arm, c) = kinematics(b, z_w, e_star)?;
    Some(response(&arm, &hertz::respond(&c, mu, damping)))
}

/// What a Cundall-Strack plate contact needs besides the particle.
#[derive(Clone, Copy, Debug)]
pub struct PlateSpring {
    /// The particle's plate spring of the last step \[m\].
    pub spring: Vec3,
    /// Its energy after the last step \[J\].
    pub energy: f64,
    /// k_t/k_n \[-\].
    pub ratio: f64,
    /// The spring's advance (dt in a step, 0 at the current state) \[s\].
    pub advance: f64,
    /// The time step \[s\].
    pub dt: f64,
}

/// [`respond`] under the Cundall-Strack law of [`hertz::respond_spring`];
/// returns the response, the new spring \[m\] and its energy \[J\] (`None`
/// off the plate, where the spring is zero).
#[inline(always)]
pub fn respond_spring(
    b: &Body,
    z_w: f64,
    e_star: f64,
    mu: f64,
    damping: &Damping,
    sp: &PlateSpring,
) -> Option<(PlateResponse, Vec3, f64)> {
    let (arm, c) = kinematics(b, z_w, e_star)?;
    let s = hertz::onto_plane(&sp.spring, &Vec3::new(0.0, 0.0, 1.0));
    let (h, s, u) = hertz::respond_spring(&c, s, sp.energy, sp.advance, sp.dt, mu, sp.ratio, damping);
    Some((response(&arm, &h), s, u))
}
