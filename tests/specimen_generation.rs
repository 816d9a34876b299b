//! A small specimen made by the whole recipe (docs/model.md, "Specimen"): lattice,
//! randomisation, compaction, Delaunay beams, stiffening, reset, trim. One
//! specimen is generated once and shared by the tests of this file.
//!
//! The specimen: an 11 x 11 x 11 lattice (1,331 particles, a cluster of
//! radius ~3.4 mm) cut to a 5.5 mm sphere (~650 particles, ~3,800 beams),
//! with the compaction capped at 3 ms of simulated time so the test stays
//! fast.

use std::sync::OnceLock;

use shatter_host::parallel::Rayon;
use shatter_host::simulation::Simulation;
use shatter_host::specimen::{self, NoProgress, Shape, Specimen, SpecimenParams};
use shatter_kernel::Model;
use shatter_kernel::beam::BeamStiffness;
use shatter_kernel::sets::BeamReference;
use shatter_kernel::weibull::{WeibullParams, thresholds_for};

fn params() -> SpecimenParams {
    let mut p =
        SpecimenParams { lattice: [11; 3], shape: Shape::Sphere { diameter: 0.0055 }, ..SpecimenParams::paper() };
    p.compaction.max_time = 3e-3;
    p
}

fn specimen() -> &'static Specimen {
    static S: OnceLock<Specimen> = OnceLock::new();
    S.get_or_init(|| {
        let exec = Rayon::new(2).expect("thread pool");
        specimen::generate_with(&params(), &exec, &mut NoProgress).expect("the small specimen generates")
    })
}

/// The production model of the impact: plate off, so only beams and
/// contacts act.
fn model() -> Model {
    Model { plate: None, ..Default::default() }
}

#[test]
fn reset_state_is_force_free() {
    let s = specimen();
    let mut sim: Simulation = s.simulation(model()).expect("specimen loads into the kernel");
    sim.run(0, &Rayon::new(1).expect("pool")).expect("primes");
    // A typical beam force: EA times a strain of 1e-3 (1.18 N); a typical
    // beam torque: 4EI/l0 times an angle of 1e-3 rad (1.5e-4 N m).
    let k = BeamStiffness::from_params(&model().beam);
    let l0 = 5e-4;
    let force_scale = k.ea * 1e-3;
    let torque_scale = 4.0 * k.ei / l0 * 1e-3;
    let f_max = sim.stepper.forces()[..s.particles.len()].iter().map(|f| f.norm()).fold(0.0, f64::max);
    let t_max = sim.stepper.torques()[..s.particles.len()].iter().map(|t| t.norm()).fold(0.0, f64::max);
    assert!(f_max < 1e-9 * force_scale, "largest residual force {f_max:e} N (scale {force_scale:e} N)");
    assert!(t_max < 1e-9 * torque_scale, "largest residual torque {t_max:e} N m (scale {torque_scale:e} N m)");
    assert_eq!(sim.state.beams.intact_count(), s.beams.len());
}

#[test]
fn beams_carry_the_reference_state_of_the_reset_geometry() {
    let s = specimen();
    let ps = &s.particles;
    assert!(s.beams.windows(2).all(|w| (w[0].i, w[0].j) < (w[1].i, w[1].j)), "beams sorted by (i, j)");
    let w: WeibullParams = s.params.thresholds;
    for (k, b) in s.beams.iter().enumerate() {
        assert!(b.i < b.j && (b.j as usize) < ps.len());
        let (p, q) = (&ps[b.i as usize], &ps[b.j as usize]);
        let r = BeamReference::from_state(p.position, q.position, p.orientation, q.orientation, p.radius, q.radius);
        assert_eq!(b.reference, r, "beam {k}");
        assert_eq!((b.eps_th, b.theta_th), thresholds_for(s.params.seed, k as u64, &w), "beam {k}");
    }
    for p in ps {
        assert_eq!(p.velocity.norm() + p.angular_velocity.norm(), 0.0);
        assert!(p.position.norm() <= 0.00275 - p.radius, "every particle inside the sphere");
    }
}

#[test]
fn specimen_is_dense_isotropic_and_not_a_crystal() {
    let s = specimen();
    let m = s.metrics();
    let r = s.report.as_ref().expect("generated");
    eprintln!("{m:?}\n{r:?}");
    assert!(m.particles > 450 && m.particles < 900, "{} particles", m.particles);
    // Equal numbers of the two sizes in the lattice: about equal in the cut.
    let large = s.particles.iter().filter(|p| p.radius == 0.5 * s.params.d_max).count();
    let ratio = large as f64 / m.particles as f64;
    assert!((ratio - 0.5).abs() < 0.08, "fraction of D_max particles {ratio}");
    // Bulk density from the ~250 centres more than 2 D_max inside the
    // surface: a random dense packing of near-hard spheres (0.64 +- 0.02,
    // plus up to ~0.02 from the compaction's overlaps), with a counting
    // error of ~1/sqrt(250) = 6 %.
    assert!(m.core_solid_fraction > 0.56 && m.core_solid_fraction < 0.72, "core {}", m.core_solid_fraction);
    // The whole sphere loses the wall layer (D = 11 D_max here, so much more
    // than the ~5 % of the paper's D = 32 D_max).
    assert!(m.solid_fraction > 0.45 && m.solid_fraction < m.core_solid_fraction, "{}", m.solid_fraction);
    // Fabric: with N_b ~ 3,800 independent directions the eigenvalues of the
    // fabric tensor scatter by ~0.3/sqrt(N_b) = 0.005 each; the largest
    // deviation of three is within 0.025 (5 sigma), not the 0.02 of the
    // paper-size check, which has 40 times the beams.
    for e in m.fabric_eigenvalues {
        assert!((e - 1.0 / 3.0).abs() < 0.025, "fabric eigenvalues {:?}", m.fabric_eigenvalues);
    }
    // Local Q6 with Delaunay neighbours: a crystal gives 0.575 (FCC), random
    // packings 0.3-0.45; the global Q6 of a random packing is near 0.
    assert!(m.q6 < 0.5, "local Q6 {}", m.q6);
    assert!(m.q6_global < 0.1, "global Q6 {}", m.q6_global);
    assert!(m.mean_coordination > 9.0 && m.mean_coordination < 15.0, "{}", m.mean_coordination);
    assert!(m.mean_beam_length_m > 0.45e-3 && m.mean_beam_length_m < 0.65e-3, "{}", m.mean_beam_length_m);
    assert!(r.delaunay_edges >= r.cluster_beams && r.cluster_particles == 1331);
}
