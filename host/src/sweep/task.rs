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
//!   touches every [`HEARTBEAT`]. The finished folder is renamed to
//!   `<name>/`; when two attempts finish, the second rename fails on the
//!   existing folder and the second attempt drops its copy (both hold the
//!   same bytes: a run is deterministic).
//! - An attempt is live while its process is (same host: `/proc/<pid>`,
//!   not a zombie, started at the recorded time), or, seen from another
//!   host, while its marker was touched within [`STALE_AFTER`]. A killed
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
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use shatter_kernel::{Executor, Serial};

use super::plan::{Manifest, Plan, RunKey, SpecimenSource};
use super::{FAILED_DIR, PARTIAL_DIR, SPECIMEN_DIR};
use crate::impact::finish_observed;
use crate::impact::observe::NoObserver;
use crate::impact::{ImpactConfig, ImpactRun, ImpactSpecimen, output};
use crate::parallel::Rayon;
use crate::specimen::{self, NoProgress, Preset, Specimen, SpecimenParams};

/// How often a run in flight touches its marker.
pub const HEARTBEAT: Duration = Duration::from_secs(10);
/// Seen from another host, an attempt whose marker was not touched for this
/// long is dead (six missed heartbeats; clocks of a cluster agree far
/// better than that).
pub const STALE_AFTER: Duration = Duration::from_secs(60);

/// Who runs an attempt at a run (the marker `.partial/<name>/<id>.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Host name of the machine it runs on.
    pub host: String,
    /// Process id there.
    pub pid: u32,
    /// The process's start time in clock ticks since boot (`/proc/<pid>/stat`
    /// field 22), so that a reused pid is not taken for the attempt.
    pub proc_start: Option<u64>,
    /// When it started, seconds since the Unix epoch \[s\].
    pub started_unix_s: u64,
    /// The Slurm job (`JOBID_INDEX` for an array task), if it is one.
    pub slurm_job: Option<String>,
}

impl Attempt {
    /// This process.
    pub fn current() -> Attempt {
        let slurm_job = match (std::env::var("SLURM_ARRAY_JOB_ID"), std::env::var("SLURM_ARRAY_TASK_ID")) {
            (Ok(j), Ok(i)) => Some(format!("{j}_{i}")),
            _ => std::env::var("SLURM_JOB_ID").ok(),
        };
        Attempt {
            host: hostname(),
            pid: std::process::id(),
            proc_start: proc_start(std::process::id()),
            started_unix_s: SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()),
            slurm_job,
        }
    }

    /// The name of its marker and folder.
    pub fn id(&self) -> String {
        format!("{}-{}", self.host, self.pid)
    }

    /// Whether the attempt whose marker is at `marker` is still running.
    pub fn is_live(marker: &Path) -> bool {
        let Some(a) = std::fs::read_to_string(marker).ok().and_then(|t| serde_json::from_str::<Attempt>(&t).ok())
        else {
            return false;
        };
        if a.host == hostname()
            && let Some(start) = proc_alive(a.pid)
        {
            return start.is_some() && (a.proc_start.is_none() || start == a.proc_start);
        }
        let touched = std::fs::metadata(marker).and_then(|m| m.modified());
        touched.is_ok_and(|t| t.elapsed().unwrap_or_default() < STALE_AFTER)
    }
}

/// This machine's host name (characters other than `[A-Za-z0-9._-]`
/// replaced, as it names files).
pub fn hostname() -> String {
    let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "localhost".into());
    let name: String = raw
        .trim()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') { c } else { '_' })
        .collect();
    if name.is_empty() { "localhost".into() } else { name }
}

/// `None` where `/proc` cannot tell (not Linux); else `Some(start)` with the
/// process's start time, `Some(None)` when it is gone or a zombie.
fn proc_alive(pid: u32) -> Option<Option<u64>> {
    if !Path::new("/proc/self/stat").exists() {
        return None;
    }
    Some(proc_stat(pid).and_then(|(state, start)| (!matches!(state, 'Z' | 'X')).then_some(start)))
}

fn proc_start(pid: u32) -> Option<u64> {
    proc_stat(pid).map(|(_, start)| start)
}

/// State and start time of a process from `/proc/<pid>/stat` (the fields
/// after the command name, which may itself hold spaces and parentheses).
fn proc_stat(pid: u32) -> Option<(char, u64)> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = &text[text.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    Some((fields.first()?.chars().next()?, fields.get(19)?.parse().ok()?))
}

/// Touches a marker every [`HEARTBEAT`] until dropped.
struct Heartbeat {
    stop: Option<mpsc::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Heartbeat {
    fn start(marker: PathBuf) -> Heartbeat {
        let (stop, rx) = mpsc::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("sweep-heartbeat".into())
            .spawn(move || {
                while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(HEARTBEAT) {
                    let _ = std::fs::File::options()
                        .write(true)
                        .open(&marker)
                        .and_then(|f| f.set_modified(SystemTime::now()));
                }
            })
            .ok();
        Heartbeat { stop: Some(stop), thread }
    }
}

impl Drop for Heartbeat {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Removes what dead attempts left in the run slot `slot`
/// (`.partial/<name>/`): their markers and folders, and files of an older
/// layout. Live attempts and dot files (a marker being written) are kept.
pub fn clear_stale(slot: &Path) {
    let Ok(entries) = std::fs::read_dir(slot) else { return };
    for e in entries.filter_map(|e| e.ok()) {
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        if path.is_dir() {
            if !Attempt::is_live(&path.with_extension("json")) {
                let _ = std::fs::remove_dir_all(&path);
            }
        } else if !(name.ends_with(".json") && Attempt::is_live(&path)) {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// Clears what dead attempts left in every run slot of `dir/.partial/`, and
/// the slots left empty (a local sweep does this at its start).
pub fn clear_all_stale(dir: &Path) -> Result<(), String> {
    let partial = dir.join(PARTIAL_DIR);
    let Ok(entries) = std::fs::read_dir(&partial) else { return Ok(()) };
    for e in entries.filter_map(|e| e.ok()) {
        let path = e.path();
        if path.is_dir() {
            clear_stale(&path);
            let _ = std::fs::remove_dir(&path);
        } else {
            std::fs::remove_file(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        }
    }
    Ok(())
}

/// The live attempts at run `name` of `dir`.
pub fn live_attempts(dir: &Path, name: &str) -> Vec<Attempt> {
    let slot = dir.join(PARTIAL_DIR).join(name);
    let Ok(entries) = std::fs::read_dir(slot) else { return Vec::new() };
    let mut live: Vec<Attempt> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json") && Attempt::is_live(p))
        .filter_map(|p| serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok())
        .collect();
    live.sort_by_key(|a: &Attempt| a.started_unix_s);
    live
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

    /// Realization `r`'s specimen of a generated sweep, read, or generated
    /// when it is not there yet (written to a name of this attempt, then
    /// renamed into place: see the module doc); `None` for a file-specimen
    /// sweep. The flag says whether it was generated now.
    pub fn generated_specimen(&self, r: u32) -> Result<Option<(Specimen, bool)>, String> {
        let SpecimenSource::Generated { params } = &self.manifest.specimen else {
            return Ok(None);
        };
        let path = specimen_path(&self.dir, r);
        if let Ok(s) = Specimen::load(&path) {
            return Ok(Some((s, false)));
        }
        let params = SpecimenParams { seed: self.manifest.seed(r), ..**params };
        let s = specimen::generate_with(&params, &Serial, &mut NoProgress)
            .map_err(|e| format!("specimen of realization {r}: {e}"))?;
        let folder = self.dir.join(SPECIMEN_DIR);
        std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
        // The attempt's id in the temporary name: tasks on other hosts may
        // share a process id.
        let tmp = folder.join(format!(".r{r:04}.{}.tmp", Attempt::current().id()));
        crate::files::write_via(&tmp, &path, &specimen::file::to_bytes(&s))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Some((s, true)))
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
        damping: m.damping,
        prefactor: m.prefactor,
        friction: m.friction,
        bond: m.bond,
        // The material's breaking rule, if its file names one.
        ..m.material.map_or_else(ImpactConfig::default, |f| ImpactConfig::default().with_readings(&f))
    }
}

/// Creates the run slot `slot`, clears what dead attempts left in it, and
/// writes the marker `marker`. Another attempt that ends removes the slot
/// when it is empty, perhaps between those steps, so they are tried again.
fn announce(slot: &Path, marker: &Path, bytes: &[u8]) -> Result<(), String> {
    let mut last = String::new();
    for _ in 0..10 {
        let written = std::fs::create_dir_all(slot).map_err(|e| format!("{}: {e}", slot.display())).and_then(|()| {
            clear_stale(slot);
            crate::files::write_atomic(marker, bytes).map_err(|e| format!("{}: {e}", marker.display()))
        });
        match written {
            Ok(()) => return Ok(()),
            Err(e) => last = e,
        }
    }
    Err(last)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn marker(dir: &Path, name: &str, a: &Attempt, age: Duration) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, serde_json::to_vec(a).unwrap()).unwrap();
        let f = std::fs::File::options().write(true).open(&path).unwrap();
        f.set_modified(SystemTime::now() - age).unwrap();
        path
    }

    #[test]
    fn an_attempt_lives_with_its_process_or_its_heartbeat() {
        let dir = std::env::temp_dir().join(format!("shatter-task-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let me = Attempt::current();
        assert!(me.proc_start.is_some(), "this process's start time is readable");
        let old = Duration::from_secs(600);
        // Same host: the process decides, whatever the marker's age.
        assert!(Attempt::is_live(&marker(&dir, "me.json", &me, old)));
        let dead = Attempt { pid: u32::MAX - 1, ..me.clone() };
        assert!(!Attempt::is_live(&marker(&dir, "dead.json", &dead, Duration::ZERO)));
        let reused = Attempt { proc_start: me.proc_start.map(|s| s + 1), ..me.clone() };
        assert!(!Attempt::is_live(&marker(&dir, "reused.json", &reused, Duration::ZERO)), "a reused pid is not live");
        // Another host: the heartbeat decides.
        let far = Attempt { host: "elsewhere".into(), ..me.clone() };
        assert!(Attempt::is_live(&marker(&dir, "fresh.json", &far, HEARTBEAT)));
        assert!(!Attempt::is_live(&marker(&dir, "stale.json", &far, STALE_AFTER + HEARTBEAT)));
        assert!(!Attempt::is_live(&dir.join("missing.json")));
        std::fs::write(dir.join("junk.json"), "{").unwrap();
        assert!(!Attempt::is_live(&dir.join("junk.json")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
