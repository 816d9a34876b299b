//! A stand-in specimen that needs no generation: an fcc block of touching
//! spheres cut to a sphere (or a bar), beams to the 12 nearest neighbours.
//!
//! **Not the paper's specimen** (that is [`crate::specimen`]: a compacted
//! random packing with Delaunay beams). It exists for fast tests and quick
//! experiments: built in milliseconds, it has the paper's materials, the
//! bidisperse radii (D_max, 0.95 D_max, alternating), the Weibull
//! thresholds of Eq. 6 drawn per beam id like generated specimens, and a
//! stress-free reference state. Its regular lattice makes cracks follow
//! lattice planes.

use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};
use shatter_kernel::weibull::{self, WeibullParams};

use super::ImpactSpecimen;
use crate::material::Material;
use crate::specimen::{Shape, trim};

/// The stand-in's thresholds: k = 3 with the scales of the previous
/// calibration (sessions 3-4: eps_0 0.01485, theta_0 2.23 deg), 2.7 times
/// weaker than the built-in ones, so that a sphere of a few hundred
/// particles breaks at the tests' speeds (the fast tests are about the
/// driver and the outputs, not the material).
pub const STAND_IN_THRESHOLDS: WeibullParams =
    WeibullParams { eps_0: 0.014845197055545123, theta_0: 0.038864635008994494, shape: 3.0 };

/// An fcc sphere of diameter `diameter` \[m\] (nearest neighbours
/// D_max = 0.5 mm apart), thresholds ([`STAND_IN_THRESHOLDS`]) drawn under `seed`.
pub fn fcc_sphere(diameter: f64, seed: u64) -> ImpactSpecimen {
    fcc_block(&Shape::Sphere { diameter }, seed)
}

/// The fcc stand-in cut to `shape` about a lattice site at the origin
/// (a sphere: [`fcc_sphere`]; a bar: e.g. the triaxial tests' small bars).
pub fn fcc_block(shape: &Shape, seed: u64) -> ImpactSpecimen {
    let material = Material::default();
    let d_max = 5.0e-4;
    let a = d_max * std::f64::consts::SQRT_2;
    let basis = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]];
    let extent = match *shape {
        Shape::Sphere { diameter } => diameter,
        Shape::Bar { size } => size.iter().copied().fold(0.0, f64::max),
    };
    let n = (extent / a).ceil() as i64 + 1;
    let mut particles = Vec::new();
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                for (b, o) in basis.iter().enumerate() {
                    let x = Vec3::new((i as f64 + o[0]) * a, (j as f64 + o[1]) * a, (k as f64 + o[2]) * a);
                    let r = if (i + j + k + b as i64) % 2 == 0 { 0.5 * d_max } else { 0.475 * d_max };
                    let keep = match *shape {
                        Shape::Sphere { diameter } => x.norm() + r <= 0.5 * diameter,
                        Shape::Bar { .. } => trim::inside(shape, &x, r),
                    };
                    if keep {
                        particles.push(ParticleInit::sphere(x, r, material.density));
                    }
                }
            }
        }
    }
    let cutoff = 1.1 * d_max;
    let mut beams = Vec::new();
    let thresholds = STAND_IN_THRESHOLDS;
    for i in 0..particles.len() {
        for j in i + 1..particles.len() {
            let (p, q) = (&particles[i], &particles[j]);
            if (q.position - p.position).norm() < cutoff {
                let reference = BeamReference::from_state(
                    p.position,
                    q.position,
                    Quat::identity(),
                    Quat::identity(),
                    p.radius,
                    q.radius,
                );
                let (eps_th, theta_th) = weibull::thresholds_for(seed, beams.len() as u64, &thresholds);
                beams.push(BeamInit { i: i as u32, j: j as u32, reference, eps_th, theta_th });
            }
        }
    }
    let volume_m3 = shape.volume();
    ImpactSpecimen { particles, beams, material, volume_m3, seed }
}
