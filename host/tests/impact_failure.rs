//! A run the kernel refuses part-way keeps what it recorded: the energy
//! series and broken beams up to the failure and `failure.json`, but no
//! `summary.json` or `realization.json`, so it never passes for finished.

use std::path::Path;

use shatter_host::impact::output::{FAILURE_FILE, write_failure};
use shatter_host::impact::{ImpactConfig, ImpactRun, fcc_sphere};
use shatter_kernel::{Serial, Vec3};

#[test]
fn a_failed_run_keeps_its_record_and_is_not_finished() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("impact-failure");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let config = ImpactConfig {
        velocity_m_s: 150.0,
        energy_every: 10,
        pictures: false,
        progress: false,
        out_dir: dir.clone(),
        ..Default::default()
    };
    let mut run = ImpactRun::new(config, &fcc_sphere(3e-3, 7), &Serial).unwrap();
    for _ in 0..300 {
        run.step(&Serial).unwrap();
    }
    // A state that cannot go on: one particle at a non-finite place.
    run.sim.state.particles.set_position(5, Vec3::new(f64::NAN, 0.0, 0.0));
    let error = run.run_to_end(&Serial).expect_err("the kernel refuses a non-finite state");
    let files = write_failure(&run, &error, &dir).unwrap();
    assert_eq!(files.len(), 3);
    let failure: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(FAILURE_FILE)).unwrap()).unwrap();
    assert_eq!(failure["step"].as_u64(), Some(300), "{failure}");
    assert!(failure["error"].as_str().unwrap().contains("non-finite"), "{failure}");
    let energy = std::fs::read_to_string(dir.join("energy.csv")).unwrap();
    assert_eq!(energy.lines().count(), 1 + 31, "header, the primed state and every 10th of 300 steps");
    assert!(dir.join("broken_beams.csv").is_file());
    assert!(!dir.join("summary.json").exists() && !dir.join("realization.json").exists());
}
