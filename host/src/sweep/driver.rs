//! The sweep's drivers: the local sweep and the Slurm submission as plain
//! functions over a [`SweepPlan`], which a [`SweepRequest`] (the plain
//! values that `shatter sweep`'s flags, `crate::cli::sweep`, and the Python
//! binding give) makes; and the subcommands on a sweep folder
//! ([`run_task`], [`status`], [`prepare_slurm`]).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use super::plan::{self, Manifest, Plan, RunKey, SpecimenSource};
use super::slurm::{self, SlurmArgs, Submission};
use super::task::{self, Outcome, RunSettings, Runner, TaskState, is_finished};
use super::{FAILED_DIR, PARTIAL_DIR, SPECIMEN_DIR};
use crate::analysis::folder::{self, FolderPlan};
use crate::impact::{DropSettings, output};
use crate::material::MaterialFile;
use crate::parallel::Rayon;
use crate::specimen::{SpecimenChoice, SpecimenParams};

/// A sweep as plain values, as asked for: the velocities, the
/// realizations, the specimen and the material, and how each run drops.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRequest {
    /// Impact speeds \[m/s\].
    pub velocities: Vec<f64>,
    /// Realizations per velocity (at least 1); realization r draws with
    /// seed `seed + r`.
    pub realizations: u32,
    /// Seed of realization 0.
    pub seed: u64,
    /// The sweep folder.
    pub out: PathBuf,
    /// The specimen of every realization: a file (each redraws its
    /// thresholds), a preset or a sphere of a diameter (generated per
    /// realization).
    pub choice: SpecimenChoice,
    /// The material of every run (`None`: the built-in one); the readings
    /// it names apply unless `drop` names them.
    pub material: Option<MaterialFile>,
    /// How each run is set up, stopped and recorded.
    pub drop: DropSettings,
    /// Worker threads for the whole sweep (0: one per core).
    pub threads: usize,
    /// Whether each run draws its pictures.
    pub pictures: bool,
    /// Whether the folder is analysed at the end.
    pub analyze: bool,
    /// A progress bar (shown on a terminal, never in CI).
    pub progress: bool,
    /// The Rerun options for one run, and that run's folder name (none:
    /// the first still to do).
    #[cfg(feature = "viz")]
    pub viz: (crate::impact::viz::VizArgs, Option<String>),
}

impl SweepRequest {
    /// The manifest the request binds the folder to: the specimens (a
    /// file by its content hash, else the recipe with the material's
    /// beams), the material and the physics of every run.
    pub fn manifest(&self) -> Result<Manifest, String> {
        let specimen = match &self.choice.specimen {
            Some(path) => {
                let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                SpecimenSource::File { content_hash: crate::files::fnv1a64(&bytes) }
            }
            None => {
                // Seed 0: each realization sets its own.
                let mut params = Box::new(SpecimenParams { seed: 0, ..self.choice.recipe() });
                if let Some(m) = &self.material {
                    m.apply_params(&mut params);
                }
                let flag = self.choice.diameter.map_or("--preset".to_string(), |d| format!("--diameter {}mm", d * 1e3));
                crate::limits::check_memory(params.sites() as u64, &flag)?;
                SpecimenSource::Generated { params }
            }
        };
        let c = self.drop.config(self.material.as_ref());
        let m = Manifest {
            material: self.material,
            format: plan::MANIFEST_FORMAT,
            specimen,
            first_seed: self.seed,
            gap_m: c.gap_m,
            stop: c.stop,
            dt_s: c.dt_s,
            energy_every: c.energy_every,
            readings: c.readings,
        };
        // The same checks as a single impact, before any time is spent.
        task::impact_config(&m, &self.settings(), self.choice.default_velocity(), PathBuf::new(), 1)
            .validate()
            .map_err(|e| e.to_string())?;
        Ok(m)
    }

    /// The plan of the request ([`run`] runs it, [`run_slurm`] submits it).
    pub fn plan(&self) -> Result<SweepPlan, String> {
        if self.realizations == 0 {
            return Err("--realizations must be at least 1".into());
        }
        if self.velocities.is_empty() {
            return Err("a sweep needs at least one velocity".into());
        }
        let keys = self
            .velocities
            .iter()
            .flat_map(|&v| (0..self.realizations).map(move |r| RunKey { velocity_m_s: v, realization: r }))
            .collect();
        Ok(SweepPlan {
            keys,
            manifest: self.manifest()?,
            out: self.out.clone(),
            specimen_file: self.choice.specimen.clone(),
            settings: self.settings(),
            threads: self.threads,
            analyze: self.analyze,
            progress: self.progress,
            #[cfg(feature = "viz")]
            viz: self.viz.clone(),
        })
    }

    /// The per-run settings that are not physics.
    fn settings(&self) -> RunSettings {
        RunSettings { preset: self.choice.preset(), pictures: self.pictures }
    }
}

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
    /// Specimens taken from the shared specimen cache (generated by an
    /// earlier sweep, impact or Python session).
    pub specimens_from_cache: usize,
    /// The analysis table, if the analysis ran.
    pub analysis: Option<String>,
    /// Wall time \[s\].
    pub wall_seconds: f64,
}

impl SweepReport {
    /// A short text report.
    pub fn table(&self) -> String {
        let mut s = format!(
            "sweep: {} runs: {} finished now, {} already done, {} failed ({} specimens generated, {} from the cache) in \
             {:.1} s\n",
            self.total,
            self.finished.len(),
            self.skipped,
            self.failed.len(),
            self.specimens_generated,
            self.specimens_from_cache,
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
                let out = runner.generated_specimen(r).map(|s| s.map(|(_, origin)| origin));
                bar.inc(1);
                out
            })
            .collect::<Vec<_>>()
    });
    for result in generated {
        match result? {
            Some(task::Origin::Generated) => report.specimens_generated += 1,
            Some(task::Origin::Cache) => report.specimens_from_cache += 1,
            Some(task::Origin::Folder) | None => {}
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

/// `shatter sweep run-task DIR --index I`: task `index` of the folder's
/// plan, by the same runner as the local sweep, on `threads` threads (0:
/// one per core); returns the line to print.
pub fn run_task(dir: &Path, index: usize, threads: usize) -> Result<String, String> {
    let start = Instant::now();
    let (runner, plan) = Runner::open(dir)?;
    let key = plan.task(index)?;
    let threads = if threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { threads };
    let name = key.name();
    match runner.run(&key, threads, None) {
        Ok(Outcome::Finished) => {
            Ok(format!("task {index}: {name} finished in {:.1} s\n", start.elapsed().as_secs_f64()))
        }
        Ok(Outcome::AlreadyDone) => Ok(format!("task {index}: {name} was already done\n")),
        Err(e) => Err(format!("task {index}: {name} failed: {e} (what it recorded is in {FAILED_DIR}/{name})")),
    }
}

/// `shatter sweep slurm DIR`: the Slurm array over the folder's tasks
/// still to do, written (and submitted, as `slurm` asks).
pub fn prepare_slurm(dir: &Path, slurm: &SlurmArgs, analyze: bool) -> Result<Submission, String> {
    let plan = Plan::load(dir)?;
    plan::load_manifest(dir)?;
    slurm::prepare(dir, &plan, slurm, analyze)
}

/// `shatter sweep status DIR`: how many tasks are done, running, failed
/// and to do, as a table or (`json`) one JSON object.
pub fn status(dir: &Path, json: bool) -> Result<String, String> {
    plan::load_manifest(dir)?;
    let plan = Plan::load(dir)?;
    let states: Vec<TaskState> = plan.tasks.iter().map(|k| TaskState::of(dir, k)).collect();
    let count = |label: &str| states.iter().filter(|s| s.label() == label).count();
    let (done, running, failed, todo) = (count("done"), count("running"), count("failed"), count("todo"));
    if json {
        let tasks: Vec<serde_json::Value> = plan
            .tasks
            .iter()
            .zip(&states)
            .enumerate()
            .map(|(i, (k, s))| serde_json::json!({"index": i, "name": k.name(), "state": s.label()}))
            .collect();
        let v = serde_json::json!({
            "total": plan.tasks.len(), "done": done, "running": running, "failed": failed, "todo": todo, "tasks": tasks
        });
        return Ok(format!("{v}\n"));
    }
    let mut s = format!(
        "{}: {} tasks: {done} done, {running} running, {failed} failed, {todo} to do\n",
        dir.display(),
        plan.tasks.len()
    );
    for (i, (k, st)) in plan.tasks.iter().zip(&states).enumerate() {
        match st {
            TaskState::Running(attempts) => {
                for a in attempts {
                    let job = a.slurm_job.as_ref().map_or_else(String::new, |j| format!(", Slurm job {j}"));
                    s.push_str(&format!("  running {i} {}: on {} (pid {}{job})\n", k.name(), a.host, a.pid));
                }
            }
            TaskState::Failed(e) => s.push_str(&format!("  failed  {i} {}: {e}\n", k.name())),
            _ => {}
        }
    }
    Ok(s)
}
