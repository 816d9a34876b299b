//! Reset (docs/model.md, "Specimen", step 5): the relaxed cluster becomes the reference
//! state. The cluster is moved so that its centre of mass is the origin (a
//! rigid translation, done first so that the stored rest lengths are the
//! exact lengths of the stored positions), velocities are zeroed, and every
//! beam gets l0 = |x_j - x_i|, body-frame directions b_i, b_j, c_i, c_j
//! from the current orientations (docs/model.md, "Beam") and xi0 = max(0, R_i + R_j - l0)
//! ("Contacts"): the state is force-free.

use shatter_kernel::math::{Quat, Vec3, normalized};
use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};

/// The mass-weighted centre of `particles` \[m\].
pub fn centre_of_mass(particles: &[ParticleInit]) -> Vec3 {
    let m: f64 = particles.iter().map(|p| p.mass).sum();
    particles.iter().fold(Vec3::zeros(), |s, p| s + p.position * p.mass) / m
}

/// The largest |x - centre| + R over `particles` \[m\].
pub fn radius_about(particles: &[ParticleInit], centre: &Vec3) -> f64 {
    particles.iter().map(|p| (p.position - centre).norm() + p.radius).fold(0.0, f64::max)
}

/// The unit quaternion the kernel will hold for `q`: normalised until it no
/// longer changes, so that the body-frame vectors computed from it are
/// exactly those the force law sees.
pub fn settled_unit(q: &Quat) -> Quat {
    let mut u = normalized(q);
    for _ in 0..4 {
        let next = normalized(&u);
        if next == u {
            break;
        }
        u = next;
    }
    u
}

/// The reset state: particles moved by -`centre`, at rest, and `beams`
/// (their pairs; the old reference states are replaced) with references
/// from that state, still unbreakable.
pub fn reset(
    mut particles: Vec<ParticleInit>,
    beams: &[BeamInit],
    centre: &Vec3,
) -> (Vec<ParticleInit>, Vec<BeamInit>) {
    for p in &mut particles {
        p.position -= centre;
        p.velocity = Vec3::zeros();
        p.angular_velocity = Vec3::zeros();
        p.orientation = settled_unit(&p.orientation);
    }
    let beams = beams
        .iter()
        .map(|b| {
            let (a, c) = (&particles[b.i as usize], &particles[b.j as usize]);
            BeamInit {
                reference: BeamReference::from_state(
                    a.position,
                    c.position,
                    a.orientation,
                    c.orientation,
                    a.radius,
                    c.radius,
                ),
                ..*b
            }
        })
        .collect();
    (particles, beams)
}
