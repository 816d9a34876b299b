//! One task of a sweep (one (velocity, realization) run) run by itself into
//! the sweep folder. The local sweep and `shatter sweep run-task` (a Slurm
//! array's tasks) both run every run through [`Runner::run`], so the two
//! paths run the same code and write the same bytes.
//!
//! # Many processes, one folder
//! Any number of tasks may run at once, on machines sharing the folder, and
//! the same task may run twice (a requeue, a resubmission while a task
//! still runs): nothing is locked, and nothing needs to be.
//! - An attempt writes into its own folder, `.partial/<name>/<host>-<pid>/`,
//!   announced beforehand by a marker `.partial/<name>/<host>-<pid>.json`
//!   ([`Attempt`]: host, pid, start, Slurm job) that a heartbeat thread
//!   touches every [`HEARTBEAT`](super::attempt::HEARTBEAT). The finished folder is renamed to
//!   `<name>/`; when two attempts finish, the second rename fails on the
//!   existing folder and the second attempt drops its copy (both hold the
//!   same bytes: a run is deterministic).
//! - An attempt is live while its process is (same host: `/proc/<pid>`,
//!   not a zombie, started at the recorded time), or, seen from another
//!   host, while its marker was touched within
//!   [`STALE_AFTER`](super::attempt::STALE_AFTER) ([`super::attempt`]). A killed
//!   attempt is cleared by the next attempt at the same run, or by the next
//!   local sweep; a live one is never touched.
//! - The specimen of a realization is generated into a temporary file named
//!   after the attempt and renamed into `specimens/` (write-then-rename,
//!   not a lock file): two tasks that need a missing specimen at once both
//!   generate it, with the same seed and so the same bytes, and either
//!   rename leaves a complete file. A lock would save that duplicate work
//!   (seconds to minutes, only for tasks of one realization starting
//!   together) but would need a stale-lock rule for a task killed while
//!   holding it; the rename needs none.

use std::path::{Path, PathBuf};

use shatter_kernel::{Executor, Serial};

// `clear_all_stale` is the sweep driver's way in to the attempts' rules.
pub use super::attempt::clear_all_stale;
use super::attempt::{Attempt, Heartbeat, announce, live_attempts};
use super::plan::{Manifest, Plan, RunKey, SpecimenSource};
use super::{FAILED_DIR, PARTIAL_DIR, SPECIMEN_DIR};
use crate::impact::finish_observed;
use crate::impact::observe::NoObserver;
use crate::impact::{ImpactConfig, ImpactRun, ImpactSpecimen, output};
use crate::parallel::Rayon;
use crate::specimen::{self, NoProgress, Preset, Specimen, SpecimenParams, cache};

/// Where a generated sweep's specimen came from ([`Runner::generated_specimen`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// The sweep's own `specimens/` folder.
    Folder,
    /// The shared specimen cache (then copied into the folder).
    Cache,
    /// Generated now (into the cache, when there is one, and the folder).
    Generated,
}

/// The folder of finished run `key`.
pub fn run_dir(dir: &Path, key: &RunKey) -> PathBuf {
    dir.join(key.name())
}

/// Whether run `key` has finished: its folder holds a summary (the last
/// file a run writes, and the folder appears only by a rename once the run
/// is complete).
pub fn is_finished(dir: &Path, key: &RunKey) -> bool {
    run_dir(dir, key).join("summary.json").is_file()
}

/// The specimen file of realization `r`.
pub fn specimen_path(dir: &Path, r: u32) -> PathBuf {
    dir.join(SPECIMEN_DIR).join(format!("r{r:04}.{}", specimen::file::EXTENSION))
}

/// How a task ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// This attempt ran it and renamed it into place.
    Finished,
    /// It was finished already (before this attempt, or by another attempt
    /// that renamed its folder first).
    AlreadyDone,
}

/// The per-run settings that are not physics (not in the manifest).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSettings {
    /// The preset each run's summary names.
    pub preset: Option<Preset>,
    /// Whether each run draws its pictures.
    pub pictures: bool,
}

/// Runs the tasks of one sweep folder.
pub struct Runner {
    dir: PathBuf,
    manifest: Manifest,
    settings: RunSettings,
    /// The specimen of a [`SpecimenSource::File`] sweep, read once.
    file_specimen: Option<Specimen>,
}

impl Runner {
    /// A runner for `dir`, bound to `manifest`; `specimen_file` is read
    /// (and checked against the manifest) for a file-specimen sweep.
    pub fn new(
        dir: &Path,
        manifest: Manifest,
        settings: RunSettings,
        specimen_file: Option<&Path>,
    ) -> Result<Runner, String> {
        let file_specimen = match (&manifest.specimen, specimen_file) {
            (SpecimenSource::File { content_hash }, Some(path)) => {
                let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                if crate::files::fnv1a64(&bytes) != *content_hash {
                    return Err(format!("{}: not the specimen this sweep was started with (changed?)", path.display()));
                }
                Some(Specimen::load(path).map_err(|e| e.to_string())?)
            }
            (SpecimenSource::File { .. }, None) => return Err("this sweep's specimen file is not in its plan".into()),
            (SpecimenSource::Generated { .. }, _) => None,
        };
        Ok(Runner { dir: dir.to_path_buf(), manifest, settings, file_specimen })
    }

    /// The runner of the sweep folder `dir` from its `sweep.json` and
    /// `plan.json`, and the plan.
    pub fn open(dir: &Path) -> Result<(Runner, Plan), String> {
        let manifest = super::plan::load_manifest(dir)?;
        let plan = Plan::load(dir)?;
        let settings = RunSettings { preset: plan.preset, pictures: plan.pictures };
        let runner = Runner::new(dir, manifest, settings, plan.specimen_file.as_deref())?;
        Ok((runner, plan))
    }

    /// Whether realization `r`'s specimen must still be generated.
    pub fn needs_specimen(&self, r: u32) -> bool {
        matches!(self.manifest.specimen, SpecimenSource::Generated { .. })
            && Specimen::load(&specimen_path(&self.dir, r)).is_err()
    }

    /// Realization `r`'s specimen of a generated sweep, read, or, when it
    /// is not there yet, taken from the shared specimen cache (that of
    /// `shatter impact` and the Python package, [`cache::default_dir`];
    /// generated into it when missing) and written to a name of this
    /// attempt, then renamed into place (see the module doc); `None` for a
    /// file-specimen sweep, with where it came from.
    pub fn generated_specimen(&self, r: u32) -> Result<Option<(Specimen, Origin)>, String> {
        let SpecimenSource::Generated { params } = &self.manifest.specimen else {
            return Ok(None);
        };
        let path = specimen_path(&self.dir, r);
        if let Ok(s) = Specimen::load(&path) {
            return Ok(Some((s, Origin::Folder)));
        }
        let params = SpecimenParams { seed: self.manifest.seed(r), ..**params };
        let cache_dir = cache::default_dir();
        let cached = cache_dir.as_deref().is_some_and(|d| cache::path_for(&params, d).is_file());
        let s = match &cache_dir {
            Some(dir) => cache::load_or_generate_with(&params, dir, &Serial),
            None => specimen::generate_with(&params, &Serial, &mut NoProgress),
        }
        .map_err(|e| format!("specimen of realization {r}: {e}"))?;
        let folder = self.dir.join(SPECIMEN_DIR);
        std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
        // The attempt's id in the temporary name: tasks on other hosts may
        // share a process id.
        let tmp = folder.join(format!(".r{r:04}.{}.tmp", Attempt::current().id()));
        crate::files::write_via(&tmp, &path, &specimen::file::to_bytes(&s))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Some((s, if cached { Origin::Cache } else { Origin::Generated })))
    }

    /// Runs `key` on `threads` threads (the result does not depend on
    /// them) into `.partial/<name>/<attempt>/` and renames it to `<name>/`
    /// when every file is written. A run that fails is moved to
    /// `.failed/<name>/` and the error returned. `stream`: the Rerun
    /// recording to stream the run into, if any.
    pub fn run(&self, key: &RunKey, threads: usize, stream: Option<Stream<'_>>) -> Result<Outcome, String> {
        if is_finished(&self.dir, key) {
            return Ok(Outcome::AlreadyDone);
        }
        let name = key.name();
        let slot = self.dir.join(PARTIAL_DIR).join(&name);
        let attempt = Attempt::current();
        let marker = slot.join(format!("{}.json", attempt.id()));
        let work = slot.join(attempt.id());
        // The marker goes first: a folder without a live marker is a dead
        // attempt's, and another process may clear it. It goes before the
        // specimen too, so that a task generating one (minutes at the
        // paper's size) shows as running and is not submitted again.
        let mut bytes = serde_json::to_vec_pretty(&attempt).map_err(|e| e.to_string())?;
        bytes.push(b'\n');
        announce(&slot, &marker, &bytes)?;
        let heartbeat = Heartbeat::start(marker.clone());
        let result = self.specimen(key).and_then(|specimen| {
            let _ = std::fs::remove_dir_all(&work);
            output::prepare_dir(&work).map_err(|e| e.to_string())?;
            let config = self.config(key.velocity_m_s, work.clone(), threads);
            if threads > 1 {
                let exec = Rayon::new(threads).map_err(|e| format!("cannot start {threads} threads: {e}"))?;
                impact(config, &specimen, &exec, stream)
            } else {
                impact(config, &specimen, &Serial, stream)
            }
        });
        drop(heartbeat);
        let outcome = match result {
            Ok(()) => {
                let target = run_dir(&self.dir, key);
                // A run folder without its summary (left by an older version,
                // or by hand) is no finished run: it is cleared and replaced,
                // when it holds only a run's files.
                if output::folder_state(&target).is_ok_and(|s| s == output::FolderState::Failed) {
                    let _ = std::fs::remove_dir_all(&target);
                }
                match std::fs::rename(&work, &target) {
                    Ok(()) => Ok(Outcome::Finished),
                    Err(_) if is_finished(&self.dir, key) => {
                        let _ = std::fs::remove_dir_all(&work);
                        Ok(Outcome::AlreadyDone)
                    }
                    Err(e) => Err(format!("{}: {e}", target.display())),
                }
            }
            Err(e) if !work.is_dir() => Err(e),
            Err(e) => {
                // What a failed run recorded goes to `.failed/<name>/`
                // (replaced when it fails again); the run itself stays to do.
                let failed = self.dir.join(FAILED_DIR).join(&name);
                let _ = std::fs::remove_dir_all(&failed);
                let _ = std::fs::create_dir_all(self.dir.join(FAILED_DIR));
                if std::fs::rename(&work, &failed).is_err() {
                    let _ = std::fs::remove_dir_all(&work);
                }
                Err(e)
            }
        };
        let _ = std::fs::remove_file(&marker);
        // Only when empty: another attempt may be in flight.
        let _ = std::fs::remove_dir(&slot);
        let _ = std::fs::remove_dir(self.dir.join(PARTIAL_DIR));
        outcome
    }

    /// The specimen of `key`'s realization, with its thresholds.
    fn specimen(&self, key: &RunKey) -> Result<ImpactSpecimen, String> {
        match (&self.file_specimen, self.generated_specimen(key.realization)?) {
            (_, Some((s, _))) => Ok(ImpactSpecimen::from_specimen(&s)),
            (Some(s), None) => {
                let mut s = s.clone();
                let t = s.params.thresholds;
                let seed = self.manifest.seed(key.realization);
                s.redraw_thresholds(seed, t);
                let mut imp = ImpactSpecimen::from_specimen(&s);
                if let Some(m) = &self.manifest.material {
                    m.apply_specimen(&mut imp, seed);
                }
                Ok(imp)
            }
            (None, None) => Err("this sweep's specimen file was not read".into()),
        }
    }

    fn config(&self, velocity: f64, out_dir: PathBuf, threads: usize) -> ImpactConfig {
        impact_config(&self.manifest, &self.settings, velocity, out_dir, threads)
    }
}

/// The impact of one run at `velocity` \[m/s\] into `out_dir` on `threads`
/// threads.
pub(crate) fn impact_config(
    m: &Manifest,
    settings: &RunSettings,
    velocity: f64,
    out_dir: PathBuf,
    threads: usize,
) -> ImpactConfig {
    ImpactConfig {
        velocity_m_s: velocity,
        gap_m: m.gap_m,
        stop: m.stop,
        dt_s: m.dt_s,
        energy_every: m.energy_every,
        checkpoint_every: None,
        threads,
        pictures: settings.pictures,
        progress: false,
        out_dir,
        preset: settings.preset,
        readings: m.readings,
        ..ImpactConfig::default()
    }
}

/// An open Rerun recording for one run, and the options it was opened with.
#[cfg(feature = "viz")]
pub type Stream<'a> =
    (shatter_viz::rerun::RecordingStream, shatter_viz::rerun::clap::ServeGuard, &'a crate::impact::viz::VizArgs);
/// An open Rerun recording for one run (none without the feature `viz`).
#[cfg(not(feature = "viz"))]
pub type Stream<'a> = std::marker::PhantomData<&'a ()>;

fn impact<E: Executor + Sync>(
    config: ImpactConfig,
    s: &ImpactSpecimen,
    exec: &E,
    stream: Option<Stream<'_>>,
) -> Result<(), String> {
    let mut run = ImpactRun::new(config, s, exec).map_err(|e| e.to_string())?;
    #[cfg(feature = "viz")]
    if let Some((stream, guard, viz)) = stream {
        let mut observer =
            crate::impact::viz::RerunObserver::new((stream, guard), viz, &run).map_err(|e| e.to_string())?;
        finish_observed(&mut run, exec, &mut observer).map_err(|e| e.to_string())?;
        return observer.into_result().map_err(|e| e.to_string());
    }
    let _ = stream;
    finish_observed(&mut run, exec, &mut NoObserver).map(|_| ()).map_err(|e| e.to_string())
}

/// Where a task of a sweep stands.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskState {
    /// Its folder is in place.
    Done,
    /// Not done; attempts at it are live.
    Running(Vec<Attempt>),
    /// Not done and not running; its last attempt failed with this error.
    Failed(String),
    /// Not done, not running, not failed (never started, or killed).
    ToDo,
}

impl TaskState {
    /// Task `key` of the sweep in `dir`.
    pub fn of(dir: &Path, key: &RunKey) -> TaskState {
        if is_finished(dir, key) {
            return TaskState::Done;
        }
        let live = live_attempts(dir, &key.name());
        if !live.is_empty() {
            return TaskState::Running(live);
        }
        let failed = dir.join(FAILED_DIR).join(key.name());
        if failed.is_dir() {
            let error = std::fs::read_to_string(failed.join(output::FAILURE_FILE))
                .ok()
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                .and_then(|v| v["error"].as_str().map(str::to_owned))
                .unwrap_or_else(|| "no failure.json".into());
            return TaskState::Failed(error);
        }
        TaskState::ToDo
    }

    /// Its one-word label.
    pub fn label(&self) -> &'static str {
        match self {
            TaskState::Done => "done",
            TaskState::Running(_) => "running",
            TaskState::Failed(_) => "failed",
            TaskState::ToDo => "todo",
        }
    }
}
