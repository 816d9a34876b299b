//! The files of a finished impact: `summary.json`, `fragments.csv`,
//! `broken_beams.csv`, `energy.csv` (and `realization.json`, the run as
//! `shatter analyze` reads it). Each is written to a temporary file beside
//! its place and renamed, so a crash never leaves half a file; and the
//! folder itself is written as `.NAME.partial` beside its place and renamed
//! into place when the run is complete ([`claim`], [`commit`],
//! [`abandon`]), so a finished folder is never overwritten without
//! `--overwrite` nor mixed with the files of a failed rerun.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use shatter_kernel::EnergyLedger;

use super::ImpactError;
use super::record::{ImpactRun, StopReason};
use super::termination::StopRule;
use crate::analysis::damage::DamageProfile;
use crate::analysis::moments::mass_moments;
use crate::analysis::{self, Fragmentation};
use crate::specimen::Preset;

/// A finished impact: the fragments and the summary.
pub struct ImpactOutcome {
    /// The summary (`summary.json`).
    pub summary: ImpactSummary,
    /// The fragments and each particle's fragment.
    pub fragmentation: Fragmentation,
}

impl ImpactOutcome {
    /// The finished `run` as the analysis takes it.
    pub fn realization(&self, run: &ImpactRun) -> analysis::Realization {
        analysis::Realization {
            velocity_m_s: run.config.velocity_m_s,
            seed: Some(run.specimen.seed),
            particles: run.sim.state.particles.len() as u64,
            total_mass_kg: run.specimen.mass_kg,
            specimen_diameter_m: run.specimen.diameter_m(),
            specimen_centre_m: run.specimen.centre_m,
            fragments: self.fragmentation.fragments.clone(),
            broken_beams: run.broken_beams(),
        }
    }
}

/// The final energy balance \[J\]: every energy term of the kernel's
/// ledger as `NAME_j` ([`EnergyLedger::TERMS`], so no term is left out),
/// `total_j` (kinetic + stored + dissipated + released - boundary work) and
/// `initial_kinetic_j`, the impact's kinetic energy 1/2 M v^2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct EnergySummary(pub BTreeMap<String, f64>);

impl EnergySummary {
    /// The terms of `e`; `initial` the impact's kinetic energy \[J\].
    pub fn of(e: &EnergyLedger, initial: f64) -> Self {
        let mut m: BTreeMap<String, f64> = energy_terms(e).map(|(name, v)| (format!("{name}_j"), v)).collect();
        m.insert("total_j".into(), e.total());
        m.insert("initial_kinetic_j".into(), initial);
        Self(m)
    }

    /// The term `key` (e.g. `"total_j"`) \[J\].
    pub fn get(&self, key: &str) -> Option<f64> {
        self.0.get(key).copied()
    }
}

/// The ledger's energy terms (not its powers) by name \[J\].
pub fn energy_terms(e: &EnergyLedger) -> impl Iterator<Item = (&'static str, f64)> {
    EnergyLedger::TERMS.into_iter().zip(e.values()).filter(|(t, _)| t.is_energy()).map(|(t, v)| (t.name, v))
}

/// `summary.json`: the result of one impact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactSummary {
    /// Impact speed \[m/s\].
    pub velocity_m_s: f64,
    /// Seed of the specimen's thresholds.
    pub seed: u64,
    /// Particles.
    pub particles: u64,
    /// Beams at the start.
    pub beams: u64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time \[s\].
    pub simulated_time_s: f64,
    /// Time step \[s\].
    pub dt_s: f64,
    /// The stopping rule the run had (`settled`, `quiet`, `max_time`).
    pub stop_rule: StopRule,
    /// Why the run stopped (`settled`, `quiet`, `max_time`; `null` if
    /// unfinished).
    pub stop_reason: Option<StopReason>,
    /// When the fragment outcome last changed \[s\] (the settled rule's
    /// clock started there; `null` under the other rules or before the
    /// release).
    pub settled_since_s: Option<f64>,
    /// Beams broken after the outcome settled (0 unless the settled rule
    /// stopped the run).
    pub breaks_after_settled: u64,
    /// Broken beams.
    pub broken_beams: u64,
    /// Fragments (connected components over intact beams).
    pub fragments: u64,
    /// Largest fragment mass over the specimen mass \[-\].
    pub largest_fragment_mass_fraction: f64,
    /// Second largest fragment mass over the specimen mass \[-\].
    pub second_largest_fragment_mass_fraction: f64,
    /// M2/M1 of the mass fractions, the largest fragment excluded \[-\].
    pub mean_fragment_mass_m2_m1: f64,
    /// From the first plate contact to the first moment without one \[s\]
    /// (`null` if the specimen has not left the plate).
    pub contact_time_s: Option<f64>,
    /// First plate contact \[s\].
    pub contact_start_s: Option<f64>,
    /// Every particle had left the plate \[s\].
    pub contact_end_s: Option<f64>,
    /// The specimen was released: the plate force fell below 1 % of its
    /// peak, or no particle touched the plate \[s\].
    pub released_s: Option<f64>,
    /// Peak plate force \[N\].
    pub peak_plate_force_n: f64,
    /// Last beam break \[s\].
    pub last_break_s: Option<f64>,
    /// Specimen mass \[kg\].
    pub total_mass_kg: f64,
    /// Diameter of the sphere of the specimen's volume \[m\].
    pub specimen_diameter_m: f64,
    /// Specimen centre at the start \[m\].
    pub specimen_centre_m: [f64; 3],
    /// Final energy balance.
    pub energy: EnergySummary,
    /// Where the damage is: the first breaks and the beams kept per fifth
    /// of the height.
    #[serde(default)]
    pub damage: DamageProfile,
    /// Break events lost by the kernel's buffer (always 0).
    pub events_lost: u64,
    /// Worker threads.
    pub threads: u64,
    /// Wall time of the run over all processes, the specimen excluded \[s\].
    pub wall_seconds: f64,
    /// The built-in specimen used, if any.
    pub preset: Option<Preset>,
    /// The break forensics per fifth of the height (`--stress-at` runs
    /// only; [`super::forensics`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forensics: Option<super::forensics::Forensics>,
}

impl ImpactSummary {
    /// The summary of `run` with fragments `f`.
    pub fn of(run: &ImpactRun, f: &Fragmentation, stop_reason: Option<StopReason>) -> Self {
        let masses: Vec<f64> = f.fragments.iter().map(|x| x.mass_kg).collect();
        let m = mass_moments(&masses, run.specimen.mass_kg);
        let t = &run.termination;
        let s = &run.sim.state;
        let v = run.config.velocity_m_s;
        Self {
            velocity_m_s: v,
            seed: run.specimen.seed,
            particles: s.particles.len() as u64,
            beams: s.beams.len() as u64,
            steps: s.clock.step,
            simulated_time_s: s.clock.time,
            dt_s: run.dt_s(),
            stop_rule: run.config.stop.rule,
            stop_reason,
            settled_since_s: t.settled_since_s,
            breaks_after_settled: t.breaks_after_settled(stop_reason),
            broken_beams: s.beams.broken_count() as u64,
            fragments: m.fragments,
            largest_fragment_mass_fraction: m.largest_mass_fraction,
            second_largest_fragment_mass_fraction: m.second_largest_mass_fraction,
            mean_fragment_mass_m2_m1: m.mean_fragment_mass_m2_m1,
            contact_time_s: t.contact_time_s(),
            contact_start_s: t.contact_start_s,
            contact_end_s: t.contact_end_s,
            released_s: t.released_s,
            peak_plate_force_n: t.peak_force_n,
            last_break_s: t.last_break_s,
            total_mass_kg: run.specimen.mass_kg,
            specimen_diameter_m: run.specimen.diameter_m(),
            specimen_centre_m: run.specimen.centre_m,
            energy: EnergySummary::of(&s.energy, 0.5 * run.specimen.mass_kg * v * v),
            damage: run.damage_profile(),
            events_lost: run.events_lost,
            threads: run.config.threads as u64,
            wall_seconds: run.wall_seconds(),
            preset: run.config.preset,
            forensics: run.instruments.as_ref().map(|i| i.summary()),
        }
    }

    /// A short table of the result, for the terminal.
    pub fn table(&self) -> String {
        let opt_us = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{:.1} us", t * 1e6));
        let rows = [
            ("velocity", format!("{} m/s", self.velocity_m_s)),
            (
                "specimen",
                format!("{:.1} mm, {} particles, {} beams", self.specimen_diameter_m * 1e3, self.particles, self.beams),
            ),
            ("seed", self.seed.to_string()),
            (
                "simulated",
                format!(
                    "{:.1} us in {} steps ({})",
                    self.simulated_time_s * 1e6,
                    self.steps,
                    self.stop_reason.map_or("unfinished", |r| r.name())
                ),
            ),
            ("contact time", opt_us(self.contact_time_s)),
            (
                "broken beams",
                format!("{} ({:.1} %)", self.broken_beams, 100.0 * self.broken_beams as f64 / self.beams.max(1) as f64),
            ),
            ("fragments", self.fragments.to_string()),
            ("largest fragment", format!("{:.4} of the mass", self.largest_fragment_mass_fraction)),
            ("second largest", format!("{:.4} of the mass", self.second_largest_fragment_mass_fraction)),
            ("M2/M1", format!("{:.3e}", self.mean_fragment_mass_m2_m1)),
            ("wall time", format!("{:.1} s", self.wall_seconds)),
        ];
        let mut s = String::new();
        for (k, v) in rows {
            let _ = writeln!(s, "{k:<18} {v}");
        }
        s
    }
}

/// Creates `dir` and checks that a file can be written there, before a run
/// spends any time.
pub fn prepare_dir(dir: &Path) -> Result<(), ImpactError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        ImpactError::io(dir, std::io::Error::new(e.kind(), format!("cannot create the output folder: {e}")))
    })?;
    let probe = dir.join(format!(".write-test{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| {
        ImpactError::io(dir, std::io::Error::new(e.kind(), format!("output folder is not writable: {e}")))
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// The file whose presence makes a folder a finished run (written last).
pub const SUMMARY_FILE: &str = "summary.json";

/// The folder a run into `out` writes while it runs, `.NAME.partial`
/// beside `out` (same file system, so the rename into place is atomic):
/// `out` itself appears only when the run is complete ([`commit`]).
pub fn staging_dir(out: &Path) -> Result<PathBuf, ImpactError> {
    let abs = std::path::absolute(out).map_err(|e| ImpactError::io(out, e))?;
    let name = abs.file_name().map(|n| n.to_string_lossy().into_owned());
    match (name, abs.parent()) {
        (Some(name), Some(parent)) if name != ".." => Ok(parent.join(format!(".{name}.partial"))),
        _ => {
            Err(ImpactError::Config(format!("--out {}: name a folder to create, not `.`, `..` or `/`", out.display())))
        }
    }
}

/// What an output folder holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FolderState {
    /// Nothing there.
    Absent,
    /// An empty folder.
    Empty,
    /// A finished run: its [`SUMMARY_FILE`] is there.
    Finished,
    /// What a failed run leaves (its [`FAILURE_FILE`], perhaps beside the
    /// files of an older version's half-written run), no summary.
    Failed,
    /// A folder that is not a run's (it holds the file named).
    Other(String),
}

/// The names a run writes into its folder; a folder holding only these
/// (and no summary) is a failed or half-written run and may be replaced.
fn is_run_file(name: &str) -> bool {
    const DATA: [&str; 6] =
        ["fragments.csv", "broken_beams.csv", "energy.csv", "realization.json", FAILURE_FILE, super::checkpoint::DIR];
    DATA.contains(&name) || name.ends_with(".png") || name.ends_with(".svg") || name.starts_with('.')
}

/// What `out` holds ([`FolderState`]).
pub fn folder_state(out: &Path) -> Result<FolderState, ImpactError> {
    let entries = match std::fs::read_dir(out) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(FolderState::Absent),
        Err(e) => {
            let why = format!("cannot create the output folder: {e}");
            return Err(ImpactError::io(out, std::io::Error::new(e.kind(), why)));
        }
    };
    let mut names = Vec::new();
    for e in entries {
        names.push(e.map_err(|e| ImpactError::io(out, e))?.file_name().to_string_lossy().into_owned());
    }
    names.sort();
    if names.iter().any(|n| n == SUMMARY_FILE) {
        return Ok(FolderState::Finished);
    }
    if let Some(other) = names.iter().find(|n| !is_run_file(n)) {
        return Ok(FolderState::Other(other.clone()));
    }
    Ok(if names.is_empty() { FolderState::Empty } else { FolderState::Failed })
}

/// Gets a new run into `out` ready, before it spends any time: refuses a
/// finished `out` unless `overwrite`, a folder that is not a run's, and an
/// unfinished run with a checkpoint (which `--resume` continues, unless
/// `overwrite` starts over); clears what a killed run without a checkpoint
/// left; returns the staging folder ([`staging_dir`]), created and
/// writable. Nothing in `out` is touched.
pub fn claim(out: &Path, overwrite: bool) -> Result<PathBuf, ImpactError> {
    let refuse = |m: String| Err(ImpactError::Config(m));
    let d = out.display();
    match folder_state(out)? {
        FolderState::Finished if !overwrite => {
            return refuse(format!(
                "--out {d} holds a finished run ({SUMMARY_FILE}); pass --overwrite to replace it, or choose another --out"
            ));
        }
        FolderState::Other(name) => {
            return refuse(format!(
                "--out {d} is a folder that is not a run's (it holds `{name}`); choose another --out"
            ));
        }
        _ => {}
    }
    let staging = staging_dir(out)?;
    let checkpoint = super::checkpoint::path_in(&staging);
    if checkpoint.is_file() && !overwrite {
        return refuse(format!(
            "--out {d} has an unfinished run with a checkpoint ({}): continue it with --resume {d}, or pass --overwrite \
             to start over",
            checkpoint.display()
        ));
    }
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(|e| ImpactError::io(&staging, e))?;
    }
    prepare_dir(&staging)?;
    Ok(staging)
}

/// Moves the complete run in `staging` into place at `out`: by one rename
/// when `out` is absent or empty; a finished or failed run there is first
/// renamed aside and removed once the new one is in place, so that `out`
/// holds the old run or the new one, never a mix.
pub fn commit(staging: &Path, out: &Path) -> Result<(), ImpactError> {
    let io = |e| ImpactError::io(out, e);
    match folder_state(out)? {
        FolderState::Absent => {}
        FolderState::Empty => std::fs::remove_dir(out).map_err(io)?,
        FolderState::Other(name) => {
            return Err(ImpactError::Config(format!(
                "--out {}: a file `{name}` appeared there during the run; the run is kept in {}",
                out.display(),
                staging.display()
            )));
        }
        FolderState::Finished | FolderState::Failed => {
            let aside = staging.with_extension(format!("old{}", std::process::id()));
            std::fs::rename(out, &aside).map_err(io)?;
            std::fs::rename(staging, out).map_err(io)?;
            let _ = std::fs::remove_dir_all(&aside);
            return Ok(());
        }
    }
    std::fs::rename(staging, out).map_err(io)
}

/// After a run into `staging` failed: a finished run in `out` is left as it
/// was (the message says so); otherwise `out` is left holding only the
/// failed run's [`FAILURE_FILE`]. The staging folder is removed. Returns
/// the note to add to the error.
pub fn abandon(staging: &Path, out: &Path) -> String {
    let note = match folder_state(out) {
        Ok(FolderState::Finished) => format!(" (the finished run in {} was kept)", out.display()),
        Ok(FolderState::Absent | FolderState::Empty | FolderState::Failed) => {
            let failure = staging.join(FAILURE_FILE);
            let kept = failure.is_file()
                && (|| -> std::io::Result<()> {
                    if out.exists() {
                        for e in std::fs::read_dir(out)? {
                            let path = e?.path();
                            if path.is_dir() { std::fs::remove_dir_all(&path)? } else { std::fs::remove_file(&path)? }
                        }
                    }
                    std::fs::create_dir_all(out)?;
                    std::fs::rename(&failure, out.join(FAILURE_FILE))
                })()
                .is_ok();
            if kept { format!(" (see {})", out.join(FAILURE_FILE).display()) } else { String::new() }
        }
        _ => String::new(),
    };
    let _ = std::fs::remove_dir_all(staging);
    note
}

/// `fragments.csv`: one row per fragment, by decreasing mass.
pub fn fragments_csv(f: &Fragmentation) -> String {
    let mut s =
        String::from("id,mass_kg,particles,com_x_m,com_y_m,com_z_m,vx_m_s,vy_m_s,vz_m_s,equivalent_diameter_m\n");
    for (id, g) in f.fragments.iter().enumerate() {
        let (c, v) = (g.centre_of_mass_m, g.velocity_m_s);
        let _ = writeln!(
            s,
            "{id},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            g.mass_kg, g.particle_count, c[0], c[1], c[2], v[0], v[1], v[2], g.equivalent_diameter_m
        );
    }
    s
}

/// `broken_beams.csv`: one row per broken beam, in order of breaking; a
/// `--stress-at` run adds the forensics' columns after these
/// ([`super::forensics::Instruments::BREAK_COLUMNS`]).
pub fn broken_beams_csv(run: &ImpactRun) -> String {
    let mut s = String::from(
        "beam,step,time_s,mid_x_m,mid_y_m,mid_z_m,initial_mid_x_m,initial_mid_y_m,initial_mid_z_m,mode,energy_j",
    );
    if run.instruments.is_some() {
        s.push(',');
        s.push_str(super::forensics::Instruments::BREAK_COLUMNS);
    }
    s.push('\n');
    let ends = run.beam_ends_by_id();
    for (k, e) in run.events.iter().enumerate() {
        let m0 = run.initial_midpoint(ends[e.beam as usize]);
        let m = e.midpoint;
        let _ = write!(
            s,
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e}",
            e.beam,
            e.step,
            e.time,
            m.x,
            m.y,
            m.z,
            m0[0],
            m0[1],
            m0[2],
            e.mode.name(),
            e.energy
        );
        if let Some(ins) = &run.instruments {
            s.push(',');
            s.push_str(&ins.break_columns(k, run.events.len()));
        }
        s.push('\n');
    }
    s
}

/// `energy.csv`: the energy series, one column per energy term of the
/// ledger (`NAME_j`) and the total.
pub fn energy_csv(run: &ImpactRun) -> String {
    let mut s = String::from("step,time_s");
    for (name, _) in energy_terms(&EnergyLedger::default()) {
        let _ = write!(s, ",{name}_j");
    }
    s.push_str(",total_j,broken_beams,plate_contacts,plate_force_n\n");
    for r in &run.energy_series {
        let _ = write!(s, "{},{:e}", r.step, r.time_s);
        for (_, v) in energy_terms(&r.energy) {
            let _ = write!(s, ",{v:e}");
        }
        let _ = writeln!(s, ",{:e},{},{},{:e}", r.energy.total(), r.broken_beams, r.plate_contacts, r.plate_force_n);
    }
    s
}

/// Writes the data files of `outcome` into `dir`; returns their paths.
pub fn write_all(run: &ImpactRun, outcome: &ImpactOutcome, dir: &Path) -> Result<Vec<PathBuf>, ImpactError> {
    let files: [(&str, Vec<u8>); 4] = [
        ("fragments.csv", fragments_csv(&outcome.fragmentation).into_bytes()),
        ("broken_beams.csv", broken_beams_csv(run).into_bytes()),
        ("energy.csv", energy_csv(run).into_bytes()),
        ("realization.json", to_json(&outcome.realization(run))),
    ];
    let mut written = write_files(dir, files)?;
    if let Some(ins) = &run.instruments {
        std::fs::create_dir_all(dir.join("stress")).map_err(|e| ImpactError::io(dir.join("stress"), e))?;
        for (name, bytes) in ins.files() {
            let path = dir.join(name);
            super::write_atomic(&path, &bytes)?;
            written.push(path);
        }
    }
    // Last: a summary means the other files are complete.
    written.extend(write_files(dir, [(SUMMARY_FILE, to_json(&outcome.summary))])?);
    Ok(written)
}

/// The file that says a run failed, and where.
pub const FAILURE_FILE: &str = "failure.json";

/// What is kept of a run that failed part-way (`failure.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Failure {
    /// The error, one line.
    pub error: String,
    /// Steps completed before the failing one.
    pub step: u64,
    /// Simulated time reached \[s\].
    pub simulated_time_s: f64,
    /// Beams broken so far.
    pub broken_beams: u64,
    /// Impact speed \[m/s\].
    pub velocity_m_s: f64,
    /// Threshold seed of the specimen.
    pub seed: u64,
    /// Wall time spent \[s\].
    pub wall_seconds: f64,
}

/// Writes `failure.json` with the error, where the run stood and how far
/// it got; nothing else (no outcome file of a run that did not finish), so
/// neither a sweep nor `shatter analyze` takes the run for a finished one.
pub fn write_failure(run: &ImpactRun, error: &ImpactError, dir: &Path) -> Result<Vec<PathBuf>, ImpactError> {
    let failure = Failure {
        error: error.to_string(),
        step: run.sim.last_report().map_or(0, |r| r.step),
        simulated_time_s: run.sim.last_report().map_or(0.0, |r| r.time),
        broken_beams: run.termination.broken,
        velocity_m_s: run.config.velocity_m_s,
        seed: run.specimen.seed,
        wall_seconds: run.wall_seconds(),
    };
    write_files(dir, [(FAILURE_FILE, to_json(&failure))])
}

/// Writes each (name, bytes) into `dir`, in order, each atomically;
/// returns the paths.
fn write_files<const N: usize>(dir: &Path, files: [(&str, Vec<u8>); N]) -> Result<Vec<PathBuf>, ImpactError> {
    let mut written = Vec::with_capacity(N);
    for (name, bytes) in files {
        let path = dir.join(name);
        super::write_atomic(&path, &bytes)?;
        written.push(path);
    }
    Ok(written)
}

/// Pretty JSON of `v`, with a final newline.
fn to_json<T: Serialize>(v: &T) -> Vec<u8> {
    let mut bytes = serde_json::to_vec_pretty(v).expect("impact outputs serialise");
    bytes.push(b'\n');
    bytes
}

#[cfg(test)]
mod tests {
    /// The analysis names the summary file itself (it stands below the
    /// impact); both names must be the one file.
    #[test]
    fn the_analysis_reads_the_summary_this_writes() {
        assert_eq!(super::SUMMARY_FILE, crate::analysis::montage::SUMMARY_FILE);
    }
}
