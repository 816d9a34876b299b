//! `shatter impact`: one specimen dropped onto the rigid plate (docs/model.md,
//! "Impact", "Run length" and "Analysis").
//!
//! The specimen is placed a small gap above the plate (z = 0; its lowest
//! particle bottom at z = [`ImpactConfig::gap_m`]), every particle gets the
//! impact velocity along -z, and the kernel runs until the stopping rule of
//! [`ImpactConfig::stop`] fires (by default: the fragment outcome has settled
//! for 50 µs after the specimen left the plate; [`termination`]), or until
//! the maximum time. On the way the driver keeps every
//! break event, an energy time series and the contact times; at the end it
//! finds the fragments ([`crate::analysis::fragments`]) and writes the
//! outputs ([`output`], [`pictures`]).
//!
//! * [`record`]: the record of a run ([`ImpactRun`]), one step at a time;
//! * [`driver`]: the plain driver [`run`] (a config and a specimen in, the summary out)
//!   and [`finish`], which runs a record to its end with its observers and
//!   writes its outputs;
//! * [`termination`]: contact times and the stopping rule;
//! * [`checkpoint`]: the full state in a versioned binary file, so that a
//!   killed run continues bit-identically (`--resume DIR`), written by an
//!   observer of the run ([`checkpoint::Checkpoints`]);
//! * [`output`]: `summary.json`, `fragments.csv`, `broken_beams.csv`,
//!   `energy.csv`, each written to a temporary file and renamed;
//! * [`pictures`]: crack pattern, broken beams by time of failure and the
//!   meridional cut, PNG and SVG;
//! * [`request`]: what a run asks for as plain values ([`ImpactRequest`],
//!   [`DropSettings`]) and the one place their precedence is settled (a
//!   named reading, else the material file's, else the default); the
//!   command's flags (`crate::cli::impact`) and the Python binding build it;
//! * [`stability`]: the guard every run passes: the time step against the
//!   specimen's highest frequency before the first step, the energy drift
//!   at every energy sample, the impact speed against the p-wave speed;
//! * [`fcc`]: a stand-in fcc sphere for fast tests (not the paper's
//!   specimen);
//! * [`forensics`] and [`stress_maps`]: the stress field at chosen times,
//!   the cap's stress path and the break forensics of `--stress-at`, and
//!   their pictures;
//! * [`observe`]: the hook the checkpoints and a live view follow a run by;
//! * [`frames`]: the time series for OVITO and ParaView (`--frames-every`),
//!   an observer;
//! * `viz` (feature `viz`): the live Rerun view, `shatter impact --spawn`,
//!   `--connect`, `--save FILE.rrd`.

pub mod checkpoint;
pub mod driver;
pub mod fcc;
pub mod forensics;
pub mod frames;
pub mod observe;
pub mod output;
pub mod pictures;
pub mod record;
pub mod request;
pub mod specimen_info;
pub mod stability;
pub mod stress_maps;
pub mod termination;
#[cfg(feature = "viz")]
pub mod viz;

use std::fmt;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use shatter_kernel::KernelError;
use shatter_kernel::params::DEFAULT_DT_S;

use crate::material::Readings;
pub use crate::specimen::ImpactSpecimen;
use crate::specimen::preset::{DEFAULT_VELOCITY, Preset};

pub use driver::{finish, finish_into, finish_observed, phase_table, run};
pub use fcc::fcc_sphere;
pub use output::{ImpactOutcome, ImpactSummary};
pub use record::{ImpactRun, StopReason};
pub use request::{DropSettings, ImpactRequest, ReadingChoice, resume};
pub use termination::{DEFAULT_QUIET_TIME_S, ImpactStop, StopRule};

/// Why an impact could not be run or its results not written. Every
/// message is one line.
#[derive(Debug)]
pub enum ImpactError {
    /// A setting is out of range (the message names it).
    Config(String),
    /// The specimen could not be made or read.
    Specimen(crate::specimen::Error),
    /// The kernel refused a step or a set.
    Kernel(KernelError),
    /// Reading or writing a file failed.
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What went wrong.
        error: std::io::Error,
    },
    /// A checkpoint is missing, corrupt or from another version.
    Checkpoint(String),
    /// The fragment analysis refused the end state.
    Analysis(crate::analysis::AnalysisError),
    /// A picture could not be drawn.
    Picture(String),
    /// The thread pool could not be built.
    Threads(String),
    /// The Rerun recording could not be started or failed (the run's own
    /// outputs are written all the same).
    Recording(String),
    /// The integration went unstable during the run (the energy ledger
    /// drifted past its bound, [`stability::check_drift`]).
    Unstable(String),
    /// A run failed; the note says what was kept of its output folder.
    Abandoned(Box<ImpactError>, String),
}

impl fmt::Display for ImpactError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config(m) => f.write_str(m),
            Self::Specimen(e) => write!(f, "specimen: {e}"),
            Self::Kernel(e) => write!(f, "simulation failed: {e}"),
            Self::Io { path, error } => write!(f, "{}: {error}", path.display()),
            Self::Checkpoint(m) => write!(f, "checkpoint: {m}"),
            Self::Analysis(e) => write!(f, "fragment analysis failed: {e}"),
            Self::Picture(m) => write!(f, "picture: {m}"),
            Self::Threads(m) => write!(f, "cannot start the thread pool: {m}"),
            Self::Recording(m) => write!(f, "recording: {m}"),
            Self::Unstable(m) => f.write_str(m),
            Self::Abandoned(e, note) => write!(f, "{e}{note}"),
        }
    }
}

impl std::error::Error for ImpactError {}

impl From<KernelError> for ImpactError {
    fn from(e: KernelError) -> Self {
        Self::Kernel(e)
    }
}

impl From<crate::specimen::Error> for ImpactError {
    fn from(e: crate::specimen::Error) -> Self {
        Self::Specimen(e)
    }
}

impl From<crate::analysis::AnalysisError> for ImpactError {
    fn from(e: crate::analysis::AnalysisError) -> Self {
        Self::Analysis(e)
    }
}

impl ImpactError {
    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        Self::Io { path: path.into(), error }
    }
}

/// [`crate::files::write_atomic`], its error naming `path`: how every
/// output of an impact is written.
pub(crate) fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<(), ImpactError> {
    crate::files::write_atomic(path, bytes).map_err(|e| ImpactError::io(path, e))
}

/// Gap between the plate and the lowest particle's bottom at the start of
/// an impact when none is given \[m\] (0.05 µs of flight at 100 m/s).
pub const DEFAULT_GAP_M: f64 = 5e-6;

/// One row of the energy series every this many steps when none is given.
pub const DEFAULT_ENERGY_EVERY: u64 = 100;

/// The settings of one impact, SI units. The physics (the kernel's
/// `Model`) comes from the specimen's materials, [`Self::readings`] and
/// [`Self::dt_s`] ([`crate::material::model`]); the
/// rest says how long to run and what to record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactConfig {
    /// Impact speed \[m/s\], positive; the particles move along -z.
    /// Default [`DEFAULT_VELOCITY`] (120 m/s); `shatter impact` picks it by
    /// [`crate::specimen::preset::default_velocity`].
    pub velocity_m_s: f64,
    /// Gap between the plate and the lowest particle's bottom at the start
    /// \[m\]. Default [`DEFAULT_GAP_M`].
    pub gap_m: f64,
    /// When the run is over: the rule, the quiet time (default 50 µs) and
    /// the maximum time (default 400 µs).
    pub stop: ImpactStop,
    /// Time step \[s\]; default the kernel's [`DEFAULT_DT_S`]. The run's
    /// model is built from it once ([`ImpactRun::new`]); from then on the
    /// run reads its step from the model ([`ImpactRun::dt_s`]).
    pub dt_s: f64,
    /// One row of the energy series every this many steps (and at the end).
    /// Default [`DEFAULT_ENERGY_EVERY`].
    pub energy_every: u64,
    /// Write a checkpoint every this many steps (`None`: never, the
    /// default).
    pub checkpoint_every: Option<u64>,
    /// Worker threads (0: one per core). Results do not depend on it.
    pub threads: usize,
    /// Whether to draw the pictures. Default true.
    pub pictures: bool,
    /// Whether to show a progress bar (it is shown only on a terminal and
    /// never when the environment variable `CI` is set). Default true.
    pub progress: bool,
    /// Where the outputs go.
    pub out_dir: PathBuf,
    /// The built-in specimen, if one is used (for the record).
    pub preset: Option<Preset>,
    /// The readings of the run (configurations written before they were
    /// one struct load too: [`crate::material::readings`]).
    #[serde(flatten)]
    pub readings: Readings,
    /// Times at which the stress field is mapped \[s\] (`--stress-at`);
    /// any turns on the break forensics ([`forensics`]). Default none.
    #[serde(default)]
    pub stress_at_s: Vec<f64>,
}

impl Default for ImpactConfig {
    fn default() -> Self {
        Self {
            velocity_m_s: DEFAULT_VELOCITY,
            gap_m: DEFAULT_GAP_M,
            stop: ImpactStop::default(),
            dt_s: DEFAULT_DT_S,
            energy_every: DEFAULT_ENERGY_EVERY,
            checkpoint_every: None,
            threads: 0,
            pictures: true,
            progress: true,
            out_dir: PathBuf::from("impact"),
            preset: None,
            readings: Readings::default(),
            stress_at_s: Vec::new(),
        }
    }
}

impl ImpactConfig {
    /// Checks every setting; the message names the one that is wrong.
    pub fn validate(&self) -> Result<(), ImpactError> {
        let bad = |m: String| Err(ImpactError::Config(m));
        if !self.velocity_m_s.is_finite() {
            return bad(format!("impact velocity must be finite, got {} m/s", self.velocity_m_s));
        }
        if self.velocity_m_s <= 0.0 {
            return bad(format!(
                "impact velocity must be positive (the speed towards the plate), got {} m/s",
                self.velocity_m_s
            ));
        }
        if !(self.gap_m.is_finite() && self.gap_m >= 0.0) {
            return bad(format!("gap must be finite and not negative, got {} m", self.gap_m));
        }
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return bad(format!("time step must be positive, got {} s", self.dt_s));
        }
        self.stop.validate().map_err(ImpactError::Config)?;
        if self.energy_every == 0 {
            return bad("energy series interval must be at least 1 step".into());
        }
        if self.checkpoint_every == Some(0) {
            return bad("checkpoint interval must be at least 1 step".into());
        }
        if let Some(t) = self.stress_at_s.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
            return bad(format!("--stress-at: every time must be positive, got {t} s"));
        }
        Ok(())
    }
}
