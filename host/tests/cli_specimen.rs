//! `shatter specimen` on the command line: bad input gives a one-line
//! message and a non-zero exit status (never a panic), and a tiny run
//! writes its JSON summary, its specimen file and its VTK export.

use std::path::PathBuf;
use std::process::{Command, Output};

fn shatter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shatter")).args(args).env("CI", "1").output().expect("the binary runs")
}

/// Runs `args`, expects failure with exit status `code` and a single line
/// on stderr that contains `needle`; returns that line.
fn refused(args: &[&str], code: i32, needle: &str) -> String {
    let out = shatter(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{args:?}: status {:?}, stderr {stderr:?}", out.status);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: expected one line, got {stderr:?}");
    assert!(lines[0].starts_with("error: "), "{args:?}: {stderr:?}");
    assert!(lines[0].contains(needle), "{args:?}: {stderr:?} lacks {needle:?}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr:?}");
    assert!(out.stdout.is_empty(), "{args:?}: printed {:?}", String::from_utf8_lossy(&out.stdout));
    lines[0].to_string()
}

#[test]
fn bad_values_are_refused_in_one_line() {
    assert_eq!(
        refused(&["specimen", "--diameter", "-3mm"], 2, "length must be positive"),
        "error: invalid value '-3mm' for '--diameter <LENGTH>': length must be positive, got `-3mm`"
    );
    refused(&["specimen", "--diameter", "abc"], 2, "invalid length `abc`");
    refused(&["specimen", "--diameter", "16"], 2, "has no unit");
    refused(&["specimen", "--shape", "bar", "--size", "16x8mm"], 2, "expected three lengths");
    refused(&["specimen", "--shape", "cube"], 2, "invalid value 'cube'");
    refused(&["specimen", "--lattice", "1"], 2, "invalid lattice");
    refused(&["specimen", "--seed", "-1"], 2, "-1");
    refused(&["specimen", "--max-beam-length", "0"], 2, "must be positive");
    refused(&["specimen", "--initial-speed", "-1m/s"], 2, "must not be negative");
}

#[test]
fn unknown_flags_and_subcommands_are_refused_in_one_line() {
    refused(&["specimen", "--bogus"], 2, "unexpected argument '--bogus'");
    refused(&["specimens"], 2, "unrecognized subcommand");
}

#[test]
fn inconsistent_flags_are_refused_in_one_line() {
    refused(&["specimen", "--shape", "bar", "--diameter", "8mm"], 1, "--diameter applies to --shape sphere");
    refused(&["specimen", "--size", "16x8x8mm"], 1, "--size applies to --shape bar");
    refused(&["specimen", "--out", "x.txt"], 1, "must end in .shs");
    refused(&["specimen", "--vtk", "x.vtu"], 1, "must end in .vtp or .vtk");
    refused(&["specimen", "--d-max", "0.7mm", "--spacing", "0.6mm"], 1, "spacing");
}

#[test]
fn help_succeeds() {
    let out = shatter(&["specimen", "--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("--diameter"));
}

#[test]
fn a_tiny_specimen_prints_json_and_writes_its_files() {
    let dir: PathBuf = std::env::temp_dir().join(format!("shatter-cli-specimen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (shs, vtp) = (dir.join("tiny.shs"), dir.join("tiny.vtp"));
    let out = shatter(&[
        "specimen",
        "--lattice",
        "4",
        "--shape",
        "bar",
        "--size",
        "1.6x1.6x1.6mm",
        "--randomise-time",
        "0.1ms",
        "--max-compaction-time",
        "0.4ms",
        "--stiffening-steps",
        "200",
        "--seed",
        "5",
        "--threads",
        "1",
        "--json",
        "--out",
        shs.to_str().unwrap(),
        "--vtk",
        vtp.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "stderr: {stderr}");
    assert!(stderr.is_empty(), "no progress bar without a terminal: {stderr:?}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(stdout.lines().count(), 1, "one JSON object: {stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "particles",
        "beams",
        "solid_fraction",
        "density_kg_m3",
        "mean_coordination",
        "mean_beam_length_m",
        "q6",
        "seed",
        "generation_seconds",
    ] {
        assert!(v[key].is_number(), "{key} missing in {stdout}");
    }
    assert_eq!(v["fabric_eigenvalues"].as_array().map(Vec::len), Some(3));
    assert_eq!(v["seed"], 5);
    // The stepping phases say how often they built the neighbour list and
    // where their steps' time went.
    let compact = &v["report"]["phases"][1];
    assert_eq!(compact["phase"], "compact", "{stdout}");
    assert!(compact["neighbour_builds"].as_u64().is_some_and(|n| n >= 1), "{compact}");
    assert!(compact["kernel_seconds"]["correct"].as_f64().is_some_and(|s| s > 0.0), "{compact}");
    assert_eq!(v["report"]["phases"][2]["kernel_seconds"], serde_json::json!({}), "triangulate has no steps");
    let loaded = shatter_host::specimen::file::load(&shs).unwrap();
    assert_eq!(loaded.particles.len() as u64, v["particles"].as_u64().unwrap());
    assert_eq!(loaded.beams.len() as u64, v["beams"].as_u64().unwrap());
    assert!(std::fs::metadata(&vtp).unwrap().len() > 0);
    std::fs::remove_dir_all(&dir).unwrap();
}
