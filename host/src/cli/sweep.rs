//! `shatter sweep` and its subcommands `run-task`, `status` and `slurm`:
//! the sweep's flags make a [`SweepRequest`], whose plan the sweep's
//! drivers ([`crate::sweep::driver`]) run; each subcommand calls its
//! driver on the folder.

use std::path::PathBuf;

use super::impact::RunArgs;
use crate::material::MaterialFile;
use crate::specimen::SpecimenChoice;
use crate::sweep::driver::{self, SweepPlan, SweepRequest};
use crate::sweep::plan;
use crate::sweep::slurm::SlurmArgs;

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
    /// The request these flags make (the `--material` file read, the
    /// velocities parsed).
    pub fn request(&self) -> Result<SweepRequest, String> {
        let velocities = plan::parse_velocities(self.velocities.as_deref().unwrap_or_default())?;
        let material = self.material.as_deref().map(MaterialFile::load).transpose()?;
        Ok(SweepRequest {
            velocities,
            realizations: self.realizations,
            seed: self.seed,
            out: self.out.clone(),
            choice: self.choice.clone(),
            material,
            drop: self.run.settings(),
            threads: crate::parallel::capped_threads(self.threads, "--threads"),
            pictures: self.pictures,
            analyze: !self.no_analyze,
            progress: !self.quiet,
            #[cfg(feature = "viz")]
            viz: (self.viz.clone(), self.viz_run.clone()),
        })
    }

    /// The plan these flags ask for ([`driver::run`] runs it,
    /// [`driver::run_slurm`] submits it).
    pub fn plan(&self) -> Result<SweepPlan, String> {
        if !self.slurm && self.slurm_args != SlurmArgs::default() {
            return Err("--cpus-per-task, --time, --partition, --max-running and --submit go with --slurm".into());
        }
        self.request()?.plan()
    }
}

/// Runs a subcommand of `shatter sweep`; returns what to print.
pub fn act(action: &SweepAction) -> Result<String, String> {
    match action {
        SweepAction::RunTask(a) => {
            driver::run_task(&a.dir, a.index, crate::parallel::capped_threads(a.threads, "--threads"))
        }
        SweepAction::Status(a) => driver::status(&a.dir, a.json),
        SweepAction::Slurm(a) => driver::prepare_slurm(&a.dir, &a.slurm, !a.no_analyze).map(|s| s.table()),
    }
}
