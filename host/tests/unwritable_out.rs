//! An output folder that cannot be written (under a file, or read-only) is
//! a one-line error with a non-zero exit, for `shatter impact` and `shatter
//! sweep`; and a later failing command leaves a finished run's folder as
//! it was.

use std::collections::BTreeMap;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use shatter_host::impact::fcc_sphere;
use shatter_host::specimen::{Specimen, preset};

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("unwritable-out").join(name);
    if d.exists() {
        // A read-only folder of an earlier, interrupted run of this test.
        let _ = std::fs::set_permissions(d.join("ro"), std::fs::Permissions::from_mode(0o755));
        let _ = std::fs::remove_dir_all(&d);
    }
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

fn shatter(args: &[&str], cache: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shatter"))
        .args(args)
        .env("CI", "1")
        .env("SHATTER_CACHE_DIR", cache)
        .output()
        .expect("the binary runs")
}

/// The one-line error of a command that must fail; it names `needle`.
fn fails(args: &[&str], cache: &Path, needle: &str) {
    let out = shatter(args, cache);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {stderr}");
    assert!(lines[0].starts_with("error: ") && lines[0].contains(needle), "{args:?}: {}", lines[0]);
}

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).expect("readable folder").map(|e| e.expect("entry")) {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                files.insert(p.clone(), std::fs::read(&p).expect("readable file"));
            }
        }
    }
    files
}

#[test]
fn unwritable_output_folders_are_one_line_errors_and_finished_runs_stay_whole() {
    let root = tmp("cases");
    let cache = root.join("cache");
    // The stand-in fcc sphere of 3 mm (87 particles): a run of seconds.
    let fcc = fcc_sphere(3e-3, 7);
    let params = preset::sphere_params(3e-3);
    let specimen = root.join("sphere.shs");
    Specimen { params, particles: fcc.particles, beams: fcc.beams, report: None }.save(&specimen).unwrap();
    let f = specimen.to_str().unwrap();
    let done = root.join("done");
    let d = done.to_str().unwrap();
    let run = ["--velocity", "80m/s", "--max-time", "20us", "--quiet-time", "5us", "--no-pictures", "--threads", "1"];
    let mut first = vec!["impact", "--specimen", f, "--out", d, "--checkpoint-every", "500"];
    first.extend(run);
    let out = shatter(&first, &cache);
    assert!(out.status.success(), "the first run failed: {}", String::from_utf8_lossy(&out.stderr));
    let before = snapshot(&done);
    assert!(before.keys().any(|p| p.ends_with("summary.json")), "no summary.json in {before:?}");

    // Under a file of the finished run (ENOTDIR, for root too).
    let under = done.join("summary.json").join("again");
    let u = under.to_str().unwrap();
    fails(&[&["impact", "--specimen", f, "--out", u][..], &run].concat(), &cache, "cannot create the output folder");
    fails(
        &["sweep", "--velocities", "80m/s", "--specimen", f, "--no-analyze", "--out", u],
        &cache,
        "cannot create the output folder",
    );
    // Into the finished folder: refused without --overwrite; with it,
    // failing on a missing specimen.
    fails(&[&["impact", "--specimen", f, "--out", d][..], &run].concat(), &cache, "--overwrite");
    let missing = root.join("missing.shs");
    let m = missing.to_str().unwrap();
    fails(&[&["impact", "--specimen", m, "--overwrite", "--out", d][..], &run].concat(), &cache, "missing.shs");
    fails(&["sweep", "--velocities", "80m/s", "--specimen", m, "--no-analyze", "--out", d], &cache, "missing.shs");

    // A read-only folder; root writes into it all the same, so the case
    // then says why it is skipped.
    let ro = root.join("ro");
    std::fs::create_dir_all(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let probe = ro.join("probe");
    if std::fs::File::create(&probe).is_ok() {
        let _ = std::fs::remove_file(&probe);
        eprintln!("skipped the read-only folder: this user writes into a mode-0555 folder (root)");
    } else {
        let inside = ro.join("run");
        let i = inside.to_str().unwrap();
        fails(
            &[&["impact", "--specimen", f, "--out", i][..], &run].concat(),
            &cache,
            "cannot create the output folder",
        );
        fails(
            &[&["impact", "--specimen", f, "--out", ro.to_str().unwrap()][..], &run].concat(),
            &cache,
            "not writable",
        );
        fails(
            &["sweep", "--velocities", "80m/s", "--specimen", f, "--no-analyze", "--out", i],
            &cache,
            "cannot create the output folder",
        );
    }
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();

    assert_eq!(snapshot(&done), before, "a failing command changed the finished run's folder");
}
