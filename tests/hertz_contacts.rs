//! docs/model.md, "Checks" (contacts): Hertz collisions of two particles and of a particle with
//! the plate, elastic and viscoelastic.

use shatter_host::simulation::Simulation;
use shatter_kernel::Serial;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::{Damping, Model, PlateParams};
use shatter_suite::{RADIUS, elastic_model, sphere};

struct Collision {
    duration: f64,
    restitution: f64,
    max_overlap: f64,
}

/// Two equal particles (R = 0.25 mm) approaching head-on with relative
/// speed `v` [m/s] along x, starting just apart.
fn head_on(v: f64, model: Model) -> Collision {
    let dt = model.dt;
    let gap = 1e-9;
    let mut a = sphere(Vec3::zeros(), RADIUS);
    let mut b = sphere(Vec3::new(2.0 * RADIUS + gap, 0.0, 0.0), RADIUS);
    a.velocity = Vec3::new(0.5 * v, 0.0, 0.0);
    b.velocity = Vec3::new(-0.5 * v, 0.0, 0.0);
    let mut sim = Simulation::new(model, &[a, b], &[]).unwrap();
    sim.run(0, &Serial).unwrap();
    let (mut steps_in_contact, mut max_overlap, mut started) = (0u64, 0.0f64, false);
    for _ in 0..10_000_000 {
        let r = sim.step(&Serial).unwrap();
        let d = (sim.state.particles.position(1) - sim.state.particles.position(0)).norm();
        if r.contacts > 0 {
            started = true;
            steps_in_contact += 1;
            max_overlap = max_overlap.max(2.0 * RADIUS - d);
        } else if started {
            break;
        }
    }
    let rel = sim.state.particles.velocity(0) - sim.state.particles.velocity(1);
    Collision { duration: steps_in_contact as f64 * dt, restitution: -rel.x / v, max_overlap }
}

#[test]
fn elastic_collision_matches_hertz() {
    for (v, xi_max, t_c) in [(1.0, 1.944e-6, 5.72e-6), (10.0, 1.227e-5, 3.61e-6)] {
        let c = head_on(v, elastic_model(1e-9));
        assert!((c.duration / t_c - 1.0).abs() < 2e-3, "v = {v}: duration {:e} vs {t_c:e}", c.duration);
        assert!((c.max_overlap / xi_max - 1.0).abs() < 2e-3, "v = {v}: overlap {:e} vs {xi_max:e}", c.max_overlap);
        assert!((c.restitution - 1.0).abs() < 1e-6, "v = {v}: restitution {}", c.restitution);
    }
}

/// Müller & Pöschel (PRE 84, 2011) Padé approximation of the restitution
/// of viscoelastic spheres.
fn pade(v: f64, a: f64, e_star: f64, r_eff: f64, m_eff: f64) -> f64 {
    let k_h = 4.0 / 3.0 * e_star * r_eff.sqrt();
    let beta = 1.5 * a * (k_h / m_eff).powf(0.4);
    let s = beta.sqrt() * v.powf(0.1);
    (1.0 + 0.501086 * s) / (1.0 + 0.501086 * s + 1.15345 * s * s + 0.577977 * s.powi(3) + 0.532178 * s.powi(4))
}

#[test]
fn viscoelastic_restitution_matches_pade() {
    let a = 1e-7;
    let mut model = elastic_model(1e-9);
    model.contact.damping = Damping::Viscoelastic { a, gamma_t: 0.0 };
    let m = sphere(Vec3::zeros(), RADIUS).mass;
    for (v, expected) in [(0.1, 0.9410), (1.0, 0.9086), (10.0, 0.8604)] {
        let c = head_on(v, model);
        let p = pade(v, a, model.contact.pair_modulus(), RADIUS / 2.0, m / 2.0);
        assert!((p - expected).abs() < 1e-4, "Padé {p} vs docs/model.md {expected}");
        assert!((c.restitution - expected).abs() < 5e-4, "v = {v}: restitution {} vs {expected}", c.restitution);
    }
}

#[test]
fn particle_rebounds_elastically_from_the_plate() {
    let v = 140.0;
    let mut model = elastic_model(1e-10);
    model.plate = Some(PlateParams::default());
    let mut p = sphere(Vec3::new(0.0, 0.0, RADIUS + 1e-9), RADIUS);
    p.velocity = Vec3::new(0.0, 0.0, -v);
    let mut sim = Simulation::new(model, &[p], &[]).unwrap();
    sim.run(0, &Serial).unwrap();
    let (mut steps, mut zmin, mut started) = (0u64, f64::INFINITY, false);
    loop {
        let r = sim.step(&Serial).unwrap();
        if r.plate_contacts > 0 {
            started = true;
            steps += 1;
            zmin = zmin.min(sim.state.particles.position(0).z);
        } else if started {
            break;
        }
    }
    let t_c = steps as f64 * 1e-10;
    let overlap = RADIUS - zmin;
    // Hertz on a plate: t_c = 2.9433 xi_max / v.
    let e_star = model.plate_modulus(&PlateParams::default());
    let xi_max = (15.0 * p.mass * v * v / (16.0 * e_star * RADIUS.sqrt())).powf(0.4);
    assert!((overlap / xi_max - 1.0).abs() < 1e-3, "overlap {overlap:e} vs {xi_max:e}");
    assert!((t_c / (2.9433 * xi_max / v) - 1.0).abs() < 2e-3, "contact time {t_c:e}");
    assert!((t_c / 1.9e-6 - 1.0).abs() < 0.03 && (overlap / 9.0e-5 - 1.0).abs() < 0.03, "docs/model.md: 1.9 us, 90 um");
    let vz = sim.state.particles.velocity(0).z;
    assert!((vz / v - 1.0).abs() < 1e-6, "rebound {vz} vs incidence {v}");
}

#[test]
fn friction_is_capped_by_coulomb() {
    // A sliding, non-spinning particle pressed on the plate by a load: with a
    // huge tangential damping the friction force saturates at mu F_n.
    let mut model = elastic_model(1e-9);
    model.plate = Some(PlateParams::default());
    model.contact.damping = Damping::Rate { gamma_n: 0.0, gamma_t: 1e12 };
    model.contact.friction = 0.5;
    let mut p = sphere(Vec3::new(0.0, 0.0, RADIUS - 1e-6), RADIUS);
    p.velocity = Vec3::new(1.0, 0.0, 0.0);
    let mut sim = Simulation::new(model, &[p], &[]).unwrap();
    sim.run(0, &Serial).unwrap();
    let f = sim.stepper.forces()[0];
    assert!(f.z > 0.0);
    assert!((f.x / (-0.5 * f.z) - 1.0).abs() < 1e-12, "friction {} vs mu F_n {}", f.x, 0.5 * f.z);
    let t = sim.stepper.torques()[0];
    assert!((t.y - (-RADIUS * f.x)).abs() < 1e-12 * t.y.abs(), "torque from the contact point");
}
