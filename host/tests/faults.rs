//! Faults: `kill -9` of `shatter sweep` and of `shatter impact
//! --checkpoint-every` at several moments, then the same command (or
//! `--resume`), ends in exactly the files of an uninterrupted run.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Small and short, as in `cli_sweep.rs`: a 3 mm sphere and 30 us.
const COMMON: [&str; 4] = ["--diameter", "3mm", "--max-time", "30us"];
/// The files of a run that must not depend on interruptions
/// (`summary.json` holds wall times).
const RUN_FILES: [&str; 4] = ["fragments.csv", "broken_beams.csv", "energy.csv", "realization.json"];

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("faults").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

fn command(args: &[&str], cache: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_shatter"));
    c.args(args).env("CI", "1").env("SHATTER_CACHE_DIR", cache).stdout(Stdio::null()).stderr(Stdio::piped());
    c
}

/// Runs to the end; returns its wall time.
fn complete(args: &[&str], cache: &Path) -> Duration {
    let start = Instant::now();
    let out = command(args, cache).output().expect("the binary runs");
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    start.elapsed()
}

/// Starts the command and kills it (SIGKILL) after `after`, or lets it
/// finish if it is done by then; whether it was killed.
fn kill_after(args: &[&str], cache: &Path, after: Duration) -> bool {
    let mut child = command(args, cache).spawn().expect("the binary runs");
    let start = Instant::now();
    while start.elapsed() < after {
        if child.try_wait().expect("wait").is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    true
}

/// The run folders (`v...`) of a sweep folder, sorted.
fn runs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("a folder")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('v'))
        .collect();
    v.sort();
    v
}

fn as_str(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

fn assert_same_files(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let x = std::fs::read(a.join(f)).unwrap_or_else(|e| panic!("{}/{f}: {e}", a.display()));
        let y = std::fs::read(b.join(f)).unwrap_or_else(|e| panic!("{}/{f}: {e}", b.display()));
        assert!(x == y, "{f} differs between {} and {}", a.display(), b.display());
    }
}

/// Moments to kill at, as fractions of the uninterrupted wall time: fixed
/// (a failure must be reproducible) and spread over generation, the runs
/// and the writing of their outputs.
const MOMENTS: [f64; 4] = [0.07, 0.31, 0.58, 0.86];

#[test]
fn a_killed_sweep_rerun_gives_the_uninterrupted_folder() {
    let root = tmp("sweep");
    let (whole, cut) = (root.join("whole"), root.join("cut"));
    let grid = ["--velocities", "60,150", "--realizations", "2", "--seed", "5", "--threads", "2", "--no-analyze"];
    let args = |out: &Path| -> Vec<String> {
        let mut a: Vec<String> = vec!["sweep".into(), "--out".into(), out.display().to_string()];
        a.extend(COMMON.iter().chain(&grid).map(|s| s.to_string()));
        a
    };
    // Each sweep generates its own specimens (in its folder), so every kill
    // can land in a generation too.
    let wall = complete(&as_str(&args(&whole)), &root.join("cache-whole"));
    let mut killed = 0;
    for (k, f) in MOMENTS.iter().enumerate() {
        killed += kill_after(&as_str(&args(&cut)), &root.join(format!("cache-{k}")), wall.mul_f64(*f)) as usize;
    }
    // Each rerun redoes less, so the late moments may find it finished.
    assert!(killed >= 2, "only {killed} of the sweeps were killed");
    complete(&as_str(&args(&cut)), &root.join("cache-last"));
    let names = runs(&whole);
    assert_eq!(names.len(), 4);
    assert_eq!(names, runs(&cut), "the same runs");
    for n in &names {
        assert_same_files(&whole.join(n), &cut.join(n), &RUN_FILES);
    }
}

#[test]
fn a_killed_impact_resumed_gives_the_uninterrupted_outputs() {
    let root = tmp("impact");
    let cache = root.join("cache");
    let (whole, cut) = (root.join("whole"), root.join("cut"));
    let args = |out: &Path| -> Vec<String> {
        let mut a: Vec<String> = ["impact", "--velocity", "150m/s", "--checkpoint-every", "300", "--no-pictures"]
            .iter()
            .chain(&COMMON)
            .map(|s| s.to_string())
            .collect();
        a.extend(["--out".to_string(), out.display().to_string()]);
        a
    };
    // The first run generates and caches the specimen; the timed one does not.
    complete(&as_str(&args(&whole)), &cache);
    let mut again = args(&whole);
    again.push("--overwrite".into());
    let wall = complete(&as_str(&again), &cache);
    let resume = ["impact".to_string(), "--resume".to_string(), cut.display().to_string()];
    let mut resumed = false;
    for f in MOMENTS {
        let _ = kill_after(&as_str(&args(&cut)), &cache, wall.mul_f64(f));
        // Resume what the kill left, when it left a checkpoint; kill that
        // too, half way, so a resumed run is interrupted as well.
        // (A killed run's checkpoint is in the staging folder beside its
        // --out; rerunning the original command over it is refused.)
        let checkpoint = root.join(".cut.partial").join("checkpoint").join("checkpoint.bin");
        if checkpoint.is_file() && !cut.join("summary.json").is_file() {
            let _ = kill_after(&as_str(&resume), &cache, wall.mul_f64(0.5 * (1.0 - f)));
            resumed = true;
        }
    }
    if !cut.join("summary.json").is_file() {
        complete(&as_str(&resume), &cache);
    }
    assert!(resumed, "no kill left a checkpoint to resume: the moments miss the run");
    assert_same_files(&whole, &cut, &["fragments.csv", "broken_beams.csv", "energy.csv", "realization.json"]);
}
