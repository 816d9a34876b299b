//! Errors are values: a full arena, a bad parameter or a non-finite state
//! returns a `KernelError` that names what is wrong, never a panic.

use shatter_host::simulation::Simulation;
use shatter_host::storage::VecStorage;
use shatter_kernel::math::Vec3;
use shatter_kernel::sets::{BeamArena, BeamInit, ParticleArena};
use shatter_kernel::{BeamSet, Capacity, KernelError, ParticleSet, Serial};
use shatter_suite::{L0, RADIUS, beam, elastic_model, fcc_block, sphere};

#[test]
fn a_full_particle_arena_is_an_error() {
    let mut ps = ParticleSet::new(ParticleArena::<VecStorage>::allocate(1), 1e-8).unwrap();
    ps.push(sphere(Vec3::zeros(), RADIUS)).unwrap();
    let e = ps.push(sphere(Vec3::x(), RADIUS)).unwrap_err();
    assert_eq!(e, KernelError::CapacityExceeded { what: "particles", capacity: 1 });
    assert_eq!(e.to_string(), "arena `particles` is full (capacity 1)");
}

#[test]
fn mismatched_buffers_are_an_error() {
    let mut a = ParticleArena::<VecStorage>::allocate(4);
    a.mass.pop();
    let e = ParticleSet::new(a, 1e-8).err().unwrap();
    assert_eq!(e, KernelError::ArenaMismatch { what: "particles.mass", expected: 4, found: 3 });
}

#[test]
fn bad_particles_and_beams_are_refused() {
    let mut ps = ParticleSet::new(ParticleArena::<VecStorage>::allocate(4), 1e-8).unwrap();
    let mut p = sphere(Vec3::zeros(), RADIUS);
    p.position.x = f64::NAN;
    assert!(matches!(ps.push(p), Err(KernelError::BadParameter { .. })));
    let mut p = sphere(Vec3::zeros(), RADIUS);
    p.radius = -1.0;
    assert!(matches!(ps.push(p), Err(KernelError::BadParameter { name: "particle.radius", .. })));
    let good = [sphere(Vec3::zeros(), RADIUS), sphere(Vec3::new(L0, 0.0, 0.0), RADIUS)];
    let mut bs = BeamSet::new(BeamArena::<VecStorage>::allocate(2)).unwrap();
    let mut b = beam(&good, 0, 1, (1e-2, 1e-2));
    b.eps_th = f64::NAN;
    assert!(matches!(bs.push(b), Err(KernelError::BadParameter { name: "beam.eps_th", .. })));
    let same = BeamInit { j: 0, ..beam(&good, 0, 1, (1e-2, 1e-2)) };
    assert!(matches!(bs.push(same), Err(KernelError::BadIndex { .. })));
}

#[test]
fn a_beam_to_a_missing_particle_is_an_error() {
    let ps = [sphere(Vec3::zeros(), RADIUS), sphere(Vec3::new(L0, 0.0, 0.0), RADIUS)];
    let b = BeamInit { j: 7, ..beam(&ps, 0, 1, (1e-2, 1e-2)) };
    let mut sim = Simulation::new(elastic_model(1e-8), &ps, &[b]).unwrap();
    assert_eq!(sim.step(&Serial).unwrap_err(), KernelError::BadIndex { what: "beam", index: 7 });
}

#[test]
fn bad_model_parameters_are_errors() {
    let ps = [sphere(Vec3::zeros(), RADIUS)];
    for (name, edit) in [
        ("dt", Box::new(|m: &mut shatter_kernel::Model| m.dt = -1.0) as Box<dyn Fn(&mut shatter_kernel::Model)>),
        ("beam.youngs_modulus", Box::new(|m| m.beam.material.youngs_modulus = f64::NAN)),
        ("contact.poisson_ratio", Box::new(|m| m.contact.poisson_ratio = 0.7)),
        ("gear_c0", Box::new(|m| m.gear_c0 = 0.0)),
    ] {
        let mut sim = Simulation::new(elastic_model(1e-8), &ps, &[]).unwrap();
        edit(&mut sim.model);
        match sim.step(&Serial) {
            Err(KernelError::BadParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: expected BadParameter, got {other:?}"),
        }
    }
}

#[test]
fn too_many_contacts_is_an_error() {
    let (ps, bs) = fcc_block([2, 2, 2], 0.6e-3, 0.0, 0.5e-3, None, 1, 0.0);
    let mut cap = Capacity::for_sets(ps.len(), bs.len());
    cap.contacts = 1;
    let mut sim = Simulation::with_capacity(elastic_model(1e-8), &ps, &[], cap).unwrap();
    // Squeeze the block so many particles overlap.
    for i in 0..ps.len() {
        let x = sim.state.particles.position(i);
        sim.state.particles.set_position(i, x * 0.6);
    }
    assert_eq!(sim.step(&Serial).unwrap_err(), KernelError::CapacityExceeded { what: "contacts", capacity: 1 });
}

#[test]
fn a_non_finite_state_is_an_error() {
    let ps = [sphere(Vec3::zeros(), RADIUS), sphere(Vec3::new(L0, 0.0, 0.0), RADIUS)];
    let mut sim = Simulation::new(elastic_model(1e-8), &ps, &[beam(&ps, 0, 1, (1e9, 1e9))]).unwrap();
    sim.run(10, &Serial).unwrap();
    sim.state.particles.set_velocity(1, Vec3::new(f64::INFINITY, 0.0, 0.0));
    match sim.step(&Serial) {
        Err(KernelError::NonFinite { .. }) => {}
        other => panic!("expected NonFinite, got {other:?}"),
    }
}
