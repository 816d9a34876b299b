//! `shatter calibrate`: the specimen's macroscopic properties against
//! \[W08\] Table 1 (docs/model.md, "Calibration"), measured with the kernel itself.
//!
//! * [`uniaxial`]: quasi-static uniaxial tests of a bar between two
//!   prescribed-velocity boundary layers: Young's modulus and Poisson's
//!   ratio with breaking off, tensile and compressive strength with breaking
//!   on (full stress-strain curves, energy balance);
//! * [`wave`]: the p-wave speed from the arrival of a velocity pulse at
//!   stations along the bar;
//! * [`contact_time`]: a specimen dropped on the plate, its contact time
//!   beside Hertz's;
//! * [`eigen`]: the highest natural frequency of the beam network (Lanczos)
//!   and omega_max dt (docs/model.md, "Time step");
//! * [`plots`]: stress-strain curves and the wave arrival plot (PNG, SVG);
//! * [`cli`]: the `clap` arguments, the run and its table.
//!
//! The open readings (docs/model.md, "Readings") that the measurements compare are the
//! [`Readings`]; every measurement takes its model from
//! [`Readings::model`].

pub mod cli;
pub mod contact_time;
pub mod eigen;
pub mod fit;
pub mod plots;
pub mod uniaxial;
pub mod wave;

use std::fmt;

use serde::{Deserialize, Serialize};
use shatter_kernel::math::Vec3;
use shatter_kernel::params::{AngleRule, BeamParams, BreakingParams, Damping, HertzPrefactor, StrainRule};

use crate::specimen::BeamLawName;
use shatter_kernel::weibull::WeibullParams;
use shatter_kernel::{KernelError, Model};

use crate::impact::ImpactSpecimen;

/// Why a calibration could not be run. Every message is one line.
#[derive(Debug)]
pub enum CalibrationError {
    /// A setting is out of range or the specimen does not fit the test
    /// (the message says which).
    Config(String),
    /// The kernel refused a step or a set.
    Kernel(KernelError),
    /// The specimen could not be made or read.
    Specimen(String),
    /// Writing an output failed.
    Io(String),
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config(m) | Self::Io(m) => f.write_str(m),
            Self::Kernel(e) => write!(f, "simulation failed: {e}"),
            Self::Specimen(m) => write!(f, "specimen: {m}"),
        }
    }
}

impl std::error::Error for CalibrationError {}

impl From<KernelError> for CalibrationError {
    fn from(e: KernelError) -> Self {
        Self::Kernel(e)
    }
}

/// Reports progress of a measurement: `(done, total)` steps.
pub type Tick<'a> = &'a dyn Fn(u64, u64);

/// A [`Tick`] that reports nothing.
pub fn no_tick(_: u64, _: u64) {}

/// The readings of the open points (docs/model.md, "Readings") that change a measured
/// property; everything else is the kernel's default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Readings {
    /// The beam law (Timoshenko or Euler-Bernoulli).
    pub beam_law: BeamLawName,
    /// The angle of the breaking rule.
    pub angle: AngleReading,
    /// Weibull shape k of the thresholds \[-\].
    pub weibull_shape: f64,
    /// The strain term of the breaking rule.
    pub breaking: BreakingReading,
    /// The reading of gamma_n, gamma_t.
    pub damping: DampingReading,
    /// The Hertz prefactor between particles.
    pub prefactor: PrefactorReading,
}

impl Default for Readings {
    /// The kernel's defaults (docs/model.md, "Readings").
    fn default() -> Self {
        Self {
            beam_law: BeamParams::default().law.into(),
            angle: BreakingParams::default().angle_rule.into(),
            weibull_shape: WeibullParams::default().shape,
            breaking: match BreakingParams::default().strain_rule {
                StrainRule::TensionOnly => BreakingReading::TensionOnly,
                StrainRule::Squared => BreakingReading::Squared,
            },
            damping: DampingReading::Rate,
            prefactor: PrefactorReading::Standard,
        }
    }
}

/// The angle of the breaking rule (mirrors [`AngleRule`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum AngleReading {
    /// The larger end bending angle, measured from the chord.
    #[default]
    EndBending,
    /// Bending plus half the twist.
    BendingAndTwist,
    /// Half the relative rotation of the two ends (curvature).
    Curvature,
    /// The larger end moment over the end's rotational stiffness.
    Moment,
}

impl From<AngleReading> for AngleRule {
    fn from(a: AngleReading) -> Self {
        match a {
            AngleReading::EndBending => AngleRule::EndBending,
            AngleReading::BendingAndTwist => AngleRule::BendingAndTwist,
            AngleReading::Curvature => AngleRule::Curvature,
            AngleReading::Moment => AngleRule::Moment,
        }
    }
}

impl From<AngleRule> for AngleReading {
    fn from(a: AngleRule) -> Self {
        match a {
            AngleRule::EndBending => AngleReading::EndBending,
            AngleRule::BendingAndTwist => AngleReading::BendingAndTwist,
            AngleRule::Curvature => AngleReading::Curvature,
            AngleRule::Moment => AngleReading::Moment,
        }
    }
}

/// The strain term of the breaking rule (mirrors [`StrainRule`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BreakingReading {
    /// Only tension breaks: eps_+ = max(eps, 0).
    #[default]
    TensionOnly,
    /// The literal squared rule: compression breaks as well.
    Squared,
}

impl From<BreakingReading> for StrainRule {
    fn from(b: BreakingReading) -> Self {
        match b {
            BreakingReading::TensionOnly => StrainRule::TensionOnly,
            BreakingReading::Squared => StrainRule::Squared,
        }
    }
}

/// The reading of gamma_n, gamma_t (mirrors [`Damping`] (a) and (b) with Table 1's numbers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum DampingReading {
    /// Rates per unit reduced mass, gamma_n = 0.25 1/s, gamma_t = 0.05 1/s.
    Rate,
    /// Damping ratios zeta_n = 0.25, zeta_t = 0.05.
    Ratio,
}

/// The Hertz prefactor (mirrors [`HertzPrefactor`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PrefactorReading {
    /// Standard Hertz combination of the two moduli.
    Standard,
    /// Eq. 1 as printed (twice the standard value between equal spheres).
    Literal,
}

impl Readings {
    /// The kernel model of a calibration test on `specimen`: its materials
    /// (as [`ImpactSpecimen::model`]), these readings, no plate, breaking
    /// as `breaking`, time step `dt` \[s\].
    pub fn model(&self, specimen: &ImpactSpecimen, dt: f64, breaking: bool) -> Model {
        let mut m = specimen.model(dt);
        m.plate = None;
        m.breaking.enabled = breaking;
        m.beam.law = self.beam_law.into();
        m.breaking.angle_rule = self.angle.into();
        m.breaking.strain_rule = match self.breaking {
            BreakingReading::TensionOnly => StrainRule::TensionOnly,
            BreakingReading::Squared => StrainRule::Squared,
        };
        m.contact.damping = match self.damping {
            DampingReading::Rate => Damping::Rate { gamma_n: 0.25, gamma_t: 0.05 },
            DampingReading::Ratio => Damping::Ratio { zeta_n: 0.25, zeta_t: 0.05 },
        };
        m.contact.prefactor = match self.prefactor {
            PrefactorReading::Standard => HertzPrefactor::Standard,
            PrefactorReading::Literal => HertzPrefactor::Literal,
        };
        m
    }

    /// Draws every beam's thresholds again with this reading's Weibull
    /// shape (scales of docs/model.md, "Parameters") under `seed`, by the rule of
    /// generation (beam k gets `thresholds_for(seed, k, ..)`).
    pub fn redraw_thresholds(&self, specimen: &mut ImpactSpecimen, seed: u64) {
        let p = WeibullParams { shape: self.weibull_shape, ..WeibullParams::default() };
        crate::specimen::trim::draw_thresholds(&mut specimen.beams, seed, &p);
        specimen.seed = seed;
    }

    /// A short tag for file names and tables, e.g. `eb-k0.3-tension-rate-standard`.
    pub fn tag(&self) -> String {
        let law = match self.beam_law {
            BeamLawName::Timoshenko => "timo",
            BeamLawName::EulerBernoulli => "eb",
        };
        let angle = match self.angle {
            AngleReading::EndBending => "",
            AngleReading::BendingAndTwist => "-twist",
            AngleReading::Curvature => "-curv",
            AngleReading::Moment => "-moment",
        };
        let breaking = match self.breaking {
            BreakingReading::TensionOnly => "tension",
            BreakingReading::Squared => "squared",
        };
        let damping = match self.damping {
            DampingReading::Rate => "rate",
            DampingReading::Ratio => "ratio",
        };
        let prefactor = match self.prefactor {
            PrefactorReading::Standard => "standard",
            PrefactorReading::Literal => "literal",
        };
        format!("{law}-k{}-{breaking}{angle}-{damping}-{prefactor}", self.weibull_shape)
    }
}

/// The axis-aligned bounding box of the particles, radii included \[m\].
pub fn bounding_box(specimen: &ImpactSpecimen) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in &specimen.particles {
        lo = lo.inf(&(p.position - Vec3::repeat(p.radius)));
        hi = hi.sup(&(p.position + Vec3::repeat(p.radius)));
    }
    (lo, hi)
}

/// The largest particle diameter D_max \[m\].
pub fn largest_diameter(specimen: &ImpactSpecimen) -> f64 {
    2.0 * specimen.particles.iter().map(|p| p.radius).fold(0.0, f64::max)
}

/// Density: total particle mass over the shape's volume \[kg/m^3\].
pub fn density(specimen: &ImpactSpecimen) -> f64 {
    specimen.mass_kg() / specimen.volume_m3
}

/// Least-squares slope and intercept of `y` against `x`; `None` with fewer
/// than two distinct `x`.
pub fn linear_fit(points: impl IntoIterator<Item = (f64, f64)>) -> Option<(f64, f64)> {
    let (mut n, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (x, y) in points {
        n += 1.0;
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    let det = n * sxx - sx * sx;
    if n < 2.0 || det.abs() <= f64::EPSILON * (n * sxx).abs() {
        return None;
    }
    let slope = (n * sxy - sx * sy) / det;
    Some((slope, (sy - slope * sx) / n))
}
