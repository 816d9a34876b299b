//! The specimen metrics tell a crystal from a random packing: Q6 and the
//! fabric tensor on an FCC block (the crystal the bidisperse lattice must
//! not become) against random bond directions.

use shatter_host::specimen::metrics::{Metrics, fabric_eigenvalues, global_q, local_q};
use shatter_host::specimen::{Shape, trim};
use shatter_kernel::math::Vec3;
use shatter_kernel::sets::BeamInit;
use shatter_kernel::weibull::{BeamStream, uniform};
use shatter_suite::{L0, fcc_block};

fn directions(ps: &[shatter_kernel::sets::ParticleInit], bs: &[BeamInit]) -> Vec<Vec3> {
    bs.iter().map(|b| (ps[b.j as usize].position - ps[b.i as usize].position).normalize()).collect()
}

#[test]
fn fcc_block_has_crystal_order() {
    let a = std::f64::consts::SQRT_2 * L0;
    let (ps, bs) = fcc_block([6; 3], a, 0.0, 1.2 * L0, None, 1, 0.0);
    let d = directions(&ps, &bs);
    // Every bond is one of the 12 FCC directions: the global Q6 is the
    // crystal's 0.5745 exactly, for any block size.
    assert!((global_q(6, &d) - 0.57452).abs() < 1e-4, "global Q6 {}", global_q(6, &d));
    // Locally, every particle with all 12 neighbours has q6 = 0.5745; the
    // surface particles (fewer, one-sided neighbours) have more, so the mean
    // over the block lies above the bulk value.
    let q6 = local_q(6, ps.len(), &bs, &d);
    assert!(q6 > 0.5745 - 1e-4, "local Q6 {q6}");
    let full: Vec<usize> = {
        let mut count = vec![0; ps.len()];
        for b in &bs {
            count[b.i as usize] += 1;
            count[b.j as usize] += 1;
        }
        (0..ps.len()).filter(|&p| count[p] == 12).collect()
    };
    assert!(full.len() > 400);
    // The cubic crystal's fabric is isotropic too: the fabric cannot tell a
    // crystal, Q6 can.
    for e in fabric_eigenvalues(&d) {
        assert!((e - 1.0 / 3.0).abs() < 0.01, "{e}");
    }
}

#[test]
fn random_bonds_have_no_order() {
    // 20,000 particles with 14 random bonds each, as in a Delaunay graph.
    let mut rng = BeamStream::new(3, 0);
    let n = 20_000;
    let mut bs = Vec::new();
    let mut d = Vec::new();
    let reference = shatter_kernel::sets::BeamReference::from_state(
        Vec3::zeros(),
        Vec3::x(),
        Default::default(),
        Default::default(),
        0.25,
        0.25,
    );
    for p in 0..n {
        for _ in 0..7 {
            let q = (p + 1 + (uniform(&mut rng) * (n - 1) as f64) as usize) % n;
            let z = 2.0 * uniform(&mut rng) - 1.0;
            let phi = 2.0 * std::f64::consts::PI * uniform(&mut rng);
            let s = (1.0 - z * z).sqrt();
            d.push(Vec3::new(s * phi.cos(), s * phi.sin(), z));
            bs.push(BeamInit { i: p as u32, j: q as u32, reference, eps_th: 1.0, theta_th: 1.0 });
        }
    }
    let q6 = local_q(6, n, &bs, &d);
    // N random directions give <q6^2> = 1/N: about 0.27 for N = 14.
    assert!((q6 - 0.26).abs() < 0.03, "local Q6 {q6}");
    assert!(global_q(6, &d) < 0.02, "global Q6 {}", global_q(6, &d));
    for e in fabric_eigenvalues(&d) {
        assert!((e - 1.0 / 3.0).abs() < 0.005, "{e}");
    }
}

#[test]
fn solid_fraction_of_a_known_block() {
    // A simple-cubic block of touching spheres has solid fraction pi/6 in
    // its core; the bar is cut to whole cells.
    let r = 2.5e-4;
    let mut ps = Vec::new();
    for i in 0..10 {
        for j in 0..10 {
            for k in 0..10 {
                let x = (Vec3::new(i as f64, j as f64, k as f64) - Vec3::repeat(4.5)) * (2.0 * r);
                ps.push(shatter_kernel::sets::ParticleInit::sphere(x, r, 3000.0));
            }
        }
    }
    let shape = Shape::Bar { size: [0.005; 3] };
    assert!(ps.iter().all(|p| trim::inside(&shape, &p.position, p.radius)));
    let m = Metrics::measure(&ps, &[], &shape, 1e-3);
    assert!((m.solid_fraction - std::f64::consts::PI / 6.0).abs() < 1e-12, "{}", m.solid_fraction);
    assert!((m.core_solid_fraction - std::f64::consts::PI / 6.0).abs() < 1e-12, "{}", m.core_solid_fraction);
    assert!((m.density_kg_m3 - 3000.0 * std::f64::consts::PI / 6.0).abs() < 1e-9);
    assert_eq!((m.particles, m.beams), (1000, 0));
}
