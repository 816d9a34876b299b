//! Issue 19: in a fragmenting run the debris flying apart made the kernel
//! rebuild its neighbour list every 4 steps (the default impact: 4,930
//! builds in 20,000 steps at the model's skin of 0.2 radii). The skin now
//! adapts to the measured displacement rate; the contacts, and so the
//! results, must not depend on it. These tests run a fragmenting impact
//! with three model skins and compare the state hashes step by step.

use std::path::Path;

use shatter_host::impact::{ImpactConfig, ImpactRun, ImpactSpecimen, fcc_sphere};
use shatter_host::parallel::Rayon;

fn run_with_skin(s: &ImpactSpecimen, skin: f64, steps: u64, threads: usize) -> (Vec<u64>, u64, f64) {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue-19-skin");
    let config = ImpactConfig {
        velocity_m_s: 150.0,
        gap_m: 1e-6,
        pictures: false,
        progress: false,
        out_dir: out,
        ..Default::default()
    };
    let exec = Rayon::new(threads).unwrap();
    let mut run = ImpactRun::new(config, s, &exec).unwrap();
    run.sim.model.skin = skin;
    let r_max = run.sim.state.particles.radii().iter().fold(0.0f64, |a, &r| a.max(r));
    let mut hashes = Vec::new();
    let mut widest = 0.0f64;
    for k in 0..steps {
        run.step(&exec).unwrap();
        widest = widest.max(run.sim.stepper.neighbour_skin().unwrap_or(0.0) / r_max);
        if k % 100 == 99 {
            hashes.push(run.sim.state_hash());
        }
    }
    (hashes, run.sim.stepper.neighbour_builds(), widest)
}

#[test]
fn results_do_not_depend_on_the_neighbour_skin_in_a_fragmenting_run() {
    // A 4.5 mm fcc sphere at 150 m/s: it shatters within the 2,000 steps.
    let s = fcc_sphere(4.5e-3, 7);
    let (base, builds, widest) = run_with_skin(&s, 0.2, 2000, 1);
    let (narrow, narrow_builds, _) = run_with_skin(&s, 0.02, 2000, 1);
    let (wide, _, _) = run_with_skin(&s, 1.0, 2000, 2);
    assert_eq!(base, narrow, "a narrower skin changed the results");
    assert_eq!(base, wide, "a wider skin (2 threads) changed the results");
    // The adaptation must have acted: the skin grew beyond the model's.
    assert!(widest > 0.2, "the skin never widened (at most {widest} radii)");
    assert!(builds > 2 && narrow_builds > 2, "the lists must be rebuilt during the run ({builds}, {narrow_builds})");
}
