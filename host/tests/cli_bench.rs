//! `shatter bench`: the same state hash for every thread count, the JSON
//! keys the issue names, and one-line errors for bad input.

use std::path::PathBuf;
use std::process::{Command, Output};

fn shatter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shatter")).args(args).env("CI", "true").output().expect("the binary runs")
}

/// A small specimen (a 10^3 lattice cut to a 4 mm sphere: enough beams to
/// split each phase into several tasks).
fn specimen(dir: &std::path::Path) -> PathBuf {
    let shs = dir.join("bench.shs");
    let out = shatter(&[
        "specimen",
        "--lattice",
        "10",
        "--diameter",
        "4mm",
        "--randomise-time",
        "0.1ms",
        "--max-compaction-time",
        "0.4ms",
        "--stiffening-steps",
        "200",
        "--seed",
        "3",
        "--threads",
        "1",
        "--out",
        shs.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    shs
}

#[test]
fn bench_hash_is_the_same_for_one_and_two_threads() {
    let dir = std::env::temp_dir().join(format!("shatter-cli-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shs = specimen(&dir);
    let run = |threads: &str| {
        let out =
            shatter(&["bench", "--specimen", shs.to_str().unwrap(), "--steps", "40", "--threads", threads, "--json"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for key in [
            "steps_per_second",
            "particle_steps_per_second",
            "beam_steps_per_second",
            "threads",
            "particles",
            "beams",
            "state_hash",
        ] {
            assert!(v.get(key).is_some(), "missing {key}: {v}");
        }
        assert_eq!(v["steps"], 40);
        assert!(v["steps_per_second"].as_f64().unwrap() > 0.0);
        v
    };
    let (a, b) = (run("1"), run("2"));
    assert_eq!(a["threads"], 1);
    assert_eq!(b["threads"], 2);
    assert!(a["particles"].as_u64().unwrap() > 200, "{a}");
    assert_eq!(a["state_hash"], b["state_hash"], "thread count changed the result");
    assert_eq!(a["state_hash"], run("1")["state_hash"], "a rerun changed the result");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_refuses_bad_input_in_one_line() {
    for (args, needle) in [
        (&["bench", "--steps", "0"][..], "0 is not in 1.."),
        (&["bench", "--velocity", "-3m/s"][..], "must be positive"),
        (&["bench", "--specimen", "/nonexistent/x.shs"][..], "x.shs"),
    ] {
        let out = shatter(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: not one line: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
