//! Issue 32: a material with a beam modulus of 2e11 Pa (or 4e11, 1e12) ran
//! at the fixed 10 ns step, the integration was unstable, the energy grew
//! from 0.53 J to 10-171 J, and the run exited 0 with fragment statistics
//! as if nothing happened. Every run now passes the stability guard
//! (`impact::stability`): the step against the specimen's highest
//! frequency before the first step, and the energy ledger's drift at every
//! energy sample.

use std::path::{Path, PathBuf};

use shatter_host::impact::observe::NoObserver;
use shatter_host::impact::{
    ImpactConfig, ImpactError, ImpactRun, ImpactSpecimen, ImpactStop, fcc_sphere, finish_into, output, stability,
};
use shatter_host::material::{self, Purpose};
use shatter_kernel::Serial;
use shatter_kernel::params::DEFAULT_DT_S;

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue-32-stability").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.parent().unwrap()).unwrap();
    d
}

/// The stand-in 3 mm sphere (87 particles) with beams of modulus `e` \[Pa\].
fn stiff(e: f64) -> ImpactSpecimen {
    let mut s = fcc_sphere(3e-3, 7);
    s.material.beam.youngs_modulus = e;
    s
}

fn config(max_time_s: f64) -> ImpactConfig {
    ImpactConfig {
        velocity_m_s: 150.0,
        stop: ImpactStop { max_time_s, ..ImpactStop::default() },
        pictures: false,
        progress: false,
        ..ImpactConfig::default()
    }
}

/// The check before the first step: each stiff material is refused with
/// its figure and the step to use. Without the check the run would start
/// (and the energy check below would end it with another message).
#[test]
fn a_stiff_material_is_refused_before_the_first_step() {
    for e in [2e11, 4e11, 1e12] {
        let err = ImpactRun::new(config(20e-6), &stiff(e), &Serial).err().expect("refused");
        let m = err.to_string();
        assert!(matches!(err, ImpactError::Config(_)), "{m}");
        assert!(m.contains("omega_max dt") && m.contains("the largest stable step") && m.contains("--dt auto"), "{m}");
    }
    // The built-in material at the default step is allowed.
    let c = config(1e-6);
    assert_eq!(c.dt_s, DEFAULT_DT_S);
    ImpactRun::new(c, &fcc_sphere(3e-3, 7), &Serial).expect("the default is stable");
}

/// At the step the refusal names, the stiff materials run stably: the
/// energy ledger's total stays within the bound of its start.
#[test]
fn a_stiff_material_runs_stably_at_the_largest_stable_step() {
    for e in [2e11, 1e12] {
        let s = stiff(e);
        let model =
            material::model(&s.material, Purpose::Impact { readings: ImpactConfig::default().readings }, DEFAULT_DT_S);
        let check = stability::frequencies(&s, &model, 150.0, &Serial).unwrap();
        assert!(!check.is_stable(), "{e} Pa: {check:?}");
        let dt = stability::round_down(check.largest_stable_dt_s());
        let mut run = ImpactRun::new(ImpactConfig { dt_s: dt, ..config(5e-6) }, &s, &Serial).expect("stable");
        run.run_to_end(&Serial).expect("runs to its end without drifting");
        let start = run.energy_series[0].energy.total();
        let end = run.energy_series.last().unwrap().energy.total();
        let impact = 0.5 * run.specimen.mass_kg * 150.0 * 150.0;
        let drift = (end - start).abs() / impact;
        eprintln!("{e} Pa at dt = {dt:e} s: drift {drift:.2e} of the impact energy over 5 us");
        assert!(drift < stability::DRIFT_BOUND, "{e} Pa: drift {drift}");
    }
}

/// The check during the run: a material that turns stiff after the check
/// before the first step (its beams' modulus raised in the model in
/// place) is unstable; the energy drift stops the run, and its folder
/// holds only `failure.json`. Without the drift check the run would finish
/// and write its fragment statistics.
#[test]
fn an_energy_drift_stops_the_run_and_leaves_only_its_failure() {
    let out = tmp("drift");
    let staging = output::claim(&out, false).unwrap();
    let c = ImpactConfig { out_dir: staging.clone(), energy_every: 20, ..config(20e-6) };
    let mut run = ImpactRun::new(c, &fcc_sphere(3e-3, 7), &Serial).unwrap();
    run.sim.model.beam.material.youngs_modulus = 1e12;
    let err = finish_into(&mut run, &Serial, &mut NoObserver, &out).expect_err("the drift stops it");
    let m = err.to_string();
    assert!(m.contains("energy drift") && m.contains("no result was written"), "{m}");
    assert!(!m.contains('\n'), "{m}");
    let names: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, [output::FAILURE_FILE], "only the failure");
    assert!(!staging.exists(), "the staging folder is gone");
    let failure: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(output::FAILURE_FILE)).unwrap()).unwrap();
    assert!(failure["error"].as_str().unwrap().contains("energy drift"), "{failure}");
}

/// The speed bound is the material's: 1e10 m/s was accepted.
#[test]
fn the_speed_bound_follows_the_material() {
    let plain = fcc_sphere(3e-3, 7);
    let bound = stability::p_wave_bound_m_s(&plain);
    assert!(bound > 1500.0 && bound < 4000.0, "{bound}");
    assert!(stability::check_speed(&plain, 0.99 * bound).is_ok());
    let e = stability::check_speed(&plain, 1e10).unwrap_err().to_string();
    assert!(e.contains("--velocity") && e.contains("p-wave"), "{e}");
    let stiffer = stiff(1e12);
    assert!(stability::p_wave_bound_m_s(&stiffer) > 5.0 * bound, "the bound grows with the modulus");
}
