//! The sweep's drivers: the local sweep and the Slurm submission as plain
//! functions over a [`SweepPlan`], the plain data that `shatter sweep`
//! ([`super::cli::SweepArgs::plan`]) and the Python binding build.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use super::plan::{self, Manifest, Plan, RunKey};
use super::slurm::{self, SlurmArgs, Submission};
use super::task::{self, Outcome, RunSettings, Runner, is_finished};
use super::{PARTIAL_DIR, SPECIMEN_DIR};
use crate::analysis::folder::{self, FolderPlan};
use crate::impact::output;
use crate::parallel::Rayon;

/// A sweep as plain data: its runs, the settings its folder is bound to,
/// and how to run them here.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPlan {
    /// The runs asked for, velocity-major.
    pub keys: Vec<RunKey>,
    /// The physics and the specimens the folder is bound to.
    pub manifest: Manifest,
    /// The sweep folder.
    pub out: PathBuf,
    /// The specimen file every realization shares (each redraws its
    /// thresholds), or none: generated per realization.
    pub specimen_file: Option<PathBuf>,
    /// The per-run settings that are not physics.
    pub settings: RunSettings,
    /// Worker threads for the whole sweep (0: one per core).
    pub threads: usize,
    /// Whether the folder is analysed at the end.
    pub analyze: bool,
    /// A progress bar (shown on a terminal, never in CI).
    pub progress: bool,
    /// The Rerun options for one run, and that run's folder name (none:
    /// the first still to do).
    #[cfg(feature = "viz")]
    pub viz: (crate::impact::viz::VizArgs, Option<String>),
}

/// What a sweep did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepReport {
    /// Runs the sweep asks for.
    pub total: usize,
    /// Runs found finished and not redone.
    pub skipped: usize,
    /// Runs finished now, with their folder names.
    pub finished: Vec<String>,
    /// Runs that failed, with the one-line reason.
    pub failed: Vec<(String, String)>,
    /// Specimens generated now.
    pub specimens_generated: usize,
    /// The analysis table, if the analysis ran.
    pub analysis: Option<String>,
    /// Wall time \[s\].
    pub wall_seconds: f64,
}

impl SweepReport {
    /// A short text report.
    pub fn table(&self) -> String {
        let mut s = format!(
            "sweep: {} runs: {} finished now, {} already done, {} failed ({} specimens generated) in {:.1} s\n",
            self.total,
            self.finished.len(),
            self.skipped,
            self.failed.len(),
            self.specimens_generated,
            self.wall_seconds
        );
        for (name, e) in &self.failed {
            s.push_str(&format!("  failed {name}: {e}\n"));
        }
        if let Some(a) = &self.analysis {
            s.push_str(a);
        }
        s
    }
}

/// Runs the sweep `plan` on this machine.
pub fn run(plan: &SweepPlan) -> Result<SweepReport, String> {
    let start = Instant::now();
    let (manifest, _) = bind(plan)?;
    let keys = &plan.keys;
    let dir = &plan.out;
    // Attempts killed in flight left only partial folders: start them
    // afresh. Live ones (a Slurm task sharing the folder) are left alone.
    task::clear_all_stale(dir)?;
    for sub in [&dir.join(PARTIAL_DIR), &dir.join(SPECIMEN_DIR)] {
        std::fs::create_dir_all(sub).map_err(|e| format!("{}: {e}", sub.display()))?;
    }

    let pending: Vec<RunKey> = keys.iter().copied().filter(|k| !is_finished(dir, k)).collect();
    let mut report = SweepReport { total: keys.len(), skipped: keys.len() - pending.len(), ..Default::default() };

    let threads =
        if plan.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { plan.threads };
    // A one-off file specimen is read once; generated ones are made (in
    // parallel, one thread each) before the runs that need them.
    let runner = Runner::new(dir, manifest, plan.settings.clone(), plan.specimen_file.as_deref())?;
    let mut needed: Vec<u32> = pending.iter().map(|k| k.realization).collect();
    needed.sort_unstable();
    needed.dedup();
    let missing: Vec<u32> = needed.into_iter().filter(|&r| runner.needs_specimen(r)).collect();

    let bar = progress_bar(plan.progress, (missing.len() + pending.len()) as u64);
    let jobs = threads.min(pending.len().max(missing.len())).max(1);
    let pool = Rayon::new(jobs).map_err(|e| format!("cannot start {jobs} threads: {e}"))?;
    let generated = pool.install(|| {
        missing
            .par_iter()
            .with_max_len(1)
            .map(|&r| {
                let out = runner.generated_specimen(r).map(|s| s.is_some_and(|(_, now)| now));
                bar.inc(1);
                out
            })
            .collect::<Vec<_>>()
    });
    for result in generated {
        if result? {
            report.specimens_generated += 1;
        }
    }

    #[cfg(feature = "viz")]
    let streamed = Mutex::new(open_stream(plan, &pending)?);
    #[cfg(not(feature = "viz"))]
    let streamed = Mutex::new(None::<(String, task::Stream<'_>)>);
    // Threads left over when there are fewer runs than threads go to the
    // runs themselves; the results do not depend on it.
    let per_run = (threads / pending.len().max(1)).max(1);
    let failed = Mutex::new(Vec::new());
    let finished = Mutex::new(Vec::new());
    // Finished meanwhile by another process sharing the folder.
    let done_elsewhere = std::sync::atomic::AtomicUsize::new(0);
    pool.install(|| {
        pending.par_iter().with_max_len(1).for_each(|key| {
            let name = key.name();
            let stream = {
                let mut s = streamed.lock().expect("no panics while held");
                if s.as_ref().is_some_and(|(n, _)| *n == name) { s.take().map(|(_, st)| st) } else { None }
            };
            match runner.run(key, per_run, stream) {
                Ok(Outcome::Finished) => finished.lock().expect("no panics while held").push(name),
                Ok(Outcome::AlreadyDone) => {
                    done_elsewhere.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
                Err(e) => failed.lock().expect("no panics while held").push((name, e)),
            }
            bar.inc(1);
        })
    });
    bar.finish_and_clear();
    // Only when empty: nothing is in flight any more.
    let _ = std::fs::remove_dir(dir.join(PARTIAL_DIR));
    report.skipped += done_elsewhere.into_inner();
    report.finished = finished.into_inner().unwrap_or_default();
    report.finished.sort();
    report.failed = failed.into_inner().unwrap_or_default();
    report.failed.sort();
    if plan.analyze && report.skipped + report.finished.len() > 0 {
        let a = FolderPlan { dir: dir.clone(), plots: true, ..FolderPlan::default() };
        let (analysis, _) = folder::run(&a).map_err(|e| format!("analysis: {e}"))?;
        report.analysis = Some(folder::table(&analysis));
    }
    report.wall_seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

/// `shatter sweep --slurm`: binds the folder and writes its plan as a local
/// sweep would, runs nothing, and writes (and submits) the Slurm array.
pub fn run_slurm(plan: &SweepPlan, slurm: &SlurmArgs) -> Result<Submission, String> {
    let (_, tasks) = bind(plan)?;
    slurm::prepare(&plan.out, &tasks, slurm, plan.analyze)
}

/// Binds the folder to `plan`'s manifest and merges its runs into the
/// folder's plan; returns the manifest and the merged plan.
fn bind(plan: &SweepPlan) -> Result<(Manifest, Plan), String> {
    let dir = &plan.out;
    output::prepare_dir(dir).map_err(|e| e.to_string())?;
    plan::bind(dir, &plan.manifest)?;
    let specimen_file = match &plan.specimen_file {
        Some(p) => Some(std::path::absolute(p).map_err(|e| format!("{}: {e}", p.display()))?),
        None => None,
    };
    let fresh = Plan {
        format: plan::PLAN_FORMAT,
        tasks: plan.keys.clone(),
        specimen_file,
        preset: plan.settings.preset,
        pictures: plan.settings.pictures,
    };
    Ok((plan.manifest.clone(), fresh.merge_into(dir)?))
}

fn progress_bar(wanted: bool, total: u64) -> ProgressBar {
    let show = crate::progress::visible(wanted);
    let bar = if show { ProgressBar::new(total) } else { ProgressBar::hidden() };
    if let Ok(style) =
        ProgressStyle::with_template("{bar:30} {pos}/{len} specimens and runs [{elapsed_precise}, eta {eta}]")
    {
        bar.set_style(style);
    }
    bar
}

/// The recording of `--viz-run` (or of the first run to do) when a Rerun
/// option is given, opened before any run starts.
#[cfg(feature = "viz")]
fn open_stream<'a>(plan: &'a SweepPlan, pending: &[RunKey]) -> Result<Option<(String, task::Stream<'a>)>, String> {
    let (viz, viz_run) = &plan.viz;
    let Some((stream, guard)) = viz.open().map_err(|e| e.to_string())? else {
        return Ok(None);
    };
    let name = match viz_run {
        Some(n) if pending.iter().any(|k| k.name() == *n) => n.clone(),
        Some(n) => return Err(format!("--viz-run {n}: no such run left to do in this sweep")),
        None => match pending.first() {
            Some(k) => k.name(),
            None => return Ok(None),
        },
    };
    Ok(Some((name, (stream, guard, viz))))
}
