//! The impact driver on a small fcc sphere (about 400 particles):
//! exact restart from a checkpoint, slow and fast impacts, mass balance.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use shatter_host::impact::{ImpactConfig, ImpactRun, ImpactSpecimen, ImpactStop, StopReason, checkpoint, fcc_sphere};
use shatter_host::parallel::Rayon;

/// A 4.5 mm fcc sphere (369 particles, 1812 beams): the stand-in specimen,
/// built in milliseconds (generating one by the paper's recipe takes
/// minutes in the unoptimised test profile).
fn specimen() -> &'static ImpactSpecimen {
    static S: OnceLock<ImpactSpecimen> = OnceLock::new();
    S.get_or_init(|| fcc_sphere(4.5e-3, 7))
}

/// A 3 mm fcc sphere (87 particles, 360 beams).
fn tiny() -> &'static ImpactSpecimen {
    static S: OnceLock<ImpactSpecimen> = OnceLock::new();
    S.get_or_init(|| fcc_sphere(3e-3, 7))
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("impact-run").join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn config(velocity: f64, out: &Path) -> ImpactConfig {
    ImpactConfig {
        velocity_m_s: velocity,
        stop: ImpactStop { quiet_time_s: 20e-6, max_time_s: 150e-6, ..ImpactStop::default() },
        pictures: false,
        progress: false,
        out_dir: out.to_path_buf(),
        ..Default::default()
    }
}

fn run_steps(run: &mut ImpactRun, n: u64, exec: &Rayon) {
    for _ in 0..n {
        run.step(exec).expect("step");
    }
}

#[test]
fn resumed_run_is_bit_identical_to_an_uninterrupted_one() {
    let s = specimen().clone();
    let out = out_dir("resume");
    let exec = Rayon::new(2).unwrap();
    let n = 200;

    let mut whole = ImpactRun::new(config(120.0, &out), &s, &exec).unwrap();
    run_steps(&mut whole, 2 * n, &exec);

    let mut first = ImpactRun::new(config(120.0, &out), &s, &exec).unwrap();
    run_steps(&mut first, n, &exec);
    checkpoint::save(&first, &out.join(checkpoint::DIR)).unwrap();
    drop(first);
    // Another thread count, too: the results must not depend on it.
    let exec1 = Rayon::new(1).unwrap();
    let mut resumed = checkpoint::load(&out).unwrap();
    run_steps(&mut resumed, n, &exec1);

    assert!(whole.termination.broken > 0, "the window must contain breaking");
    assert!(whole.termination.contact_start_s.is_some(), "the window must contain plate contact");
    assert_eq!(resumed.sim.state_hash(), whole.sim.state_hash());
    assert_eq!(resumed.events, whole.events);
    assert_eq!(resumed.energy_series, whole.energy_series);
    assert_eq!(resumed.termination, whole.termination);
    assert_eq!(resumed.sim.state.energy, whole.sim.state.energy);
    assert_eq!(resumed.initial_positions, whole.initial_positions);
}

#[test]
fn corrupt_checkpoints_are_refused_with_one_line() {
    let s = specimen().clone();
    let out = out_dir("corrupt");
    let exec = Rayon::new(1).unwrap();
    let mut run = ImpactRun::new(config(100.0, &out), &s, &exec).unwrap();
    run_steps(&mut run, 3, &exec);
    let good = checkpoint::to_bytes(&run);
    assert!(checkpoint::from_bytes(&good).is_ok());

    let mut flipped = good.clone();
    let k = flipped.len() / 2;
    flipped[k] ^= 1;
    let mut version = good.clone();
    version[8] = 99;
    // Written by a build whose parameter structs had other fields: its
    // layout fingerprint differs (and its checksum holds).
    let mut layout = good.clone();
    layout[12] ^= 1;
    let body = layout.len() - 8;
    let sum = shatter_host::files::fnv1a64(&layout[..body]);
    layout[body..].copy_from_slice(&sum.to_le_bytes());
    let cases: [(&[u8], &str); 5] = [
        (&good[..good.len() - 100], "checksum"),
        (&flipped, "checksum"),
        (b"hello, not a checkpoint at all", "magic"),
        (&version, "version 99"),
        (&layout, "other model parameters"),
    ];
    for (bytes, expected) in cases {
        let Err(message) = checkpoint::from_bytes(bytes) else { panic!("accepted a bad checkpoint") };
        assert!(message.contains(expected), "`{message}` should mention {expected}");
        assert!(!message.contains('\n'));
    }
    let missing = checkpoint::load(&out.join("nowhere")).err().expect("missing checkpoint").to_string();
    assert!(missing.contains("cannot read") && !missing.contains('\n'), "{missing}");
}

fn finished(
    s: &ImpactSpecimen,
    velocity: f64,
    max_time: f64,
    name: &str,
) -> (ImpactRun, shatter_host::impact::ImpactOutcome) {
    let exec = Rayon::new(2).unwrap();
    let stop = ImpactStop { quiet_time_s: 5e-6, max_time_s: max_time, ..ImpactStop::default() };
    let config = ImpactConfig { stop, ..config(velocity, &out_dir(name)) };
    let mut run = ImpactRun::new(config, s, &exec).unwrap();
    let reason = run.run_to_end(&exec).unwrap();
    let outcome = run.finish(Some(reason)).unwrap();
    (run, outcome)
}

#[test]
fn slow_impact_leaves_one_large_fragment() {
    let (run, outcome) = finished(tiny(), 5.0, 40e-6, "slow");
    let s = &outcome.summary;
    assert!(s.largest_fragment_mass_fraction > 0.9, "largest fragment {}", s.largest_fragment_mass_fraction);
    assert!(s.contact_time_s.is_some(), "the specimen must have left the plate");
    assert_eq!(s.stop_reason, Some(StopReason::Settled));
    let mass: f64 = outcome.fragmentation.fragments.iter().map(|f| f.mass_kg).sum();
    assert!((mass - run.specimen.mass_kg).abs() <= 1e-12 * run.specimen.mass_kg);
    // Rebound: the centre of mass moves up at the end.
    let vz: f64 = outcome.fragmentation.fragments.iter().map(|f| f.mass_kg * f.velocity_m_s[2]).sum::<f64>() / mass;
    assert!(vz > 0.0, "centre of mass velocity {vz} m/s");
}

#[test]
fn fast_impact_breaks_into_many_fragments() {
    let (run, outcome) = finished(specimen(), 150.0, 10e-6, "fast");
    let s = &outcome.summary;
    assert!(s.fragments >= 20, "{} fragments", s.fragments);
    assert!(s.largest_fragment_mass_fraction < 0.6, "largest fragment {}", s.largest_fragment_mass_fraction);
    assert_eq!(s.broken_beams as usize, run.events.len());
    let fragments = &outcome.fragmentation.fragments;
    let mass: f64 = fragments.iter().map(|f| f.mass_kg).sum();
    assert!((mass - run.specimen.mass_kg).abs() <= 1e-12 * run.specimen.mass_kg);
    let particles: u64 = fragments.iter().map(|f| f.particle_count).sum();
    assert_eq!(particles, s.particles);
    assert!(fragments.windows(2).all(|w| w[0].mass_kg >= w[1].mass_kg));
}

#[test]
fn the_plain_driver_gives_the_record_and_writes_its_files() {
    // impact::run(config, specimen) is the record run to its end by the
    // same loop: the same summary figures and the files in the folder.
    let (run, outcome) = finished(tiny(), 60.0, 30e-6, "record");
    let out = out_dir("driver");
    let stop = ImpactStop { quiet_time_s: 5e-6, max_time_s: 30e-6, ..ImpactStop::default() };
    let config = ImpactConfig { stop, threads: 2, ..config(60.0, &out) };
    let summary = shatter_host::impact::run(config, tiny()).expect("the driver runs");
    let a = &outcome.summary;
    assert_eq!((summary.steps, summary.broken_beams, summary.fragments), (a.steps, a.broken_beams, a.fragments));
    assert_eq!(summary.largest_fragment_mass_fraction.to_bits(), a.largest_fragment_mass_fraction.to_bits());
    assert_eq!(run.sim.state.clock.step, summary.steps);
    for f in ["summary.json", "fragments.csv", "broken_beams.csv", "energy.csv", "realization.json"] {
        assert!(out.join(f).is_file(), "{f} written");
    }
}
