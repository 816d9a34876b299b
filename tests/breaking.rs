//! docs/model.md, "Breaking": the breaking rule on single beams, the events it reports,
//! and what a broken beam leaves behind (no force, its initial overlap).

use shatter_host::simulation::Simulation;
use shatter_kernel::Serial;
use shatter_kernel::breaking::{self, Deformation};
use shatter_kernel::events::BreakMode;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::{AngleRule, BOND_FRICTION, BondedContact, BreakingParams, CompressionRule, StrainRule};
use shatter_suite::{L0, RADIUS, beam, elastic_model, sphere};

fn check(strain: f64, angle_i: f64, angle_j: f64, twist: f64, p: &BreakingParams) -> Option<BreakMode> {
    breaking::check(&Deformation::planar(strain, angle_i, angle_j, twist), 0.01, 0.05, p)
}

#[test]
fn rule_combines_strain_squared_and_angle_linearly() {
    let p = BreakingParams { strain_rule: StrainRule::TensionOnly, ..BreakingParams::default() };
    assert_eq!(check(0.0099, 0.0, 0.0, 0.0, &p), None);
    assert_eq!(check(0.0101, 0.0, 0.0, 0.0, &p), Some(BreakMode::Stretch));
    assert_eq!(check(0.0, 0.0, 0.0501, 0.0, &p), Some(BreakMode::Bend));
    // (0.8)^2 + 0.4 = 1.04: neither term alone, both together.
    assert_eq!(check(0.008, 0.02, 0.0, 0.0, &p), Some(BreakMode::Both));
    assert_eq!(check(0.007, 0.02, 0.0, 0.0, &p), None);
    // Twist is not in the default rule, but in the optional one.
    assert_eq!(check(0.0, 0.0, 0.0, 0.2, &p), None);
    let twist = BreakingParams { angle_rule: AngleRule::BendingAndTwist, ..p };
    assert_eq!(check(0.0, 0.0, 0.0, 0.2, &twist), Some(BreakMode::Bend));
    // Compression breaks only under the literal squared rule; tension-only
    // is the default.
    assert_eq!(check(-0.02, 0.0, 0.0, 0.0, &p), None);
    assert_eq!(BreakingParams::default().strain_rule, StrainRule::TensionOnly);
    let squared = BreakingParams { strain_rule: StrainRule::Squared, ..p };
    assert_eq!(check(-0.02, 0.0, 0.0, 0.0, &squared), Some(BreakMode::Stretch));
}

/// Compression and the angle term (docs/model.md, "Breaking"): under
/// `Holds` a compressed beam never breaks, at any angle; under `Friction`
/// the angle threshold rises by mu_b |eps|/eps_th, and tension is as before.
#[test]
fn compression_rules_strengthen_only_compressed_beams() {
    assert_eq!(BreakingParams::default().compression, CompressionRule::Friction { mu: BOND_FRICTION });
    let p = BreakingParams { compression: CompressionRule::Unaffected, ..BreakingParams::default() };
    // eps_th = 0.01, theta_th = 0.05 (see `check`).
    assert_eq!(check(-0.005, 0.06, 0.0, 0.0, &p), Some(BreakMode::Bend));
    let holds = BreakingParams { compression: CompressionRule::Holds, ..p };
    assert_eq!(check(-0.005, 3.0, 3.0, 0.0, &holds), None);
    assert_eq!(check(-1e-12, 0.06, 0.0, 0.0, &holds), None);
    assert_eq!(check(0.0, 0.0501, 0.0, 0.0, &holds), Some(BreakMode::Bend));
    assert_eq!(check(0.0101, 0.0, 0.0, 0.0, &holds), Some(BreakMode::Stretch));
    let mc = BreakingParams { compression: CompressionRule::Friction { mu: 1.0 }, ..p };
    // eps = -0.005: theta_th' = 0.05 (1 + 0.5) = 0.075.
    assert_eq!(breaking::angle_threshold(-0.005, 0.01, 0.05, mc.compression), 0.05 * 1.5);
    assert_eq!(check(-0.005, 0.074, 0.0, 0.0, &mc), None);
    assert_eq!(check(-0.005, 0.0751, 0.0, 0.0, &mc), Some(BreakMode::Bend));
    // Tension: the printed rule.
    assert_eq!(breaking::angle_threshold(0.004, 0.01, 0.05, mc.compression), 0.05);
    assert_eq!(check(0.005, 0.0376, 0.0, 0.0, &mc), Some(BreakMode::Both));
    assert_eq!(check(0.005, 0.0374, 0.0, 0.0, &mc), None);
    // mu_b = 0 is the printed rule.
    let none = BreakingParams { compression: CompressionRule::Friction { mu: 0.0 }, ..p };
    assert_eq!(check(-0.005, 0.0501, 0.0, 0.0, &none), Some(BreakMode::Bend));
}

/// A pair pulled apart at 2 m/s per particle (strain amplitude 1.6e-3)
/// breaks when the strain reaches eps_th, and reports one event.
#[test]
fn pulled_pair_breaks_once_at_its_strain_threshold() {
    let mut ps = [sphere(Vec3::zeros(), RADIUS), sphere(Vec3::new(L0, 0.0, 0.0), RADIUS)];
    let eps_th = 1e-3;
    let b = beam(&ps, 0, 1, (eps_th, 1e9));
    ps[0].velocity = Vec3::new(-2.0, 0.0, 0.0);
    ps[1].velocity = Vec3::new(2.0, 0.0, 0.0);
    let mut sim = Simulation::new(elastic_model(1e-9), &ps, &[b]).unwrap();
    sim.run(0, &Serial).unwrap();
    let mut events = Vec::new();
    let mut max_strain: f64 = 0.0;
    for _ in 0..20_000 {
        let r = sim.step(&Serial).unwrap();
        events.extend_from_slice(sim.stepper.events().as_slice());
        sim.stepper.events_mut().clear();
        let d = (sim.state.particles.position(1) - sim.state.particles.position(0)).norm();
        if events.is_empty() {
            max_strain = max_strain.max(d / L0 - 1.0);
        }
        assert!(r.broken <= 1);
    }
    assert_eq!(events.len(), 1, "exactly one break event");
    let e = &events[0];
    assert_eq!(e.mode, BreakMode::Stretch);
    assert_eq!(e.beam, 0);
    assert!(max_strain < eps_th, "intact beyond the threshold: {max_strain}");
    assert!(max_strain > 0.95 * eps_th, "broke too early: {max_strain}");
    assert!((e.midpoint - Vec3::new(L0 / 2.0, 0.0, 0.0)).norm() < 1e-12, "midpoint {:?}", e.midpoint);
    assert!((e.time - e.step as f64 * 1e-9).abs() < 1e-15);
    assert!(sim.state.beams.is_broken(0) || sim.state.beams.broken_count() == 1);
    // Once broken the pair flies apart freely.
    let v = sim.state.particles.velocity(1).x;
    sim.run(1000, &Serial).unwrap();
    assert_eq!(sim.state.particles.velocity(1).x, v, "a broken beam carries no force");
    assert!(sim.state.energy.released_breaking > 0.0);
}

#[test]
fn bent_pair_breaks_by_bending() {
    let mut ps = [sphere(Vec3::zeros(), RADIUS), sphere(Vec3::new(L0, 0.0, 0.0), RADIUS)];
    let b = beam(&ps, 0, 1, (1e9, 1e-3));
    // Opposite spins excite pure bending: amplitude 5e3/3.87e6 = 1.3e-3 rad.
    ps[0].angular_velocity = Vec3::new(0.0, 0.0, 5e3);
    ps[1].angular_velocity = Vec3::new(0.0, 0.0, -5e3);
    let mut sim = Simulation::new(elastic_model(1e-9), &ps, &[b]).unwrap();
    let mut mode = None;
    for _ in 0..20_000 {
        sim.step(&Serial).unwrap();
        if let Some(e) = sim.stepper.events().as_slice().first() {
            mode = Some(e.mode);
            break;
        }
    }
    assert_eq!(mode, Some(BreakMode::Bend));
}

#[test]
fn bonded_pair_keeps_its_initial_overlap_after_breaking() {
    // Two overlapping particles joined by a beam: the reference state is
    // force-free, and stays so when the beam has broken (no repulsive kick).
    let ps = [sphere(Vec3::zeros(), RADIUS), sphere(Vec3::new(0.9 * 2.0 * RADIUS, 0.0, 0.0), RADIUS)];
    let b = beam(&ps, 0, 1, (1e9, 1e9));
    assert!(b.reference.xi0 > 0.0);
    let mut sim = Simulation::new(elastic_model(1e-8), &ps, &[b]).unwrap();
    sim.run(0, &Serial).unwrap();
    assert!(sim.stepper.forces()[0].norm() < 1e-12, "reference state not force-free");
    sim.state.beams.break_beam(0);
    sim.run(100, &Serial).unwrap();
    assert!(sim.state.particles.velocity(0).norm() < 1e-12, "broken bonded pair kicked apart");
    // Pressing it further does make contact.
    sim.state.particles.set_position(1, Vec3::new(0.85 * 2.0 * RADIUS, 0.0, 0.0));
    sim.run(0, &Serial).unwrap();
    assert!(sim.stepper.forces()[1].x > 0.0, "contact beyond the initial overlap repels");
}

/// Under `BondedContact::Excluded` a bonded pair pressed beyond its initial
/// overlap feels only its beam (the beam's axial force, F = E_b A/l0 |dL|);
/// under the default `Hertz` the contact adds its repulsion on top; once the
/// beam broke, the excluded pair's contact acts as the default's.
#[test]
fn excluded_bonded_contact_acts_only_once_the_beam_broke() {
    let ps = [sphere(Vec3::zeros(), RADIUS), sphere(Vec3::new(2.0 * RADIUS, 0.0, 0.0), RADIUS)];
    let b = beam(&ps, 0, 1, (1e9, 1e9));
    let pressed = |law: BondedContact, broken: bool| {
        let mut model = elastic_model(1e-8);
        model.contact.bonded = law;
        let mut sim = Simulation::new(model, &ps, &[b]).unwrap();
        if broken {
            sim.state.beams.break_beam(0);
        }
        sim.state.particles.set_position(1, Vec3::new(0.97 * 2.0 * RADIUS, 0.0, 0.0));
        sim.run(0, &Serial).unwrap();
        sim.stepper.forces()[1].x
    };
    let (hertz, excluded) = (pressed(BondedContact::Hertz, false), pressed(BondedContact::Excluded, false));
    let undamped = pressed(BondedContact::Undamped, false);
    let beam_only = {
        let k = shatter_kernel::beam::BeamStiffness::from_params(&elastic_model(1e-8).beam);
        k.ea / L0 * 0.03 * 2.0 * RADIUS
    };
    assert!((excluded - beam_only).abs() < 1e-6 * beam_only, "excluded: {excluded} N, the beam alone: {beam_only} N");
    assert!(hertz > 1.01 * excluded, "the Hertz reading adds the contact: {hertz} N against {excluded} N");
    // At rest the contact's damping does nothing: undamped equals Hertz.
    assert_eq!(undamped, hertz);
    let (hertz_broken, excluded_broken) = (pressed(BondedContact::Hertz, true), pressed(BondedContact::Excluded, true));
    assert!(excluded_broken > 0.0);
    assert_eq!(excluded_broken, hertz_broken);
}
