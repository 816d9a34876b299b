//! A deterministic step-count benchmark of the whole step.
//!
//! A seeded, jittered FCC block of 17 x 17 x 17 cells (19,652 particles,
//! every particle bonded to its 12 FCC neighbours, about 6 beams per
//! particle, Weibull thresholds of docs/model.md, "Breaking") falls onto the plate at
//! 120 m/s. Untimed warm-up steps run until the block touches the plate;
//! then a fixed number of steps (`SHATTER_BENCH_STEPS`, default 300) is
//! timed with the serial executor and with rayon pools of 1 and 2 threads,
//! each from its own fresh copy of the same state. The final state hashes
//! must agree: the process exits with status 1 when they do not.
//!
//! `cargo bench --bench step` prints one line per executor, the state hash,
//! and a compact JSON line (starting with `{"bench":"step"`) for scripts.

use std::process::ExitCode;
use std::time::Instant;

use shatter_host::parallel::Rayon;
use shatter_host::simulation::Simulation;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::StrainRule;
use shatter_kernel::sets::{BeamInit, ParticleInit};
use shatter_kernel::weibull::{self, WeibullParams};

/// The thresholds and breaking rule of the figures in BENCHMARKS.md (k = 0.3,
/// tension only: the defaults before the calibration), kept so that the
/// figures stay comparable.
fn bench_thresholds() -> WeibullParams {
    WeibullParams { eps_0: weibull::TABLE_EPS_0, theta_0: weibull::TABLE_THETA_0, shape: 0.3 }
}
use shatter_kernel::{Executor, Model, Serial, StepReport};
use shatter_suite::{L0, fcc_block};

/// FCC unit cells per edge (4 particles each).
const CELLS: usize = 17;
/// Seed of the jitter and the Weibull thresholds.
const SEED: u64 = 0x5EED_0001;
/// Impact speed [m/s].
const SPEED: f64 = 120.0;
/// Gap between the block's lowest point and the plate at the start [m].
const GAP: f64 = 2.0e-6;
/// Jitter of every coordinate [m].
const JITTER: f64 = 1.0e-5;
/// Timed steps unless `SHATTER_BENCH_STEPS` says otherwise.
const DEFAULT_STEPS: u64 = 300;
/// Warm-up steps after the first plate contact.
const EXTRA_WARMUP: u64 = 3;
/// Give up when the block has not reached the plate after this many steps.
const MAX_WARMUP: u64 = 100;

/// The falling block: particles moving at -[`SPEED`] in z, beams.
fn specimen() -> (Vec<ParticleInit>, Vec<BeamInit>) {
    // Nearest-neighbour distance 1.03 D: no initial overlaps; the cutoff
    // 1.2 D keeps the 12 nearest neighbours and drops the next shell (a).
    let a = std::f64::consts::SQRT_2 * L0 * 1.03;
    let (mut ps, bs) = fcc_block([CELLS; 3], a, JITTER, 1.2 * L0, Some(&bench_thresholds()), SEED, GAP);
    for p in &mut ps {
        p.velocity = Vec3::new(0.0, 0.0, -SPEED);
    }
    (ps, bs)
}

/// One step, with the break events drained.
fn step<E: Executor>(sim: &mut Simulation, exec: &E) -> StepReport {
    let r = sim.step(exec).unwrap_or_else(|e| panic!("step {} failed: {e:?}", sim.state.clock.step));
    sim.stepper.events_mut().clear();
    r
}

/// A fresh simulation of the specimen, primed and warmed up with `exec`:
/// `warmup` steps, or (for `None`) until the plate is touched and then
/// [`EXTRA_WARMUP`] more. Returns it with the number of warm-up steps.
fn prepared<E: Executor>(ps: &[ParticleInit], bs: &[BeamInit], exec: &E, warmup: Option<u64>) -> (Simulation, u64) {
    let mut model = Model::default();
    model.breaking.strain_rule = StrainRule::TensionOnly;
    let mut sim = Simulation::new(model, ps, bs).expect("valid specimen");
    sim.stepper.prime(&sim.model, &mut sim.state, exec).expect("priming");
    let steps = match warmup {
        Some(n) => {
            for _ in 0..n {
                step(&mut sim, exec);
            }
            n
        }
        None => {
            let mut n = 0;
            while step(&mut sim, exec).plate_contacts == 0 {
                n += 1;
                assert!(n < MAX_WARMUP, "the block has not reached the plate after {n} steps");
            }
            for _ in 0..EXTRA_WARMUP {
                step(&mut sim, exec);
            }
            n + 1 + EXTRA_WARMUP
        }
    };
    (sim, steps)
}

/// What one timed run measured.
struct Measured {
    executor: &'static str,
    threads: usize,
    seconds: f64,
    start_hash: u64,
    final_hash: u64,
    /// Intact beams when the timing started.
    beams_at_start: usize,
    /// Intact beams when it ended.
    beams_at_end: usize,
    /// The report of the last timed step.
    last: StepReport,
    /// Most plate contacts in any timed step.
    max_plate_contacts: usize,
    broken_at_start: usize,
    broken_at_end: usize,
    /// Steps per second in each quarter of the timed steps.
    quarters: [f64; 4],
}

impl Measured {
    fn steps_per_s(&self, steps: u64) -> f64 {
        steps as f64 / self.seconds
    }

    /// Beam-steps per second counting the mean of the intact beams at the
    /// start and the end of the timed steps.
    fn mean_beam_steps_per_s(&self, steps: u64) -> f64 {
        self.steps_per_s(steps) * 0.5 * (self.beams_at_start + self.beams_at_end) as f64
    }
}

fn measure<E: Executor>(
    executor: &'static str,
    exec: &E,
    ps: &[ParticleInit],
    bs: &[BeamInit],
    warmup: Option<u64>,
    steps: u64,
) -> (Measured, u64) {
    let (mut sim, warm) = prepared(ps, bs, exec, warmup);
    let start_hash = sim.state_hash();
    let beams_at_start = sim.state.beams.intact_count();
    let broken_at_start = sim.state.beams.broken_count();
    let mut max_plate_contacts = 0;
    let mut quarters = [0.0; 4];
    let t0 = Instant::now();
    let mut lap = (t0, 0);
    let mut last = None;
    for s in 1..=steps {
        let r = step(&mut sim, exec);
        max_plate_contacts = max_plate_contacts.max(r.plate_contacts);
        last = Some(r);
        let q = ((4 * s).div_ceil(steps) - 1) as usize;
        if s == steps || ((4 * (s + 1)).div_ceil(steps) - 1) as usize != q {
            let now = Instant::now();
            quarters[q] = (s - lap.1) as f64 / (now - lap.0).as_secs_f64();
            lap = (now, s);
        }
    }
    let seconds = t0.elapsed().as_secs_f64();
    let m = Measured {
        executor,
        threads: exec.threads(),
        seconds,
        start_hash,
        final_hash: sim.state_hash(),
        beams_at_start,
        last: last.expect("at least one timed step"),
        max_plate_contacts,
        broken_at_start,
        broken_at_end: sim.state.beams.broken_count(),
        beams_at_end: sim.state.beams.intact_count(),
        quarters,
    };
    (m, warm)
}

fn steps_from_env() -> Result<u64, String> {
    match std::env::var("SHATTER_BENCH_STEPS") {
        Err(_) => Ok(DEFAULT_STEPS),
        Ok(s) => match s.trim().parse::<u64>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(format!("SHATTER_BENCH_STEPS must be a positive integer, got {s:?}")),
        },
    }
}

fn main() -> ExitCode {
    let steps = match steps_from_env() {
        Ok(n) => n,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let (ps, bs) = specimen();
    let n = ps.len();
    println!(
        "specimen: {n} particles, {} beams ({:.2} per particle), FCC {CELLS}^3 cells, seed {SEED:#x}, v = {SPEED} m/s",
        bs.len(),
        bs.len() as f64 / n as f64
    );

    let (serial, warmup) = measure("serial", &Serial, &ps, &bs, None, steps);
    println!("warm-up: {warmup} untimed steps (first plate contact, then {EXTRA_WARMUP} more); timed: {steps} steps");
    let rayon1 = Rayon::new(1).expect("rayon pool of 1");
    let (r1, _) = measure("rayon", &rayon1, &ps, &bs, Some(warmup), steps);
    drop(rayon1);
    let rayon2 = Rayon::new(2).expect("rayon pool of 2");
    // The whole run on a pool thread keeps the serial phases next to the
    // parallel ones (see Rayon::install).
    let (r2, _) = rayon2.install(|| measure("rayon", &rayon2, &ps, &bs, Some(warmup), steps));
    drop(rayon2);
    let runs = [serial, r1, r2];

    println!("beam-st/s counts the intact beams at the start of the timing, mean-b-st/s the mean of start and end");
    println!(
        "{:<8} {:>7} {:>9} {:>9} {:>13} {:>13} {:>13} {:>13} {:>13}",
        "executor",
        "threads",
        "time [s]",
        "steps/s",
        "particle-st/s",
        "p-st/s/thread",
        "beam-st/s",
        "b-st/s/thread",
        "mean-b-st/s"
    );
    for m in &runs {
        let sps = m.steps_per_s(steps);
        let t = m.threads as f64;
        let (pps, bps) = (sps * n as f64, sps * m.beams_at_start as f64);
        println!(
            "{:<8} {:>7} {:>9.3} {:>9.2} {:>13.4e} {:>13.4e} {:>13.4e} {:>13.4e} {:>13.4e}",
            m.executor,
            m.threads,
            m.seconds,
            sps,
            pps,
            pps / t,
            bps,
            bps / t,
            m.mean_beam_steps_per_s(steps)
        );
    }
    for m in &runs {
        let q = m.quarters.map(|v| format!("{v:.1}"));
        println!("{} x{}: steps/s by quarter of the timed steps: {}", m.executor, m.threads, q.join(", "));
    }
    let first = &runs[0];
    println!(
        "final state: contacts {}, plate contacts {} (max {} in the timed steps), broken beams {} ({} before timing) of {}, \
         intact {} -> {} in the timed steps",
        first.last.contacts,
        first.last.plate_contacts,
        first.max_plate_contacts,
        first.broken_at_end,
        first.broken_at_start,
        bs.len(),
        first.beams_at_start,
        first.beams_at_end
    );
    let same_start = runs.iter().all(|m| m.start_hash == first.start_hash);
    let same_final = runs.iter().all(|m| {
        m.final_hash == first.final_hash
            && m.broken_at_end == first.broken_at_end
            && m.last.contacts == first.last.contacts
            && m.last.plate_contacts == first.last.plate_contacts
    });
    for m in &runs {
        println!(
            "state hash ({} x{}): start {:#018x}, final {:#018x}",
            m.executor, m.threads, m.start_hash, m.final_hash
        );
    }

    let json_runs: Vec<String> = runs
        .iter()
        .map(|m| {
            let sps = m.steps_per_s(steps);
            format!(
                concat!(
                    r#"{{"executor":"{}","threads":{},"seconds":{:.6},"steps_per_s":{:.4},"#,
                    r#""particle_steps_per_s":{:.6e},"beam_steps_per_s":{:.6e},"mean_beam_steps_per_s":{:.6e},"#,
                    r#""start_hash":"{:#018x}","final_hash":"{:#018x}"}}"#
                ),
                m.executor,
                m.threads,
                m.seconds,
                sps,
                sps * n as f64,
                sps * m.beams_at_start as f64,
                m.mean_beam_steps_per_s(steps),
                m.start_hash,
                m.final_hash
            )
        })
        .collect();
    println!(
        concat!(
            r#"{{"bench":"step","particles":{},"beams":{},"beams_intact_at_start":{},"beams_intact_at_end":{},"#,
            r#""warmup_steps":{},"steps":{},"#,
            r#""contacts":{},"plate_contacts":{},"broken_beams":{},"hashes_equal":{},"runs":[{}]}}"#
        ),
        n,
        bs.len(),
        first.beams_at_start,
        first.beams_at_end,
        warmup,
        steps,
        first.last.contacts,
        first.last.plate_contacts,
        first.broken_at_end,
        same_start && same_final,
        json_runs.join(",")
    );

    if same_start && same_final {
        println!("hashes agree across executors and thread counts");
        ExitCode::SUCCESS
    } else {
        eprintln!("state hashes differ between executors or thread counts (start equal: {same_start})");
        ExitCode::FAILURE
    }
}
