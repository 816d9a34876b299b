//! Energy bookkeeping (docs/model.md, "Checks" and "Time step"): Gear-6 loses a little
//! energy every step, 2 (1 - rho) per step for a mode whose amplification
//! matrix has spectral radius rho, so the tests compare the measured decay
//! with that prediction rather than with zero.

use nalgebra::{Matrix6, Vector6};
use shatter_host::simulation::Simulation;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::{Damping, PlateParams};
use shatter_kernel::weibull::{BeamStream, WeibullParams, uniform};
use shatter_kernel::{EnergyLedger, Serial};
use shatter_suite::{L0, RADIUS, fcc_block};

/// Spectral radius of the Gear-6 (c0 = 3/16) amplification matrix for
/// x'' = -w^2 x at `wdt` = w dt.
fn gear_radius(wdt: f64) -> f64 {
    let mut p = Matrix6::zeros();
    let binom = |n: usize, k: usize| (1..=k).fold(1.0, |a, i| a * (n + 1 - i) as f64 / i as f64);
    for k in 0..6 {
        for j in k..6 {
            p[(k, j)] = binom(j, k);
        }
    }
    let c = Vector6::new(3.0 / 16.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0);
    let g = Vector6::new(-wdt * wdt / 2.0, 0.0, -1.0, 0.0, 0.0, 0.0);
    let a = (Matrix6::identity() + c * g.transpose()) * p;
    a.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// Predicted relative energy loss of a mode at `wdt` over `steps` steps.
fn gear_loss(wdt: f64, steps: u64) -> f64 {
    1.0 - gear_radius(wdt).powf(2.0 * steps as f64)
}

#[test]
fn predicted_gear_losses_match_model_md() {
    // docs/model.md, "Checks": over 1e5 steps at dt = 1e-8 s the axial mode loses
    // 2.5e-5, torsion 5.0e-5, the top bending mode 4.2e-4.
    for (w, expected) in [(4.90e6, 2.5e-5), (5.48e6, 5.0e-5), (7.94e6, 4.2e-4)] {
        let loss = gear_loss(w * 1e-8, 100_000);
        assert!((loss / expected - 1.0).abs() < 0.1, "w = {w:e}: {loss:e} vs {expected:e}");
    }
}

enum Mode {
    Axial,
    Torsion,
    TopBending,
}

/// A free pair along x vibrating in one mode with amplitude `amp` (strain
/// or angle); returns the simulation and the mode's angular frequency.
fn vibrating_pair(mode: &Mode, amp: f64, dt: f64) -> (Simulation, f64) {
    // The Euler-Bernoulli pair of the published frequencies.
    let mut sim = shatter_suite::pair_with(shatter_suite::euler_bernoulli_model(dt), Vec3::x());
    let m = sim.state.particles.mass(0);
    let ip = sim.state.particles.inertia(0);
    let b = shatter_suite::euler_bernoulli_beam();
    let (ea, ei, gj) = (
        b.material.youngs_modulus * b.area(),
        b.material.youngs_modulus * b.second_moment(),
        b.shear_modulus() * b.polar_moment(),
    );
    let ps = &mut sim.state.particles;
    let w = match mode {
        Mode::Axial => {
            let w = (2.0 * ea / (L0 * m)).sqrt();
            let v0 = w * amp * L0 / 2.0;
            ps.set_velocity(0, Vec3::new(-v0, 0.0, 0.0));
            ps.set_velocity(1, Vec3::new(v0, 0.0, 0.0));
            w
        }
        Mode::Torsion => {
            let w = (2.0 * gj / (L0 * ip)).sqrt();
            let w0 = w * amp / 2.0;
            ps.set_angular_velocity(0, Vec3::new(-w0, 0.0, 0.0));
            ps.set_angular_velocity(1, Vec3::new(w0, 0.0, 0.0));
            w
        }
        Mode::TopBending => {
            // Both ends rotate alike, the relative translation cancels the
            // angular momentum: omega^2 = 6EI/l0 (1/I + 4/(m L^2)).
            let w = (6.0 * ei / L0 * (1.0 / ip + 4.0 / (m * L0 * L0))).sqrt();
            let spin = w * amp / (1.0 + 4.0 * ip / (m * L0 * L0));
            let udot = -4.0 * ip * spin / (m * L0);
            ps.set_angular_velocity(0, Vec3::new(0.0, 0.0, spin));
            ps.set_angular_velocity(1, Vec3::new(0.0, 0.0, spin));
            ps.set_velocity(0, Vec3::new(0.0, -udot / 2.0, 0.0));
            ps.set_velocity(1, Vec3::new(0.0, udot / 2.0, 0.0));
            w
        }
    };
    (sim, w)
}

fn mechanical(e: &EnergyLedger) -> f64 {
    e.kinetic() + e.stored()
}

#[test]
fn free_beam_conserves_energy_at_small_dt() {
    for mode in [Mode::Axial, Mode::Torsion, Mode::TopBending] {
        let (mut sim, _) = vibrating_pair(&mode, 1e-5, 1e-9);
        let e0 = mechanical(&sim.run(0, &Serial).unwrap().energy);
        let e1 = mechanical(&sim.run(100_000, &Serial).unwrap().energy);
        assert!(((e1 - e0) / e0).abs() < 2e-5, "dE/E = {:e}", (e1 - e0) / e0);
    }
}

#[test]
fn free_beam_decays_monotonically_as_gear_predicts() {
    for mode in [Mode::Axial, Mode::Torsion, Mode::TopBending] {
        let (mut sim, w) = vibrating_pair(&mode, 1e-4, 1e-8);
        let steps = 100_000u64;
        let e0 = mechanical(&sim.run(0, &Serial).unwrap().energy);
        // Sample whole periods apart so the comparison is phase-free.
        let period = (2.0 * std::f64::consts::PI / (w * 1e-8)).round() as u64;
        let mut last = e0;
        let mut done = 0;
        while done + period * 10 <= steps {
            for _ in 0..period * 10 {
                sim.step(&Serial).unwrap();
            }
            done += period * 10;
            let e = mechanical(&sim.state.energy);
            assert!(e <= last * (1.0 + 1e-9), "energy grew from {last:e} to {e:e}");
            last = e;
        }
        let loss = 1.0 - last / e0;
        let predicted = gear_loss(w * 1e-8, done);
        assert!(loss.abs() < 1e-3);
        assert!((loss / predicted - 1.0).abs() < 0.2, "w = {w:e}: loss {loss:e} vs Gear {predicted:e}");
    }
}

#[test]
fn undamped_cluster_decays_no_faster_than_the_top_mode() {
    // About 100 particles, FCC with beams to the 12 nearest neighbours.
    let a = 2f64.sqrt() * 2.0 * RADIUS;
    let (mut ps, bs) = fcc_block([3, 3, 3], a, 0.0, 1.1 * 2.0 * RADIUS, None, 3, 0.0);
    assert_eq!(ps.len(), 108);
    let mut rng = BeamStream::new(11, 0);
    for p in &mut ps {
        p.velocity = Vec3::new(uniform(&mut rng) - 0.5, uniform(&mut rng) - 0.5, uniform(&mut rng) - 0.5) * 0.02;
        p.angular_velocity =
            Vec3::new(uniform(&mut rng) - 0.5, uniform(&mut rng) - 0.5, uniform(&mut rng) - 0.5) * 100.0;
    }
    let mut sim = Simulation::new(shatter_suite::elastic_model(1e-8), &ps, &bs).unwrap();
    let e0 = sim.run(0, &Serial).unwrap().energy.total();
    let steps = 15_000;
    let e1 = sim.run(steps, &Serial).unwrap().energy.total();
    let decay = 1.0 - e1 / e0;
    // docs/model.md, "Time step": w_max dt is about 0.20 for this lattice, up to 0.28 in
    // disordered specimens; bound by 0.25 and require no growth.
    let bound = gear_loss(0.25, steps);
    assert!(decay > -1e-6, "energy grew: {decay:e}");
    assert!(decay < bound, "decay {decay:e} exceeds the top-mode Gear loss {bound:e}");
}

/// A block hitting the plate with breakable beams: kinetic + stored +
/// dissipated + released stays constant. Each break is a jump in the force
/// that the multistep history of Gear-6 absorbs with a small error, so the
/// balance closes to a few 1e-4 of the initial kinetic energy with about a
/// thousand breaks (and to 1e-6 without breaking).
/// The previous calibration's thresholds (2.7 times weaker than the
/// built-in ones), so that the 4 x 4 x 4 block breaks about a thousand
/// beams at 60 m/s.
const WEAK: WeibullParams = WeibullParams { eps_0: 0.014845197055545123, theta_0: 0.038864635008994494, shape: 3.0 };

fn impact_balance(damped: bool, breaking: bool) -> (f64, usize, EnergyLedger) {
    let a = 2f64.sqrt() * 2.0 * RADIUS * 1.02;
    let (mut ps, bs) = fcc_block([4, 4, 4], a, 1e-5, 1.2 * 2.0 * RADIUS, Some(&WEAK), 5, 1e-7);
    for p in &mut ps {
        p.velocity = Vec3::new(0.0, 0.0, -60.0);
    }
    let mut model = shatter_suite::elastic_model(1e-8);
    model.plate = Some(PlateParams::default());
    model.breaking.enabled = breaking;
    // The squared rule breaks about a thousand beams here (tension-only a
    // few dozen): the balance is tested under many breaks.
    model.breaking.strain_rule = shatter_kernel::params::StrainRule::Squared;
    if damped {
        model.contact.damping = Damping::Ratio { zeta_n: 0.25, zeta_t: 0.05 };
    }
    let mut sim = Simulation::new(model, &ps, &bs).unwrap();
    let start = sim.run(0, &Serial).unwrap().energy;
    let mut worst = 0.0f64;
    for _ in 0..8 {
        let e = sim.run(500, &Serial).unwrap().energy;
        worst = worst.max(((e.total() - start.total()) / start.kinetic()).abs());
    }
    (worst, sim.state.beams.broken_count(), sim.state.energy)
}

#[test]
fn energy_balance_closes_with_damping_and_breaking() {
    let (drift, broken, e) = impact_balance(true, true);
    assert!(e.released_breaking > 0.0 && e.dissipated_contacts > 0.0, "{e:?}");
    assert!(broken > 100, "only {broken} beams broke");
    assert!(drift < 5e-4, "energy balance off by {drift:e} of the initial kinetic energy: {e:?}");
    let (drift, broken, e) = impact_balance(false, true);
    assert!(broken > 100 && e.dissipated_contacts == 0.0);
    assert!(drift < 1e-3, "undamped with breaking: off by {drift:e}");
    let (drift, _, _) = impact_balance(true, false);
    assert!(drift < 1e-5, "damped without breaking: off by {drift:e}");
}

/// docs/model.md, "Checks" (beam, item 7): the free pair's axial mode at sqrt(2 EA/(l0 m)) =
/// 4.90e6 rad/s and its highest coupled bending/rotation mode at 7.94e6
/// rad/s, measured from the simulated motion (zero crossings of the mode's
/// coordinate).
#[test]
fn two_particle_eigenfrequencies() {
    for (mode, expected) in [(Mode::Axial, 4.90e6), (Mode::TopBending, 7.94e6)] {
        let dt = 1e-10;
        let (mut sim, w) = vibrating_pair(&mode, 1e-6, dt);
        assert!((w / expected - 1.0).abs() < 2e-3, "analytic {w:e} vs docs/model.md {expected:e}");
        sim.run(0, &Serial).unwrap();
        let coord = |s: &Simulation| match mode {
            Mode::Axial => (s.state.particles.position(1) - s.state.particles.position(0)).norm() - L0,
            _ => s.state.particles.orientation(0).imag().z,
        };
        // Times of upward zero crossings, linearly interpolated.
        let (mut prev, mut crossings) = (coord(&sim), Vec::new());
        for k in 1..=80_000u64 {
            sim.step(&Serial).unwrap();
            let c = coord(&sim);
            if prev < 0.0 && c >= 0.0 {
                crossings.push((k as f64 - c / (c - prev)) * dt);
            }
            prev = c;
        }
        assert!(crossings.len() >= 4, "{} crossings", crossings.len());
        let periods = (crossings.len() - 1) as f64;
        let measured = 2.0 * std::f64::consts::PI * periods / (crossings.last().unwrap() - crossings[0]);
        assert!((measured / expected - 1.0).abs() < 3e-3, "measured {measured:e} rad/s vs {expected:e}");
    }
}
