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
//! * [`run`]: the driver ([`ImpactRun`]), one step at a time, and
//!   [`run::finish`], which runs it to its end and writes its outputs;
//! * [`termination`]: contact times and the stopping rule;
//! * [`checkpoint`]: the full state in a versioned binary file, so that a
//!   killed run continues bit-identically (`--resume DIR`), written by an
//!   observer of the run ([`checkpoint::Checkpoints`]);
//! * [`output`]: `summary.json`, `fragments.csv`, `broken_beams.csv`,
//!   `energy.csv`, each written to a temporary file and renamed;
//! * [`pictures`]: crack pattern, broken beams by time of failure and the
//!   meridional cut, PNG and SVG;
//! * [`cli`]: the `clap` arguments and [`cli::run`] (the specimen flags
//!   are [`crate::specimen::SpecimenChoice`]);
//! * [`fcc`]: a stand-in fcc sphere for fast tests (not the paper's
//!   specimen);
//! * [`observe`]: the hook the checkpoints and a live view follow a run by;
//! * `viz` (feature `viz`): the live Rerun view, `shatter impact --spawn`,
//!   `--connect`, `--save FILE.rrd`.

pub mod checkpoint;
pub mod cli;
pub mod fcc;
pub mod observe;
pub mod output;
pub mod pictures;
pub mod run;
pub mod termination;
#[cfg(feature = "viz")]
pub mod viz;

use std::fmt;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use shatter_kernel::params::{BreakingParams, DEFAULT_DT_S, PlateParams};
use shatter_kernel::sets::{BeamInit, ParticleInit};
use shatter_kernel::{KernelError, Model};

use crate::calibration::{AngleReading, BreakingReading, Readings};
use crate::specimen::preset::{DEFAULT_VELOCITY, Preset};
use crate::specimen::{Material, Specimen};

pub use cli::ImpactArgs;
pub use fcc::fcc_sphere;
pub use output::ImpactSummary;
pub use run::{ImpactOutcome, ImpactRun, StopReason};
pub use termination::{ImpactStop, StopRule};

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

/// The settings of one impact, SI units. The physics (the kernel's
/// [`Model`]) comes from the specimen's materials and [`Self::dt_s`]; the
/// rest says how long to run and what to record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactConfig {
    /// Impact speed \[m/s\], positive; the particles move along -z.
    /// Default [`DEFAULT_VELOCITY`] (120 m/s); `shatter impact` picks it by
    /// [`crate::specimen::preset::default_velocity`].
    pub velocity_m_s: f64,
    /// Gap between the plate and the lowest particle's bottom at the start
    /// \[m\]. Default 5 µm (0.05 µs of flight at 100 m/s).
    pub gap_m: f64,
    /// When the run is over: the rule, the quiet time (default 50 µs) and
    /// the maximum time (default 400 µs).
    pub stop: ImpactStop,
    /// Time step \[s\]; default the kernel's [`DEFAULT_DT_S`]. The run's
    /// model is built from it once ([`ImpactRun::new`]); from then on the
    /// run reads its step from the model ([`ImpactRun::dt_s`]).
    pub dt_s: f64,
    /// One row of the energy series every this many steps (and at the end).
    /// Default 100.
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
    /// The strain term of the breaking rule (default tension-only).
    #[serde(default = "default_strain_rule")]
    pub strain_rule: BreakingReading,
    /// The angle of the breaking rule (default the end bending angle).
    #[serde(default = "default_angle_rule")]
    pub angle_rule: AngleReading,
}

fn default_strain_rule() -> BreakingReading {
    Readings::default().breaking
}

fn default_angle_rule() -> AngleReading {
    Readings::default().angle
}

impl Default for ImpactConfig {
    fn default() -> Self {
        Self {
            velocity_m_s: DEFAULT_VELOCITY,
            gap_m: 5e-6,
            stop: ImpactStop::default(),
            dt_s: DEFAULT_DT_S,
            energy_every: 100,
            checkpoint_every: None,
            threads: 0,
            pictures: true,
            progress: true,
            out_dir: PathBuf::from("impact"),
            preset: None,
            strain_rule: default_strain_rule(),
            angle_rule: default_angle_rule(),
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
        Ok(())
    }
}

/// What an impact needs of a specimen: its particles at rest about any
/// centre, its beams with reference states and thresholds, its materials
/// and its size. Made from a generated or loaded [`Specimen`] by
/// [`ImpactSpecimen::from_specimen`], or by hand.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpactSpecimen {
    /// Particles (positions \[m\], radii \[m\], masses \[kg\], ...).
    pub particles: Vec<ParticleInit>,
    /// Beams; the beam at index k gets id k.
    pub beams: Vec<BeamInit>,
    /// Materials, for the kernel model.
    pub material: Material,
    /// Volume of the specimen's shape \[m^3\] (gives `rho_eff = M / V`).
    pub volume_m3: f64,
    /// Seed its thresholds were drawn with, for the record.
    pub seed: u64,
}

impl ImpactSpecimen {
    /// The impact input of a specimen.
    pub fn from_specimen(s: &Specimen) -> Self {
        Self {
            particles: s.particles.clone(),
            beams: s.beams.clone(),
            material: s.params.material,
            volume_m3: s.params.shape.volume(),
            seed: s.params.seed,
        }
    }

    /// Diameter of the sphere of the specimen's volume \[m\].
    pub fn diameter_m(&self) -> f64 {
        (6.0 * self.volume_m3 / std::f64::consts::PI).cbrt()
    }

    /// Total particle mass \[kg\].
    pub fn mass_kg(&self) -> f64 {
        self.particles.iter().map(|p| p.mass).sum()
    }

    /// The particles placed for a drop onto the plate at z = 0: the centre
    /// of mass over the origin, the lowest particle's bottom `gap_m` \[m\]
    /// above the plate, every particle moving at `speed_m_s` \[m/s\] along
    /// -z without rotation. Also returns the placed centre of mass \[m\].
    pub fn placed(&self, gap_m: f64, speed_m_s: f64) -> (Vec<ParticleInit>, shatter_kernel::math::Vec3) {
        use shatter_kernel::math::Vec3;
        let mass = self.mass_kg();
        let com = self.particles.iter().fold(Vec3::zeros(), |a, p| a + p.position * p.mass) / mass;
        let bottom = self.particles.iter().map(|p| p.position.z - p.radius).fold(f64::INFINITY, f64::min);
        let shift = Vec3::new(-com.x, -com.y, gap_m - bottom);
        let velocity = Vec3::new(0.0, 0.0, -speed_m_s);
        let particles = self
            .particles
            .iter()
            .map(|p| ParticleInit { position: p.position + shift, velocity, angular_velocity: Vec3::zeros(), ..*p })
            .collect();
        (particles, com + shift)
    }

    /// The kernel model of an impact on this specimen under `config`: the
    /// specimen's materials, the default plate at z = 0, breaking on with
    /// the config's readings, its time step.
    pub fn impact_model(&self, config: &ImpactConfig) -> Model {
        let mut m = self.model(config.dt_s);
        m.breaking.strain_rule = config.strain_rule.into();
        m.breaking.angle_rule = config.angle_rule.into();
        m
    }

    /// The kernel model of an impact on this specimen: its materials, the
    /// default plate at z = 0, breaking on (the kernel's defaults), time step
    /// `dt` \[s\].
    pub fn model(&self, dt: f64) -> Model {
        let mut m = self.material.preparation_model(dt);
        m.plate = Some(PlateParams::default());
        m.breaking = BreakingParams::default();
        m
    }
}

impl From<&Specimen> for ImpactSpecimen {
    fn from(s: &Specimen) -> Self {
        Self::from_specimen(s)
    }
}
