//! A run the kernel refuses part-way leaves `failure.json` (the error, the
//! step and time it reached) and nothing else: no outcome file of a run
//! that did not finish (issue 32: a failed rerun mixed its `energy.csv`
//! with an older run's summary), so it never passes for finished.

use std::path::Path;

use shatter_host::impact::output::{FAILURE_FILE, write_failure};
use shatter_host::impact::{ImpactConfig, ImpactRun, fcc_sphere};
use shatter_kernel::{Serial, Vec3};

#[test]
fn a_failed_run_leaves_only_its_failure_and_is_not_finished() {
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
    assert_eq!(files, [dir.join(FAILURE_FILE)]);
    let failure: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(FAILURE_FILE)).unwrap()).unwrap();
    assert_eq!(failure["step"].as_u64(), Some(300), "{failure}");
    assert!(failure["error"].as_str().unwrap().contains("non-finite"), "{failure}");
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, [FAILURE_FILE], "only the failure");
}
