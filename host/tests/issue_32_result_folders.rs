//! Issue 32: finished results were lost or mixed. `impact --out r` over a
//! finished run overwrote it silently; a failed rerun into a finished
//! folder left new `energy.csv` and `broken_beams.csv` beside the old
//! summary; a run folder without its summary made every rerun of a sweep
//! fail with "Directory not empty"; a run folder copied inside a sweep was
//! counted twice by `analyze`. A run now writes into a staging folder
//! beside its `--out` and renames it into place when complete.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use shatter_host::impact::observe::NoObserver;
use shatter_host::impact::{ImpactConfig, ImpactRun, ImpactStop, fcc_sphere, finish_into, output};
use shatter_kernel::Serial;

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue-32-folders").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn shatter(args: &[&str]) -> Output {
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue-32-folders-cache");
    Command::new(env!("CARGO_BIN_EXE_shatter"))
        .args(args)
        .env("CI", "1")
        .env("SHATTER_CACHE_DIR", cache)
        .output()
        .expect("the binary runs")
}

fn ok(o: &Output) -> String {
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&o.stderr));
    stdout
}

fn stderr(o: &Output) -> String {
    assert!(!o.status.success(), "must fail");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file under `dir` with its bytes.
fn contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

const RUN: [&str; 7] = ["impact", "--diameter", "3mm", "--max-time", "3us", "--no-pictures", "--out"];

fn impact(out: &Path, extra: &[&str]) -> Output {
    let mut args = RUN.to_vec();
    args.push(out.to_str().unwrap());
    args.extend_from_slice(extra);
    shatter(&args)
}

#[test]
fn a_finished_folder_is_replaced_only_with_overwrite() {
    let root = tmp("overwrite");
    let out = root.join("r");
    ok(&impact(&out, &["--velocity", "100m/s"]));
    let first = contents(&out);
    assert!(out.join("summary.json").is_file());
    let e = stderr(&impact(&out, &["--velocity", "120m/s"]));
    assert!(e.contains("--overwrite") && e.trim().lines().count() == 1, "{e}");
    assert_eq!(contents(&out), first, "the refused run touched nothing");
    ok(&impact(&out, &["--velocity", "120m/s", "--overwrite"]));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["velocity_m_s"], 120.0, "replaced by the new run");
    let left: Vec<_> = std::fs::read_dir(&root).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["r"], "no staging or old folder left beside it");
}

/// A rerun with `--overwrite` that fails part-way leaves the finished run
/// as it was, byte for byte, and says so.
#[test]
fn a_failed_rerun_never_touches_a_finished_folder() {
    let root = tmp("failed-rerun");
    let out = root.join("r");
    let stop = ImpactStop { max_time_s: 3e-6, ..ImpactStop::default() };
    let config = |dir: PathBuf| ImpactConfig {
        velocity_m_s: 150.0,
        stop,
        pictures: false,
        progress: false,
        out_dir: dir,
        energy_every: 20,
        ..ImpactConfig::default()
    };
    shatter_host::impact::run(config(out.clone()), &fcc_sphere(3e-3, 7)).expect("the first run");
    let first = contents(&out);
    let again = shatter_host::impact::run(config(out.clone()), &fcc_sphere(3e-3, 7)).unwrap_err().to_string();
    assert!(again.contains("--overwrite"), "{again}");
    let staging = output::claim(&out, true).unwrap();
    let mut run = ImpactRun::new(config(staging.clone()), &fcc_sphere(3e-3, 7), &Serial).unwrap();
    // Unstable from here on: the energy drift stops the run.
    run.sim.model.beam.material.youngs_modulus = 1e12;
    let e = finish_into(&mut run, &Serial, &mut NoObserver, &out).unwrap_err().to_string();
    assert!(e.contains("energy drift") && e.contains("was kept"), "{e}");
    assert_eq!(contents(&out), first, "the finished run is byte-identical");
    assert!(!staging.exists());
}

/// A sweep's run folder without its summary is cleared and the run done
/// again; `analyze` counts a run copied inside the sweep once.
#[test]
fn a_half_written_sweep_run_is_redone_and_a_copied_run_counted_once() {
    let dir = tmp("sweep");
    let d = dir.to_str().unwrap();
    let sweep = ["sweep", "--out", d, "--diameter", "3mm", "--max-time", "3us", "--velocities", "100", "--no-analyze"];
    ok(&shatter(&sweep));
    let run = dir.join("v0100.000-r0000");
    let realization = std::fs::read(run.join("realization.json")).unwrap();
    std::fs::remove_file(run.join("summary.json")).unwrap();
    let text = ok(&shatter(&sweep));
    assert!(text.contains("1 finished now"), "{text}");
    assert!(run.join("summary.json").is_file(), "redone");
    assert_eq!(std::fs::read(run.join("realization.json")).unwrap(), realization, "to the same run");

    let copy = dir.join("v0100.000-r0000 copy");
    std::fs::create_dir_all(&copy).unwrap();
    for (rel, bytes) in contents(&run) {
        std::fs::write(copy.join(rel), bytes).unwrap();
    }
    let o = shatter(&["analyze", d, "--no-plots"]);
    let text = ok(&o);
    assert!(text.contains("runs               1"), "{text}");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("warning") && e.contains("the same run"), "{e}");
}

/// `--dt auto` takes the default step where it is stable.
#[test]
fn auto_takes_the_default_step_where_it_is_stable() {
    let out = tmp("auto").join("r");
    ok(&impact(&out, &["--dt", "auto"]));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["dt_s"], shatter_kernel::params::DEFAULT_DT_S);
}
