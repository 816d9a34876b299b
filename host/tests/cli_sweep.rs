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
    let _ = std::fs::remove_dir_all(cache_of(&d));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The specimen cache of the sweeps into `out` (beside it: each test its
/// own, so that the counts of generated specimens do not depend on which
/// test ran first, nor on the user's cache).
fn cache_of(out: &Path) -> PathBuf {
    out.with_extension("cache")
}

/// Small and short: a 3 mm sphere (a 6^3 lattice) and 30 us.
const COMMON: [&str; 4] = ["--diameter", "3mm", "--max-time", "30us"];

fn shatter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shatter")).args(args).env("CI", "1").output().expect("the binary runs")
}

fn sweep(out: &Path, extra: &[&str]) -> Output {
    sweep_cached(out, &cache_of(out), extra)
}

fn sweep_cached(out: &Path, cache: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", "--out", out.to_str().unwrap(), "--threads", "2"];
    args.extend_from_slice(&COMMON);
    args.extend_from_slice(extra);
    Command::new(env!("CARGO_BIN_EXE_shatter"))
        .args(&args)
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

/// Each command fails with one line on stderr that holds its needle.
fn fails_with_one_line(cases: &[(&[&str], &str)]) {
    for &(args, needle) in cases {
        let o = shatter(args);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} must fail");
        assert!(e.contains(needle) && e.trim().lines().count() == 1 && !e.contains("panicked"), "{args:?}: {e}");
    }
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
    assert!(
        text.contains("4 runs: 4 finished now, 0 already done, 0 failed (2 specimens generated, 0 from the cache)"),
        "{text}"
    );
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
    assert!(
        text.contains("4 runs: 0 finished now, 4 already done, 0 failed (0 specimens generated, 0 from the cache)"),
        "{text}"
    );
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
    assert!(
        text.contains("6 runs: 3 finished now, 3 already done, 0 failed (1 specimens generated, 0 from the cache)"),
        "{text}"
    );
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

/// A sweep takes the specimens a previous run cached, as the Python sweep
/// and `shatter impact` do: a second sweep into another folder generates
/// nothing and reads the same bytes.
#[test]
fn a_sweep_takes_its_specimens_from_the_shared_cache() {
    let (first, second) = (tmp("cache-first"), tmp("cache-second"));
    let cache = cache_of(&first);
    let args = ["--velocities", "60", "--realizations", "2", "--seed", "3", "--no-analyze"];
    let text = ok(&sweep_cached(&first, &cache, &args));
    assert!(text.contains("(2 specimens generated, 0 from the cache)"), "{text}");
    let cached = std::fs::read_dir(&cache)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "shs"));
    assert_eq!(cached.count(), 2, "the cache holds both realizations");
    let text = ok(&sweep_cached(&second, &cache, &args));
    assert!(text.contains("(0 specimens generated, 2 from the cache)"), "{text}");
    for r in ["r0000.shs", "r0001.shs"] {
        let read = |d: &Path| std::fs::read(d.join("specimens").join(r)).unwrap();
        assert_eq!(read(&first), read(&second), "{r}");
    }
    assert_same_runs(&first, &second);
}

#[test]
fn a_sweep_run_is_bit_identical_to_the_same_single_impact() {
    let dir = tmp("identical");
    let swept = sweep(&dir.join("sweep"), &["--velocities", "140", "--seed", "3", "--no-analyze"]);
    ok(&swept);
    let single = dir.join("single");
    let mut args = vec!["impact", "--velocity", "140m/s", "--seed", "3", "--threads", "1", "--no-pictures", "--out"];
    args.push(single.to_str().unwrap());
    args.extend_from_slice(&COMMON);
    let one = shatter(&args);
    ok(&one);
    // The phase table is the impact command's; a sweep's runs do not
    // print one each on stderr.
    let table = "wall time of the steps by phase";
    assert!(String::from_utf8_lossy(&one.stderr).contains(table));
    assert!(!String::from_utf8_lossy(&swept.stderr).contains(table));
    for f in ["fragments.csv", "broken_beams.csv", "energy.csv"] {
        let a = std::fs::read(dir.join("sweep/v0140.000-r0000").join(f)).unwrap();
        let b = std::fs::read(single.join(f)).unwrap();
        assert!(a == b, "{f} differs between the sweep and the single impact");
    }
}

/// The readings a material file names reach every run of a sweep (its
/// breaking rule too, which `sweep` has no flag for): the same bits as
/// `impact` with the readings as flags.
#[test]
fn a_material_files_readings_reach_the_sweeps_runs() {
    let dir = tmp("readings");
    let material = dir.join("squared.json");
    let mut m = json(Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results/calibration/material.json").as_path());
    m["breaking_rule"] = "squared".into();
    m["damping"] = "ratio".into();
    std::fs::write(&material, m.to_string()).unwrap();
    let file = material.to_str().unwrap();
    let swept = dir.join("sweep");
    ok(&sweep(&swept, &["--velocities", "140", "--seed", "3", "--no-analyze", "--material", file]));
    assert_eq!(json(&swept.join("sweep.json"))["damping"], "ratio");
    let single = dir.join("single");
    let mut args = vec!["impact", "--velocity", "140m/s", "--seed", "3", "--threads", "1", "--no-pictures"];
    args.extend_from_slice(&["--breaking-rule", "squared", "--damping", "ratio", "--out", single.to_str().unwrap()]);
    args.extend_from_slice(&COMMON);
    ok(&shatter(&args));
    let plain = dir.join("plain");
    let mut args = vec!["impact", "--velocity", "140m/s", "--seed", "3", "--threads", "1", "--no-pictures"];
    args.extend_from_slice(&["--out", plain.to_str().unwrap()]);
    args.extend_from_slice(&COMMON);
    ok(&shatter(&args));
    let read = |d: &Path| std::fs::read(d.join("energy.csv")).unwrap();
    let run = swept.join("v0140.000-r0000");
    assert!(read(&run) == read(&single), "the sweep's run differs from impact with the readings as flags");
    assert!(read(&run) != read(&plain), "the material's readings changed nothing");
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
    fails_with_one_line(&cases);
    assert!(runs(&dir).is_empty());
}

fn shatter_text(args: &[&str]) -> String {
    ok(&shatter(args))
}

const TASK_GRID: [&str; 6] = ["--velocities", "60,150", "--realizations", "2", "--seed", "5"];

/// The three data files of every run of `a` equal those of `b`.
fn assert_same_runs(a: &Path, b: &Path) {
    let names = runs(a);
    assert_eq!(names, runs(b));
    for n in &names {
        for f in ["fragments.csv", "broken_beams.csv", "energy.csv"] {
            let x = std::fs::read(a.join(n).join(f)).unwrap();
            let y = std::fs::read(b.join(n).join(f)).unwrap();
            assert!(x == y, "{n}/{f} differs between {} and {}", a.display(), b.display());
        }
    }
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap().trim().to_owned()
}

/// A marker of an attempt at `name` by process `pid` of this host.
fn fake_attempt(dir: &Path, name: &str, pid: u32) -> PathBuf {
    let slot = dir.join(".partial").join(name);
    std::fs::create_dir_all(slot.join(format!("{}-{pid}", hostname()))).unwrap();
    let marker = slot.join(format!("{}-{pid}.json", hostname()));
    let text =
        format!(r#"{{"host":"{}","pid":{pid},"proc_start":null,"started_unix_s":1,"slurm_job":"77_1"}}"#, hostname());
    std::fs::write(&marker, text).unwrap();
    marker
}

#[test]
fn tasks_run_apart_and_at_once_equal_a_local_sweep() {
    let root = tmp("tasks");
    let (tasks, local) = (root.join("tasks"), root.join("local"));
    let t = tasks.to_str().unwrap();
    // The plan and the array script, without running anything.
    let mut args = vec!["sweep", "--out", t, "--slurm", "--max-running", "2", "--time", "0:10:00"];
    args.extend_from_slice(&COMMON);
    args.extend_from_slice(&TASK_GRID);
    let text = shatter_text(&args);
    assert!(text.contains("4 tasks in the plan, 4 to do"), "{text}");
    assert!(runs(&tasks).is_empty() && !tasks.join("specimens/r0000.shs").exists());
    let script = std::fs::read_to_string(tasks.join("slurm/array-001.sh")).unwrap();
    for line in ["#SBATCH --array=0-3%2", "#SBATCH --cpus-per-task=1", "#SBATCH --time=0:10:00"] {
        assert!(script.contains(line), "{line} missing from:\n{script}");
    }
    assert!(script.contains(&format!("'{}' sweep run-task", env!("CARGO_BIN_EXE_shatter"))), "{script}");
    assert_eq!(std::fs::read_to_string(tasks.join("slurm/array-001.tasks")).unwrap(), "0\n1\n2\n3\n");
    assert!(std::fs::read_to_string(tasks.join("slurm/analyze-001.sh")).unwrap().contains("analyze"));

    // Two processes at once over every task, both starting with task 0
    // (both need specimen 0, both run task 0): each task is finished once.
    let run_all = |order: [usize; 4]| {
        let t = tasks.clone();
        std::thread::spawn(move || {
            order
                .iter()
                .map(|i| {
                    let i = i.to_string();
                    shatter_text(&["sweep", "run-task", t.to_str().unwrap(), "--index", &i, "--threads", "1"])
                })
                .collect::<String>()
        })
    };
    let (a, b) = (run_all([0, 1, 2, 3]), run_all([0, 3, 2, 1]));
    let out = a.join().unwrap() + &b.join().unwrap();
    for i in 0..4 {
        let finished = out.lines().filter(|l| l.starts_with(&format!("task {i}:")) && l.contains("finished")).count();
        assert_eq!(finished, 1, "task {i} must be finished exactly once:\n{out}");
    }
    assert_eq!(entries(&tasks.join("specimens")), ["r0000.shs", "r0001.shs"], "no temporary specimen is left");
    assert!(entries(&tasks.join(".partial")).is_empty(), "no attempt is left");

    ok(&sweep(&local, &[&TASK_GRID[..], &["--no-analyze"]].concat()));
    assert_same_runs(&tasks, &local);
    for r in ["r0000.shs", "r0001.shs"] {
        assert!(
            std::fs::read(tasks.join("specimens").join(r)).unwrap()
                == std::fs::read(local.join("specimens").join(r)).unwrap()
        );
    }
    let status = shatter_text(&["sweep", "status", t]);
    assert!(status.contains("4 tasks: 4 done, 0 running, 0 failed, 0 to do"), "{status}");

    // A task run again changes nothing; nothing is left for an array.
    let stamp = modified(&tasks.join("v0060.000-r0000/summary.json"));
    assert!(shatter_text(&["sweep", "run-task", t, "--index", "0"]).contains("already done"));
    assert_eq!(modified(&tasks.join("v0060.000-r0000/summary.json")), stamp);
    assert!(shatter_text(&["sweep", "slurm", t]).contains("nothing to do"));

    // Task 1 lost, with a live attempt (this test's process) and task 2
    // lost after a failure: running and failed; an array covers task 2
    // only; a local sweep leaves the live attempt alone.
    let (n1, n2) = ("v0060.000-r0001", "v0150.000-r0000");
    std::fs::remove_dir_all(tasks.join(n1)).unwrap();
    std::fs::remove_dir_all(tasks.join(n2)).unwrap();
    let live = fake_attempt(&tasks, n1, std::process::id());
    std::fs::create_dir_all(tasks.join(".failed").join(n2)).unwrap();
    std::fs::write(tasks.join(".failed").join(n2).join("failure.json"), r#"{"error":"boom"}"#).unwrap();
    let status = shatter_text(&["sweep", "status", t]);
    assert!(status.contains("4 tasks: 2 done, 1 running, 1 failed, 0 to do"), "{status}");
    assert!(status.contains("Slurm job 77_1") && status.contains("boom"), "{status}");
    assert!(shatter_text(&["sweep", "slurm", t, "--no-analyze"]).contains("4 tasks in the plan, 1 to do"));
    assert_eq!(std::fs::read_to_string(tasks.join("slurm/array-002.tasks")).unwrap(), "2\n");
    assert!(!tasks.join("slurm/analyze-002.sh").exists());
    // The attempt's process gone (a dead pid): task 1 is to do, and the
    // next attempt clears what it left.
    std::fs::remove_file(&live).unwrap();
    let dead = fake_attempt(&tasks, n1, u32::MAX - 1);
    let status = shatter_text(&["sweep", "status", t, "--json"]);
    let v: serde_json::Value = serde_json::from_str(&status).unwrap();
    assert_eq!((v["done"].as_u64(), v["todo"].as_u64(), v["failed"].as_u64()), (Some(2), Some(1), Some(1)), "{v}");
    assert_eq!(v["tasks"][1]["state"], "todo");
    assert!(shatter_text(&["sweep", "run-task", t, "--task", "1"]).contains("finished"));
    assert!(!dead.exists() && !dead.with_extension("").exists());
    let live = fake_attempt(&tasks, n2, std::process::id());
    let mut args = vec!["--quiet", "--no-analyze"];
    args.extend_from_slice(&TASK_GRID);
    let text = ok(&sweep(&tasks, &args));
    assert!(text.contains("4 runs: 1 finished now, 3 already done"), "{text}");
    assert!(live.exists() && live.with_extension("").is_dir(), "a live attempt is never cleared");
    assert_same_runs(&tasks, &local);
}

#[test]
fn bad_tasks_fail_with_one_line() {
    let dir = tmp("bad-tasks");
    let d = dir.to_str().unwrap();
    let mut args = vec!["sweep", "--out", d, "--slurm", "--no-analyze"];
    args.extend_from_slice(&COMMON);
    args.extend_from_slice(&["--velocities", "100"]);
    ok(&shatter(&args));
    let nowhere = dir.join("nowhere");
    let cases: [(&[&str], &str); 7] = [
        (&["sweep", "run-task", nowhere.to_str().unwrap(), "--index", "0"], "not a sweep folder"),
        (&["sweep", "status", nowhere.to_str().unwrap()], "not a sweep folder"),
        (&["sweep", "run-task", d, "--index", "1"], "no such task"),
        (&["sweep", "run-task", d], "--index"),
        (&["sweep", "slurm", d, "--time", "2h"], "--time"),
        (&["sweep", "slurm", d, "--cpus-per-task", "0"], "--cpus-per-task"),
        (&["sweep", "--out", d, "--velocities", "100", "--submit"], "go with --slurm"),
    ];
    fails_with_one_line(&cases);
    // No sbatch on PATH: one line, the scripts are written.
    let o = Command::new(env!("CARGO_BIN_EXE_shatter"))
        .args(["sweep", "slurm", d, "--submit"])
        .env("PATH", dir.join("empty"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("sbatch not found") && e.trim().lines().count() == 1, "{e}");
}
