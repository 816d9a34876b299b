//! The arguments of `shatter sweep` (and of its subcommands `run-task`,
//! `status` and `slurm`): the sweep's flags make a [`SweepPlan`], which
//! [`super::driver`] runs; the subcommands run here.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::driver::SweepPlan;
use super::plan::{self, Manifest, Plan, RunKey, SpecimenSource};
use super::slurm::{self, SlurmArgs};
use super::task::{self, Outcome, RunSettings, Runner, TaskState};
use crate::impact::ImpactConfig;
use crate::impact::cli::RunArgs;
use crate::material::MaterialFile;
use crate::specimen::{SpecimenChoice, SpecimenParams};

pub use super::task::{is_finished, run_dir};

/// `shatter sweep`: every (velocity, realization) pair, in parallel (or,
/// with `--slurm`, as a Slurm job array).
#[derive(Clone, Debug, PartialEq, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// Run one task, show where a sweep stands, or write its Slurm array.
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// Impact speeds: `START:STOP:STEP` (STOP included) or a list, e.g.
    /// `100:150:5`, `100,120,140`, `100m/s:150m/s:10m/s`.
    #[arg(long, value_name = "SPEEDS", allow_hyphen_values = true, required = true)]
    pub velocities: Option<String>,
    /// Realizations per velocity; realization r has its own specimen and
    /// thresholds, drawn with seed `--seed + r`, the same at every velocity.
    #[arg(long, allow_hyphen_values = true, value_name = "N", default_value_t = 1)]
    pub realizations: u32,
    /// Seed of realization 0.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    pub seed: u64,
    /// The sweep folder: one subfolder per finished run, `sweep.json`,
    /// `plan.json`, the specimens, and the analysis.
    #[arg(long, value_name = "DIR", default_value = "sweep")]
    pub out: PathBuf,
    /// The specimen of every realization: a file (each redraws its
    /// thresholds with its seed), a preset or a sphere of a diameter
    /// (generated per realization).
    #[command(flatten)]
    pub choice: SpecimenChoice,
    /// A material file (from `shatter calibrate --fit`) for every run; the
    /// readings it names (breaking rule, contact law) apply unless a flag
    /// names them.
    #[arg(long, value_name = "FILE")]
    pub material: Option<PathBuf>,
    /// How each run is set up, stopped and recorded.
    #[command(flatten)]
    pub run: RunArgs,
    /// Worker threads for the whole sweep (0: one per core). Runs go in
    /// parallel, one thread each while there are more runs than threads.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub threads: usize,
    /// Draw each run's pictures (off by default: a sweep's many runs are
    /// read through `shatter analyze`).
    #[arg(long)]
    pub pictures: bool,
    /// Do not run `shatter analyze` on the folder at the end (with
    /// `--slurm`: write and submit no analysis job).
    #[arg(long)]
    pub no_analyze: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Run nothing here: bind the folder, write its plan and an sbatch
    /// script for a Slurm job array over the runs still to do (into
    /// `DIR/slurm/`), and with `--submit` submit it.
    #[arg(long)]
    pub slurm: bool,
    /// How the Slurm array is submitted (with `--slurm`).
    #[command(flatten)]
    pub slurm_args: SlurmArgs,
    /// The Rerun options (`--spawn`, `--connect`, `--save FILE.rrd`) for
    /// one run of the sweep, chosen by `--viz-run`.
    #[cfg(feature = "viz")]
    #[command(flatten)]
    pub viz: crate::impact::viz::VizArgs,
    /// With a Rerun option: the run to stream, by its folder name (e.g.
    /// `v0120.000-r0003`); default: the first run still to do.
    #[cfg(feature = "viz")]
    #[arg(long, value_name = "NAME")]
    pub viz_run: Option<String>,
}

/// The subcommands of `shatter sweep`, on a sweep folder made by `shatter
/// sweep` (or `shatter sweep --slurm`).
#[derive(Clone, Debug, PartialEq, clap::Subcommand)]
pub enum SweepAction {
    /// Run task I of the plan (one run) into the folder; safe to run at
    /// the same time as other tasks, on other machines, or twice.
    RunTask(RunTaskArgs),
    /// Show how many tasks are done, running, failed and still to do.
    Status(StatusArgs),
    /// Write (and with `--submit` submit) a Slurm job array over the tasks
    /// of the plan still to do.
    Slurm(SlurmDirArgs),
}

/// `shatter sweep run-task DIR --index I`.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct RunTaskArgs {
    /// The sweep folder.
    pub dir: PathBuf,
    /// The task's index in the plan (`plan.json`), from 0.
    #[arg(long, allow_hyphen_values = true, visible_alias = "task", value_name = "I")]
    pub index: usize,
    /// Threads for the run (0: one per core); the result does not depend
    /// on them.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub threads: usize,
}

/// `shatter sweep status DIR`.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct StatusArgs {
    /// The sweep folder.
    pub dir: PathBuf,
    /// One JSON object (counts and every task's state) instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// `shatter sweep slurm DIR`.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct SlurmDirArgs {
    /// The sweep folder.
    pub dir: PathBuf,
    /// How the array is submitted.
    #[command(flatten)]
    pub slurm: SlurmArgs,
    /// Write and submit no analysis job.
    #[arg(long)]
    pub no_analyze: bool,
}

impl SweepArgs {
    /// The manifest these arguments bind the folder to.
    pub fn manifest(&self) -> Result<Manifest, String> {
        let specimen = match &self.choice.specimen {
            Some(path) => {
                let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                SpecimenSource::File { content_hash: crate::files::fnv1a64(&bytes) }
            }
            None => SpecimenSource::Generated { params: Box::new(self.recipe()) },
        };
        let material = match &self.material {
            Some(p) => Some(MaterialFile::load(p)?),
            None => None,
        };
        let specimen = match (specimen, material) {
            (SpecimenSource::Generated { mut params }, Some(mat)) => {
                mat.apply_params(&mut params);
                SpecimenSource::Generated { params }
            }
            (s, _) => s,
        };
        // The contact readings: the flags', else the material file's, else
        // the defaults.
        let base = material.map_or_else(ImpactConfig::default, |f| ImpactConfig::default().with_readings(&f));
        let c = self.run.apply(base);
        let m = Manifest {
            material,
            format: plan::MANIFEST_FORMAT,
            specimen,
            first_seed: self.seed,
            gap_m: c.gap_m,
            stop: c.stop,
            dt_s: c.dt_s,
            energy_every: c.energy_every,
            damping: c.damping,
            prefactor: c.prefactor,
            friction: c.friction,
        };
        // The same checks as a single impact, before any time is spent.
        task::impact_config(&m, &self.settings(), self.choice.default_velocity(), PathBuf::new(), 1)
            .validate()
            .map_err(|e| e.to_string())?;
        Ok(m)
    }

    /// The plan these arguments ask for ([`super::run`] runs it,
    /// [`super::run_slurm`] submits it).
    pub fn plan(&self) -> Result<SweepPlan, String> {
        if !self.slurm && self.slurm_args != SlurmArgs::default() {
            return Err("--cpus-per-task, --time, --partition, --max-running and --submit go with --slurm".into());
        }
        Ok(SweepPlan {
            keys: self.keys()?,
            manifest: self.manifest()?,
            out: self.out.clone(),
            specimen_file: self.choice.specimen.clone(),
            settings: self.settings(),
            threads: self.threads,
            analyze: !self.no_analyze,
            progress: !self.quiet,
            #[cfg(feature = "viz")]
            viz: (self.viz.clone(), self.viz_run.clone()),
        })
    }

    /// The generation recipe (seed 0: each realization sets its own).
    fn recipe(&self) -> SpecimenParams {
        SpecimenParams { seed: 0, ..self.choice.recipe() }
    }

    /// The per-run settings that are not physics.
    fn settings(&self) -> RunSettings {
        RunSettings { preset: self.choice.preset(), pictures: self.pictures }
    }

    /// The grid these arguments ask for, velocity-major.
    fn keys(&self) -> Result<Vec<RunKey>, String> {
        let velocities = plan::parse_velocities(self.velocities.as_deref().unwrap_or_default())?;
        if self.realizations == 0 {
            return Err("--realizations must be at least 1".into());
        }
        Ok(velocities
            .iter()
            .flat_map(|&v| (0..self.realizations).map(move |r| RunKey { velocity_m_s: v, realization: r }))
            .collect())
    }
}

/// Runs a subcommand of `shatter sweep`; returns what to print.
pub fn act(action: &SweepAction) -> Result<String, String> {
    match action {
        SweepAction::RunTask(a) => run_task(a),
        SweepAction::Status(a) => status(&a.dir, a.json),
        SweepAction::Slurm(a) => {
            let plan = Plan::load(&a.dir)?;
            plan::load_manifest(&a.dir)?;
            slurm::prepare(&a.dir, &plan, &a.slurm, !a.no_analyze).map(|s| s.table())
        }
    }
}

/// `shatter sweep run-task`: the same runner as the local sweep, on one
/// task.
fn run_task(a: &RunTaskArgs) -> Result<String, String> {
    let start = Instant::now();
    let (runner, plan) = Runner::open(&a.dir)?;
    let key = plan.task(a.index)?;
    let threads = if a.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { a.threads };
    let name = key.name();
    match runner.run(&key, threads, None) {
        Ok(Outcome::Finished) => {
            Ok(format!("task {}: {name} finished in {:.1} s\n", a.index, start.elapsed().as_secs_f64()))
        }
        Ok(Outcome::AlreadyDone) => Ok(format!("task {}: {name} was already done\n", a.index)),
        Err(e) => {
            Err(format!("task {}: {name} failed: {e} (what it recorded is in {}/{name})", a.index, super::FAILED_DIR))
        }
    }
}

/// `shatter sweep status`.
fn status(dir: &Path, json: bool) -> Result<String, String> {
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
