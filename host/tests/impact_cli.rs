//! `shatter impact` through its arguments: the files it writes, `--resume`,
//! and one-line errors for bad input.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use clap::Parser;
use shatter_host::cli::impact::{self as cli, ImpactArgs};
use shatter_host::impact::{ImpactError, ImpactRequest, fcc_sphere};
use shatter_host::specimen::Specimen;
use shatter_host::specimen::preset::{self, Preset};

#[derive(Parser)]
struct Cmd {
    #[command(flatten)]
    args: ImpactArgs,
}

fn parse(args: &[&str]) -> Result<ImpactArgs, clap::Error> {
    Cmd::try_parse_from(std::iter::once("impact").chain(args.iter().copied())).map(|c| c.args)
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("impact-cli").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The stand-in fcc sphere of 3 mm (87 particles) saved as a specimen file.
fn specimen_file() -> &'static Path {
    static F: OnceLock<PathBuf> = OnceLock::new();
    F.get_or_init(|| {
        let fcc = fcc_sphere(3e-3, 7);
        let mut params = preset::sphere_params(3e-3);
        params.seed = 7;
        let s = Specimen { params, particles: fcc.particles, beams: fcc.beams, report: None };
        let path = tmp("specimen").join("sphere.shs");
        s.save(&path).unwrap();
        path
    })
}

fn run_err(args: &[&str]) -> String {
    let args = parse(args).expect("arguments parse");
    let e: ImpactError = cli::run(&args).expect_err("the run must fail");
    let m = e.to_string();
    assert!(!m.contains('\n'), "one line: {m}");
    m
}

#[test]
fn outputs_exist_and_parse() {
    let out = tmp("outputs");
    let f = specimen_file().to_str().unwrap();
    let o = out.to_str().unwrap();
    let args = parse(&[
        "--specimen",
        f,
        "--velocity",
        "80m/s",
        "--out",
        o,
        "--max-time",
        "20us",
        "--quiet-time",
        "5us",
        "--threads",
        "2",
        "--checkpoint-every",
        "500",
    ])
    .unwrap();
    let summary = cli::run(&args).unwrap();
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "velocity_m_s",
        "seed",
        "particles",
        "beams",
        "steps",
        "simulated_time_s",
        "broken_beams",
        "fragments",
        "largest_fragment_mass_fraction",
        "second_largest_fragment_mass_fraction",
        "mean_fragment_mass_m2_m1",
        "contact_time_s",
        "energy",
        "wall_seconds",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(json["velocity_m_s"], 80.0);
    assert!(json["energy"]["kinetic_translational_j"].is_number());
    assert_eq!(json["fragments"].as_u64(), Some(summary.fragments));

    let csv = |name: &str| std::fs::read_to_string(out.join(name)).unwrap();
    let fragments = csv("fragments.csv");
    assert_eq!(fragments.lines().count() as u64, summary.fragments + 1);
    let mass: f64 = fragments.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap()).sum();
    assert!((mass - summary.total_mass_kg).abs() < 1e-9 * summary.total_mass_kg);
    let broken = csv("broken_beams.csv");
    assert_eq!(broken.lines().count() as u64, summary.broken_beams + 1);
    assert!(broken.lines().nth(1).is_some_and(|l| l.split(',').count() == 11));
    let energy = csv("energy.csv");
    assert!(energy.lines().count() > 10);
    let last: Vec<&str> = energy.lines().last().unwrap().split(',').collect();
    assert_eq!(last[0].parse::<u64>().unwrap(), summary.steps);
    for name in ["crack_pattern", "broken_beams", "meridional_cut"] {
        for ext in ["png", "svg"] {
            let len = std::fs::metadata(out.join(format!("{name}.{ext}"))).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{name}.{ext} missing or empty");
        }
    }
    assert!(out.join("checkpoint").join("checkpoint.bin").exists());
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");

    assert!(!out.with_file_name(".outputs.partial").exists(), "the staging folder is gone");

    // A finished run is not resumed (it would be written over).
    let m = run_err(&["--resume", o]);
    assert!(m.contains("nothing to resume"), "{m}");
    // Its last checkpoint, as a killed run leaves it (in the staging
    // folder of its --out), resumes to the same end.
    let killed = out.with_file_name("outputs-killed");
    let _ = std::fs::remove_dir_all(&killed);
    let staging = out.with_file_name(".outputs-killed.partial").join("checkpoint");
    std::fs::create_dir_all(&staging).unwrap();
    std::fs::copy(out.join("checkpoint").join("checkpoint.bin"), staging.join("checkpoint.bin")).unwrap();
    let k = killed.to_str().unwrap();
    let m = run_err(&["--specimen", f, "--out", k, "--max-time", "20us", "--checkpoint-every", "500"]);
    assert!(m.contains("--resume"), "rerunning the original command refuses: {m}");
    let resumed = cli::run(&parse(&["--resume", k, "--threads", "1"]).unwrap()).unwrap();
    assert!(killed.join("summary.json").is_file());
    assert_eq!(resumed.steps, summary.steps);
    assert_eq!(resumed.broken_beams, summary.broken_beams);
    assert_eq!(resumed.fragments, summary.fragments);
    assert_eq!(resumed.energy, summary.energy);
}

#[test]
fn bad_velocities_are_one_line_errors() {
    let f = specimen_file().to_str().unwrap();
    let out = tmp("bad-velocity");
    let o = out.to_str().unwrap();
    let m = run_err(&["--specimen", f, "--velocity", "-5m/s", "--out", o]);
    assert!(m.contains("velocity must be positive"), "{m}");
    let e = parse(&["--velocity", "1e400m/s"]).expect_err("an infinite speed is refused").to_string();
    assert!(e.contains("not finite"), "{e}");
    let e = parse(&["--velocity", "120"]).expect_err("a speed without a unit is refused").to_string();
    assert!(e.contains("no unit"), "{e}");
    let e = parse(&["--velocity", "fast"]).expect_err("not a number").to_string();
    assert!(e.contains("invalid speed"), "{e}");
    let mut args = parse(&["--specimen", f, "--out", o]).unwrap();
    args.velocity = Some(f64::NAN);
    let m = cli::run(&args).err().unwrap().to_string();
    assert!(m.contains("finite"), "{m}");
}

#[test]
fn unreadable_specimen_is_a_one_line_error() {
    let dir = tmp("bad-specimen");
    let o = dir.join("out");
    let missing = dir.join("missing.shs");
    let m = run_err(&["--specimen", missing.to_str().unwrap(), "--out", o.to_str().unwrap()]);
    assert!(m.contains("missing.shs"), "{m}");
    let garbage = dir.join("garbage.shs");
    std::fs::write(&garbage, b"this is not a specimen").unwrap();
    let m = run_err(&["--specimen", garbage.to_str().unwrap(), "--out", o.to_str().unwrap()]);
    assert!(m.starts_with("specimen:"), "{m}");
}

#[test]
fn unwritable_output_folder_is_a_one_line_error() {
    let dir = tmp("bad-out");
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let o = file.join("out");
    let m = run_err(&["--specimen", specimen_file().to_str().unwrap(), "--out", o.to_str().unwrap()]);
    assert!(m.contains("output folder"), "{m}");
}

#[test]
fn resume_without_checkpoint_is_a_one_line_error() {
    let dir = tmp("no-checkpoint");
    let m = run_err(&["--resume", dir.to_str().unwrap()]);
    assert!(m.contains("checkpoint") && m.contains("--checkpoint-every"), "{m}");
}

#[test]
fn conflicting_arguments_are_refused() {
    assert!(parse(&["--resume", "x", "--velocity", "100m/s"]).is_err());
    assert!(parse(&["--specimen", "x", "--preset", "paper"]).is_err());
    let a = parse(&[]).unwrap();
    assert_eq!(a.request().unwrap(), ImpactRequest::default());
    assert_eq!(a.config().unwrap().velocity_m_s, Preset::Default.default_velocity());
    assert_eq!(parse(&["--preset", "paper"]).unwrap().config().unwrap().velocity_m_s, 120.0);
    assert_eq!(parse(&["--diameter", "6mm"]).unwrap().config().unwrap().velocity_m_s, preset::DEFAULT_VELOCITY);
    assert_eq!(parse(&["--specimen", "x.shs"]).unwrap().config().unwrap().velocity_m_s, preset::DEFAULT_VELOCITY);
}

#[test]
fn a_checkpoint_that_cannot_be_written_ends_the_run_in_one_line() {
    use shatter_host::impact::{finish_into, observe::NoObserver};
    let out = tmp("checkpoint-blocked");
    let f = specimen_file().to_str().unwrap();
    let o = out.to_str().unwrap();
    let args =
        parse(&["--specimen", f, "--out", o, "--max-time", "20us", "--checkpoint-every", "100", "--no-pictures"])
            .unwrap();
    let mut run = args.request().unwrap().start(&args.choice, &shatter_kernel::Serial).unwrap();
    // A file where the checkpoint folder goes (refused for root too).
    std::fs::write(run.config.out_dir.join("checkpoint"), b"in the way").unwrap();
    let m = finish_into(&mut run, &shatter_kernel::Serial, &mut NoObserver, &out).unwrap_err().to_string();
    assert!(m.contains("checkpoint") && !m.contains('\n'), "{m}");
    let names: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, ["failure.json"], "the failure is recorded, and nothing else");
}
