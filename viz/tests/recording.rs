//! The Rerun recording of a small impact (the host's `--features viz`),
//! saved to a file and read back by an independent reader: the `rerun`
//! command-line tool and Python reader of the matching PyPI wheel,
//! installed by `scripts/install-viewer` (skipped with a message where that
//! cannot run).
//!
//! It lives in the viz crate (a dev-dependency on the host with `viz`) so
//! that `cargo test -p shatter-viz` builds rerun once, under one feature
//! set, for the viz crate's own tests and this one; the workspace's other
//! test binaries never link rerun.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Parser;
use shatter_host::impact::finish_observed;
use shatter_host::impact::viz::{RerunObserver, VizArgs};
use shatter_host::impact::{ImpactConfig, ImpactRun, fcc_sphere};
use shatter_host::parallel::Rayon;

#[derive(Parser, Debug)]
struct Cli {
    #[command(flatten)]
    viz: VizArgs,
}

fn parse(args: &[&str]) -> Result<VizArgs, clap::Error> {
    Cli::try_parse_from(std::iter::once("test").chain(args.iter().copied())).map(|c| c.viz)
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("viz-recording").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `rerun` binary of the matching wheel, installed on first use.
fn rerun_cli() -> Result<PathBuf, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/install-viewer");
    let out = Command::new(&script).output().map_err(|e| format!("cannot run {}: {e}", script.display()))?;
    if !out.status.success() {
        return Err(format!(
            "scripts/install-viewer failed: {}",
            String::from_utf8_lossy(&out.stderr).lines().rfind(|l| !l.trim().is_empty()).unwrap_or("")
        ));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let path = PathBuf::from(stdout.lines().last().unwrap_or("").trim());
    if path.is_file() { Ok(path) } else { Err(format!("scripts/install-viewer printed no binary ({stdout})")) }
}

#[test]
fn nothing_is_streamed_without_a_rerun_option() {
    let plain = parse(&[]).unwrap();
    assert!(plain.rerun.is_none());
    assert_eq!(plain, VizArgs::default());
    assert!(plain.open().unwrap().is_none());
    assert!(parse(&["--viz-color", "speed", "--viz-every", "2us"]).unwrap().rerun.is_none());
    assert!(parse(&["--save", "x.rrd"]).unwrap().rerun.is_some());
    assert!(parse(&["--spawn"]).unwrap().rerun.is_some());
    assert!(parse(&["--connect"]).unwrap().rerun.is_some());
    assert!(parse(&["--viz-every", "0us"]).is_err());
}

#[test]
fn a_recording_that_cannot_be_saved_is_a_one_line_error() {
    let args = parse(&["--save", "/nonexistent-shatter-dir/run.rrd"]).unwrap();
    let m = args.open().err().expect("saving into a missing folder must fail").to_string();
    assert!(m.starts_with("recording: ") && !m.contains('\n'), "{m}");
}

/// One row: sim_time \[ns\] (-1 for static data) and the instances of each
/// component.
type Row = (i64, BTreeMap<String, usize>);

/// What `read_recording.py` prints.
#[derive(serde::Deserialize)]
struct Read {
    /// Per entity, its rows.
    entities: BTreeMap<String, Vec<Row>>,
    /// The blueprint's views: (class, origin).
    views: Vec<(String, String)>,
}

#[test]
fn recording_of_a_small_impact_reads_back_with_the_rerun_tools() {
    let dir = tmp("small");
    let file = dir.join("run.rrd");
    let s = fcc_sphere(4.5e-3, 7);
    let exec = Rayon::new(2).unwrap();
    let config = ImpactConfig {
        velocity_m_s: 120.0,
        stop: shatter_host::impact::ImpactStop { quiet_time_s: 5e-6, max_time_s: 12e-6, ..Default::default() },
        pictures: false,
        progress: false,
        out_dir: dir.join("out"),
        ..Default::default()
    };
    std::fs::create_dir_all(&config.out_dir).unwrap();
    let mut run = ImpactRun::new(config, &s, &exec).unwrap();
    // The network and the acceleration colours too (fragment colours are
    // the default, in the unit tests and the benchmark).
    let args = parse(&["--save", file.to_str().unwrap(), "--viz-beams", "--viz-color", "acceleration"]).unwrap();
    let mut observer = RerunObserver::new(args.open().unwrap().unwrap(), &args, &run).unwrap();
    finish_observed(&mut run, &exec, &mut observer).unwrap();
    let frames = observer.frames();
    observer.into_result().unwrap();
    assert!(dir.join("out/summary.json").is_file(), "the impact's outputs are written as usual");
    assert!(frames >= 12, "one frame per microsecond, and the end: {frames}");
    let broken = run.events.len();
    assert!(broken > 0, "the window must contain breaking");

    let rerun = match rerun_cli() {
        Ok(p) => p,
        Err(m) => {
            eprintln!("SKIP recording read-back: {m}");
            return;
        }
    };
    let verify = Command::new(&rerun).args(["rrd", "verify"]).arg(&file).output().unwrap();
    assert!(verify.status.success(), "rerun rrd verify: {}", String::from_utf8_lossy(&verify.stderr));

    let python = rerun.with_file_name("python");
    let reader = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_recording.py");
    let out = Command::new(&python).arg(&reader).arg(&file).output().unwrap();
    assert!(out.status.success(), "read_recording.py: {}", String::from_utf8_lossy(&out.stderr));
    let read: Read = serde_json::from_slice(&out.stdout).unwrap();
    let rows = &read.entities;

    // The default layout: the 3D view, the cut and the time series.
    let has = |class: &str, origin: &str| read.views.iter().any(|(c, o)| c == class && o == origin);
    assert!(has("3D", "/world") && has("2D", "/cut") && has("TimeSeries", "/series"), "views: {:?}", read.views);

    for path in [
        "/world/particles",
        "/world/plate",
        "/cut/particles",
        "/cut/plate",
        "/series/broken_beams",
        "/series/fragments",
        "/series/largest_fraction",
        "/series/energy/total",
        "/series/energy/kinetic_translational",
        "/world/beams",
    ] {
        assert!(rows.contains_key(path), "{path} missing; entities: {:?}", rows.keys().collect::<Vec<_>>());
    }

    // Every logged frame moves all particles; the radii are static.
    let n = s.particles.len();
    let particles = &rows["/world/particles"];
    let count = |rows: &[Row], component: &str, temporal: bool| -> Vec<usize> {
        rows.iter()
            .filter(|(t, _)| (*t >= 0) == temporal)
            .filter_map(|(_, c)| c.iter().find(|(k, _)| k.ends_with(component)).map(|(_, &v)| v))
            .collect()
    };
    let positions = count(particles, "positions", true);
    assert_eq!(positions.len() as u64, frames, "one positions row per frame");
    assert!(positions.iter().all(|&p| p == n), "{n} particles in every frame: {positions:?}");
    assert_eq!(count(particles, "radii", false), vec![n]);

    // The broken beams: one child per frame, appearing over time; together
    // every break event.
    let mut by_time: Vec<(i64, usize)> = rows
        .iter()
        .filter(|(path, _)| path.starts_with("/world/broken_beams/"))
        .flat_map(|(_, r)| {
            r.iter().map(|(t, c)| (*t, c.iter().find(|(k, _)| k.ends_with("positions")).map_or(0, |x| *x.1)))
        })
        .collect();
    by_time.sort();
    assert!(by_time.iter().all(|(t, _)| *t >= 0), "broken beams are temporal");
    let times: std::collections::BTreeSet<i64> = by_time.iter().map(|(t, _)| *t).collect();
    assert!(times.len() >= 3, "the broken beams must grow over several frames: {by_time:?}");
    assert_eq!(by_time.iter().map(|(_, k)| k).sum::<usize>(), broken, "every break once");
    // The intact network (not decimated at this size) thins out as beams
    // break.
    let mut network: Vec<(i64, usize)> = rows["/world/beams"]
        .iter()
        .filter_map(|(t, c)| c.iter().find(|(k, _)| k.ends_with("strips")).map(|(_, &v)| (*t, v)))
        .collect();
    network.sort();
    assert_eq!(network.first().map(|x| x.1), Some(s.beams.len()), "{network:?}");
    assert_eq!(network.last().map(|x| x.1), Some(s.beams.len() - broken), "{network:?}");
    let series = count(&rows["/series/broken_beams"], "scalars", true);
    assert_eq!(series.len() as u64, frames);
}
