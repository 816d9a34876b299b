//! The impact driver: runs an [`ImpactRun`] to its end with its observers
//! (a live view, the checkpoints), then hands the finished record to the
//! writers ([`super::output`], [`super::pictures`]). The record knows
//! nothing of this loop or of the writers; they all read it.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use shatter_kernel::Executor;

use super::checkpoint::Checkpoints;
use super::observe::{NoObserver, Observer};
use super::output::{self, ImpactOutcome, ImpactSummary};
use super::record::{ImpactRun, StopReason};
use super::{ImpactConfig, ImpactError, ImpactSpecimen, pictures};
use crate::parallel::Rayon;
use crate::timing;

impl ImpactRun {
    /// Steps until the run is over, writing a checkpoint every
    /// [`ImpactConfig::checkpoint_every`] steps and showing progress.
    pub fn run_to_end<E: Executor + Sync>(&mut self, exec: &E) -> Result<StopReason, ImpactError> {
        self.run_to_end_observed(exec, &mut NoObserver)
    }

    /// [`Self::run_to_end`], with `observer` called before the first step,
    /// after every step and at the end; the checkpoints ([`Checkpoints`])
    /// are the observer called after it.
    pub fn run_to_end_observed<E: Executor + Sync, O: Observer + Send + ?Sized>(
        &mut self,
        exec: &E,
        observer: &mut O,
    ) -> Result<StopReason, ImpactError> {
        let mut checkpoints = Checkpoints::of(&self.config);
        let mut observers = (observer, &mut checkpoints);
        // The whole loop inside the executor's scope (a pool thread): the
        // serial phases and the driver then run next to the parallel ones.
        exec.scope(|| {
            let mut progress = Progress::new(&self.config, self.dt_s());
            observers.frame(self);
            let reason = loop {
                if let Some(reason) = self.stop_reason() {
                    break reason;
                }
                self.step(exec)?;
                observers.frame(self);
                if let Some(e) = observers.take_failure() {
                    return Err(e);
                }
                progress.update(self);
            };
            progress.finish();
            observers.finish(self);
            Ok(reason)
        })
    }

    /// Ends the run: a last energy row, the fragments and the summary.
    pub fn finish(&mut self, reason: Option<StopReason>) -> Result<ImpactOutcome, ImpactError> {
        self.close();
        let fragmentation = self.fragmentation()?;
        let summary = ImpactSummary::of(self, &fragmentation, reason);
        Ok(ImpactOutcome { summary, fragmentation })
    }
}

/// Runs one impact of `specimen` under `config` to its end, on
/// `config.threads` threads, and moves its outputs into `config.out_dir`
/// when complete (on a failure, `failure.json` alone): the plain driver
/// that `shatter impact` wraps and a binding calls. A finished run in
/// `config.out_dir` is refused ([`output::claim`]). The result does not
/// depend on the thread count.
pub fn run(mut config: ImpactConfig, specimen: &ImpactSpecimen) -> Result<ImpactSummary, ImpactError> {
    config.validate()?;
    let out = std::mem::replace(&mut config.out_dir, std::path::PathBuf::new());
    config.out_dir = output::claim(&out, false)?;
    let exec = Rayon::new(config.threads).map_err(|e| ImpactError::Threads(e.to_string()))?;
    let staging = config.out_dir.clone();
    let mut run = ImpactRun::new(config, specimen, &exec).inspect_err(|_| {
        let _ = std::fs::remove_dir_all(&staging);
    })?;
    run.config.threads = exec.threads();
    finish_into(&mut run, &exec, &mut NoObserver, &out)
}

/// [`finish_observed`] of a run whose folder is the staging folder of
/// `out` ([`output::claim`]), then the folder moved into place at `out`
/// ([`output::commit`]) once its summary is written (also when a picture
/// failed after it: the data are kept); when the run failed, `out` is left
/// with only `failure.json`, or as it was if it holds a finished run
/// ([`output::abandon`]), and the error says which.
pub fn finish_into<E: Executor + Sync, O: Observer + Send + ?Sized>(
    run: &mut ImpactRun,
    exec: &E,
    observer: &mut O,
    out: &std::path::Path,
) -> Result<ImpactSummary, ImpactError> {
    let staging = run.config.out_dir.clone();
    let result = finish_observed(run, exec, observer);
    if staging.join(output::SUMMARY_FILE).is_file() {
        output::commit(&staging, out)?;
        return result;
    }
    let note = output::abandon(&staging, out);
    match result {
        Err(e) if note.is_empty() => Err(e),
        Err(e) => Err(ImpactError::Abandoned(Box::new(e), note)),
        Ok(_) => Err(ImpactError::Config(format!("{}: the run wrote no summary{note}", out.display()))),
    }
}

/// Runs `run` to its end and writes its outputs into its folder (or, when
/// the run fails, `failure.json` alone, see [`output::write_failure`]).
pub fn finish<E: Executor + Sync>(run: &mut ImpactRun, exec: &E) -> Result<ImpactSummary, ImpactError> {
    finish_observed(run, exec, &mut NoObserver)
}

/// [`finish`], with `observer` following the run.
pub fn finish_observed<E: Executor + Sync, O: Observer + Send + ?Sized>(
    run: &mut ImpactRun,
    exec: &E,
    observer: &mut O,
) -> Result<ImpactSummary, ImpactError> {
    let dir = run.config.out_dir.clone();
    let reason = match run.run_to_end_observed(exec, observer) {
        Ok(reason) => reason,
        Err(e) => {
            // Where and why it failed; the error is what the caller
            // reports.
            let _ = output::write_failure(run, &e, &dir);
            return Err(e);
        }
    };
    run.phases.driver_lap();
    let outcome = run.finish(Some(reason))?;
    output::write_all(run, &outcome, &dir)?;
    if run.config.pictures {
        pictures::write_pictures(run, &outcome, &dir)?;
    }
    Ok(outcome.summary)
}

/// The wall time of the run's steps by phase, as a table (what `shatter
/// impact` prints after a run; a library caller or a sweep's task asks for
/// it rather than getting it on stderr).
pub fn phase_table(run: &ImpactRun) -> String {
    let phases = run.phases.ordered();
    let wall: f64 = phases.iter().map(|(_, s)| s).sum();
    format!("wall time of the steps by phase ({wall:.1} s in this process)\n{}", timing::table(&phases, wall))
}

/// The progress bar: simulated time, broken beams and fragments, on a
/// terminal only.
struct Progress {
    bar: ProgressBar,
    last: Instant,
}

impl Progress {
    fn new(config: &ImpactConfig, dt_s: f64) -> Self {
        let show = crate::progress::visible(config.progress);
        let total = (config.stop.max_time_s / dt_s).ceil() as u64;
        let bar = if show { ProgressBar::new(total) } else { ProgressBar::hidden() };
        if let Ok(style) = ProgressStyle::with_template("{bar:30} {msg} [{elapsed_precise}]") {
            bar.set_style(style);
        }
        Self { bar, last: Instant::now() - Duration::from_secs(1) }
    }

    fn update(&mut self, run: &ImpactRun) {
        if self.bar.is_hidden() || self.last.elapsed() < Duration::from_millis(500) {
            return;
        }
        self.last = Instant::now();
        // The stop rule's last fragment check, not a fresh one: finding the
        // fragments is serial work that would idle the other cores.
        let largest = match run.termination.reference {
            Some(o) => format!(", largest fragment {:.1} %", 100.0 * o.largest_kg / run.specimen.mass_kg),
            None => String::new(),
        };
        self.bar.set_position(run.sim.state.clock.step);
        self.bar.set_message(format!(
            "t = {:.1} us, {} broken beams{largest}",
            run.sim.state.clock.time * 1e6,
            run.termination.broken,
        ));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
