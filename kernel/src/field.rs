//! The central attraction and global viscous damping used while compacting
//! and relaxing a specimen (docs/model.md, "Field" and "Specimen"). Off in impacts.

use crate::math::{self, Vec3};
use crate::params::{Attraction, FieldParams};

/// The field's action on one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldResponse {
    /// Force \[N\].
    pub force: Vec3,
    /// Torque \[N m\].
    pub torque: Vec3,
    /// Potential energy in the attraction \[J\].
    pub potential: f64,
    /// Power dissipated by the global damping \[W\].
    pub power: f64,
}

/// The field on a particle at `x` \[m\] with velocity `v` \[m/s\], angular
/// velocity `omega` \[rad/s\], mass `m` \[kg\] and inertia `inertia` \[kg m^2\].
#[inline(always)]
pub fn respond(p: &FieldParams, x: &Vec3, v: &Vec3, omega: &Vec3, m: f64, inertia: f64) -> FieldResponse {
    let r = x - p.center;
    let (force, potential) = match p.attraction {
        Attraction::None => (Vec3::zeros(), 0.0),
        Attraction::Constant(g) => {
            let d = math::norm(&r);
            if d > 0.0 { (r * (-m * g / d), m * g * d) } else { (Vec3::zeros(), 0.0) }
        }
        Attraction::Harmonic(k) => (r * (-m * k), 0.5 * m * k * r.norm_squared()),
    };
    let g = p.damping;
    FieldResponse {
        force: force - v * (g * m),
        torque: omega * (-g * inertia),
        potential,
        power: g * (m * v.norm_squared() + inertia * omega.norm_squared()),
    }
}
