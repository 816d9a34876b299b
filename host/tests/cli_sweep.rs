//! `shatter sweep` end to end on 3 mm spheres: the run folders, seeds per
//! realization, resuming without redoing finished runs, extending a sweep,
//! clearing runs killed in flight, refusing other settings, bit-identical
//! results against `shatter impact`, and one-line errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::SystemTime;

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-sweep").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Small and short: a 3 mm sphere (a 6^3 lattice) and 30 us.
const COMMON: [&str; 4] = ["--diameter", "3mm", "--max-time", "30us"];

fn shatter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shatter")).args(args).env("CI", "1").output().expect("the binary runs")
}

fn sweep(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", "--out", out.to_str().unwrap(), "--threads", "2"];
    args.extend_from_slice(&COMMON);
    args.extend_from_slice(extra);
    shatter(&args)
}

fn ok(o: &Output) -> String {
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&o.stderr));
    stdout
}

fn runs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('v'))
        .collect();
    v.sort();
    v
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn modified(path: &Path) -> SystemTime {
    std::fs::metadata(path).unwrap().modified().unwrap()
}

#[test]
fn a_sweep_runs_every_pair_resumes_and_extends() {
    let dir = tmp("resume");
    let text = ok(&sweep(&dir, &["--velocities", "60:150:90", "--realizations", "2", "--seed", "5"]));
    assert!(text.contains("4 runs: 4 finished now, 0 already done, 0 failed (2 specimens generated)"), "{text}");
    let names = runs(&dir);
    assert_eq!(names, ["v0060.000-r0000", "v0060.000-r0001", "v0150.000-r0000", "v0150.000-r0001"]);
    for n in &names {
        let s = json(&dir.join(n).join("summary.json"));
        let r: u64 = n[n.len() - 4..].parse().unwrap();
        assert_eq!(s["seed"].as_u64(), Some(5 + r), "{n}: realization r has seed first + r");
        let v = s["velocity_m_s"].as_f64().unwrap();
        assert!((v - n[1..9].parse::<f64>().unwrap()).abs() < 1e-9);
        for f in ["fragments.csv", "broken_beams.csv", "energy.csv", "realization.json"] {
            assert!(dir.join(n).join(f).is_file(), "{n}/{f}");
        }
    }
    // Realizations differ; one realization is the same specimen at both
    // velocities.
    let s = |n: &str| json(&dir.join(n).join("summary.json"));
    assert_ne!(s("v0060.000-r0000")["total_mass_kg"], s("v0060.000-r0001")["total_mass_kg"]);
    assert_eq!(s("v0060.000-r0001")["total_mass_kg"], s("v0150.000-r0001")["total_mass_kg"]);
    // The faster impact breaks more.
    for r in ["r0000", "r0001"] {
        let slow = s(&format!("v0060.000-{r}"))["broken_beams"].as_u64().unwrap();
        let fast = s(&format!("v0150.000-{r}"))["broken_beams"].as_u64().unwrap();
        assert!(fast > slow, "{r}: {fast} broken at 150 m/s, {slow} at 60 m/s");
    }
    assert!(dir.join("analysis.json").is_file() && dir.join("largest_masses.png").is_file());
    let stamp = modified(&dir.join("v0060.000-r0000/summary.json"));

    // The same command again redoes nothing.
    let text = ok(&sweep(&dir, &["--velocities", "60:150:90", "--realizations", "2", "--seed", "5"]));
    assert!(text.contains("4 runs: 0 finished now, 4 already done, 0 failed (0 specimens generated)"), "{text}");
    assert_eq!(modified(&dir.join("v0060.000-r0000/summary.json")), stamp);

    // A run killed in flight left a partial folder and no run folder; a
    // finished run is removed by hand: the next start clears the partial
    // folder and runs exactly the missing ones, here with a third
    // realization added.
    let partial = dir.join(".partial/v0150.000-r0001");
    std::fs::create_dir_all(&partial).unwrap();
    std::fs::write(partial.join("energy.csv"), "half a file").unwrap();
    std::fs::remove_dir_all(dir.join("v0150.000-r0001")).unwrap();
    let text = ok(&sweep(&dir, &["--velocities", "60,150", "--realizations", "3", "--seed", "5"]));
    assert!(text.contains("6 runs: 3 finished now, 3 already done, 0 failed (1 specimens generated)"), "{text}");
    assert_eq!(runs(&dir).len(), 6);
    assert!(!partial.exists());
    assert_eq!(modified(&dir.join("v0060.000-r0000/summary.json")), stamp);
    let analysis = json(&dir.join("analysis.json"));
    assert_eq!(analysis["realizations"].as_u64(), Some(6), "{analysis}");

    // Other physics in the same folder is refused.
    let o = sweep(&dir, &["--velocities", "60", "--seed", "6"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("other settings (seed)") && e.trim().lines().count() == 1, "{e}");
}

#[test]
fn a_sweep_run_is_bit_identical_to_the_same_single_impact() {
    let dir = tmp("identical");
    ok(&sweep(&dir.join("sweep"), &["--velocities", "140", "--seed", "3", "--no-analyze"]));
    let single = dir.join("single");
    let mut args = vec!["impact", "--velocity", "140m/s", "--seed", "3", "--threads", "1", "--no-pictures", "--out"];
    args.push(single.to_str().unwrap());
    args.extend_from_slice(&COMMON);
    ok(&shatter(&args));
    for f in ["fragments.csv", "broken_beams.csv", "energy.csv"] {
        let a = std::fs::read(dir.join("sweep/v0140.000-r0000").join(f)).unwrap();
        let b = std::fs::read(single.join(f)).unwrap();
        assert!(a == b, "{f} differs between the sweep and the single impact");
    }
}

#[test]
fn bad_sweeps_fail_with_one_line() {
    let dir = tmp("bad");
    let d = dir.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["sweep", "--out", d, "--velocities", "abc"], "--velocities"),
        (&["sweep", "--out", d, "--velocities", "150:100:5"], "below START"),
        (&["sweep", "--out", d, "--velocities", "-5"], "positive"),
        (&["sweep", "--out", d, "--velocities", "nan"], "finite"),
        (&["sweep", "--out", d, "--velocities", "100", "--realizations", "0"], "at least 1"),
        (&["sweep", "--out", d, "--velocities", "100", "--specimen", "/no/such.shs"], "cannot read"),
        (&["sweep", "--out", d, "--velocities", "100", "--bogus"], "--bogus"),
    ];
    for (args, needle) in cases {
        let o = shatter(args);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} must fail");
        assert!(e.contains(needle) && e.trim().lines().count() == 1 && !e.contains("panicked"), "{args:?}: {e}");
    }
    assert!(runs(&dir).is_empty());
}
