//! docs/model.md, "Integrator": the Gear-6 predictor-corrector: error order on the harmonic
//! oscillator, stability, and the quaternion path (constant torque, free
//! rotation with the Taylor start).

use shatter_host::simulation::Simulation;
use shatter_kernel::Serial;
use shatter_kernel::gear;
use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::params::{GroupMotion, Model};
use shatter_suite::{RADIUS, elastic_model, sphere};

/// One period of x'' = -w^2 x (w = 1) from the exact initial derivatives;
/// returns the phase-space error sqrt(dx^2 + (dv/w)^2) and the amplitude.
fn oscillator(steps_per_period: usize, periods: usize) -> (f64, f64) {
    let dt = 2.0 * std::f64::consts::PI / steps_per_period as f64;
    // x = cos t: derivatives 1, 0, -1, 0, 1, 0 scaled by dt^k/k!.
    let mut r = [1.0, 0.0, -dt * dt / 2.0, 0.0, dt.powi(4) / 24.0, 0.0];
    for _ in 0..steps_per_period * periods {
        gear::predict(&mut r);
        let acc = -r[0];
        let delta = acc * dt * dt / 2.0 - r[2];
        gear::correct(&mut r, delta, 3.0 / 16.0);
    }
    let (x, v) = (r[0], r[1] / dt);
    let err = ((x - 1.0).powi(2) + v * v).sqrt();
    (err, (x * x + v * v).sqrt())
}

#[test]
fn harmonic_oscillator_error_is_fifth_order() {
    let (e1, _) = oscillator(100, 1); // w dt = 0.0628
    let (e2, _) = oscillator(200, 1); // w dt = 0.0314
    let slope = (e1 / e2).log2();
    assert!((4.8..5.3).contains(&slope), "slope {slope} ({e1:e}, {e2:e})");
    // The values docs/model.md, "Checks", quotes: 6.7e-8 and 2.0e-9.
    assert!((e1 / 6.7e-8 - 1.0).abs() < 0.1, "{e1:e}");
    assert!((e2 / 2.0e-9 - 1.0).abs() < 0.1, "{e2:e}");
}

#[test]
fn oscillator_decays_below_the_stability_limit_and_grows_above() {
    let amp = |wdt: f64| {
        let n = (2.0 * std::f64::consts::PI / wdt).round() as usize;
        oscillator(n, 100).1
    };
    let a30 = amp(0.30);
    assert!(a30 < 1.0 && a30 > 0.99, "amplitude after 100 periods at w dt = 0.3: {a30}");
    let a40 = amp(0.40);
    assert!(a40 > 1.01, "amplitude after 100 periods at w dt = 0.4: {a40}");
}

fn single(model: Model, omega: Vec3, group: u8) -> Simulation {
    let mut p = sphere(Vec3::zeros(), RADIUS);
    p.angular_velocity = omega;
    p.group = group;
    Simulation::new(model, &[p], &[]).unwrap()
}

#[test]
fn constant_torque_spins_up_linearly_and_keeps_unit_quaternion() {
    let torque = Vec3::new(1e-9, -2e-9, 3e-9);
    let mut model = elastic_model(1e-8);
    model.groups[1] = GroupMotion::loaded(Vec3::zeros(), torque);
    let mut sim = single(model, Vec3::zeros(), 1);
    let ip = sim.state.particles.inertia(0);
    let steps = 20_000;
    sim.run(steps, &Serial).unwrap();
    let t = steps as f64 * 1e-8;
    let w = sim.state.particles.angular_velocity(0);
    let exact = torque * (t / ip);
    assert!((w - exact).norm() < 1e-9 * exact.norm(), "omega {w:?} vs {exact:?}");
    let q = sim.state.particles.arena().q[0][0];
    assert!((q.norm() - 1.0).abs() < 1e-12);
}

/// The rotation angle between two unit quaternions [rad].
fn angle_between(a: &Quat, b: &Quat) -> f64 {
    let d = (a.conjugate() * b).normalize();
    2.0 * d.imag().norm().atan2(d.w.abs())
}

#[test]
fn free_rotation_stays_on_the_exact_orientation() {
    // The verified figure at w dt = 1e-2 is 1.5e-8 rad (docs/model.md,
    // "Checks"); the bounds follow the verified figures.
    for (wdt, bound) in [(1e-4, 1e-12), (1e-3, 1e-10), (1e-2, 2e-8)] {
        let dt = 1e-8;
        let omega = Vec3::new(1.0, 2.0, -0.5).normalize() * (wdt / dt);
        let mut sim = single(elastic_model(dt), omega, 0);
        let steps = 100_000u64;
        sim.run(steps, &Serial).unwrap();
        let t = steps as f64 * dt;
        let exact = nalgebra::UnitQuaternion::from_scaled_axis(omega * t);
        let q = sim.state.particles.orientation(0);
        let err = angle_between(&q, exact.quaternion());
        assert!(err < bound, "w dt = {wdt}: orientation error {err:e} rad");
        let w = sim.state.particles.angular_velocity(0);
        assert!((w - omega).norm() < 1e-8 * omega.norm(), "w dt = {wdt}: omega drift {:e}", (w - omega).norm());
    }
}

#[test]
fn prescribed_velocity_moves_exactly() {
    let mut model = elastic_model(1e-8);
    model.groups[2] =
        GroupMotion { velocity: Vec3::new(0.5, 0.0, 0.0), axes: [true, false, false], ..GroupMotion::FREE };
    model.groups[2].force = Vec3::new(1.0, 0.0, 1e-6);
    let mut sim = single(model, Vec3::zeros(), 2);
    sim.run(1000, &Serial).unwrap();
    let x = sim.state.particles.position(0);
    assert!((x.x - 0.5 * 1000.0 * 1e-8).abs() < 1e-18, "prescribed axis ignores the load: {}", x.x);
    let m = sim.state.particles.mass(0);
    let t = 1000.0 * 1e-8;
    assert!((x.z - 0.5 * 1e-6 / m * t * t).abs() < 1e-9 * x.z, "free axis follows the load: {}", x.z);
}
