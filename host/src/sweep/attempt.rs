//! The liveness of the attempts at a sweep's runs: who runs an attempt (the
//! marker `.partial/<name>/<host>-<pid>.json`, [`Attempt`]), the heartbeat
//! that touches it every [`HEARTBEAT`], and the rule by which an attempt is
//! live (same host: its process in `/proc`; another host: a marker touched
//! within [`STALE_AFTER`]) and what dead ones left is cleared. Why nothing
//! is locked: [`super::task`].

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use super::PARTIAL_DIR;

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
pub(super) struct Heartbeat {
    stop: Option<mpsc::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Heartbeat {
    pub(super) fn start(marker: PathBuf) -> Heartbeat {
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

/// Creates the run slot `slot`, clears what dead attempts left in it, and
/// writes the marker `marker`. Another attempt that ends removes the slot
/// when it is empty, perhaps between those steps, so they are tried again.
pub(super) fn announce(slot: &Path, marker: &Path, bytes: &[u8]) -> Result<(), String> {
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
