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
//! * [`triaxial`]: confined compression of the bar under a lateral
//!   pressure (the failure envelope, docs/envelope.md);
//! * [`brazilian`]: a disc cut from the bar split across a diameter (the
//!   indirect tensile strength);
//! * [`envelope`]: the triaxial peaks against confinement, their
//!   Mohr-Coulomb fit and the Brazilian strength, as one table;
//! * [`plots`]: stress-strain curves, the wave arrival plot and the
//!   envelope (PNG, SVG);
//! * [`paper`]: \[W08\] Table 1's targets and the checks, each named once;
//! * [`driver`]: the plain driver [`run`], a [`CalibrationPlan`] in, a [`Calibration`] out
//!   (the fit if asked, the measurements, the files); `shatter calibrate`
//!   is [`crate::cli::calibrate`].
//!
//! The open readings (docs/model.md, "Readings") that the measurements compare are the
//! [`CalibrationReadings`] (the beam law, the Weibull shape and the material
//! wing's [`Readings`]); every measurement takes its model from
//! [`CalibrationReadings::model`], which asks [`crate::material::model`].

pub mod brazilian;
pub mod contact_time;
mod csv;
pub mod driver;
/// The highest frequency of a specimen's beam network, which calibration reports and
/// every impact checks its step against (moved below both: [`crate::eigen`]).
pub use crate::eigen;
pub mod envelope;
pub mod fit;
pub mod paper;
pub mod plots;
pub mod triaxial;
pub mod uniaxial;
pub mod wave;

use std::fmt;

use serde::{Deserialize, Serialize};
use shatter_kernel::math::Vec3;
use shatter_kernel::params::{BeamLaw, BeamMaterial, BeamParams};
use shatter_kernel::weibull::WeibullParams;
use shatter_kernel::{KernelError, Model};

use crate::material::Readings;
use crate::material::{self, Material, Purpose};
use crate::specimen::ImpactSpecimen;
pub use driver::{
    Calibration, CalibrationPlan, FitPlan, Measurement, WallTimes, bar_params, contact_sphere_params, run,
};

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

impl From<crate::eigen::EigenError> for CalibrationError {
    fn from(e: crate::eigen::EigenError) -> Self {
        Self::Config(e.0)
    }
}

impl From<KernelError> for CalibrationError {
    fn from(e: KernelError) -> Self {
        Self::Kernel(e)
    }
}

/// Reports progress of a measurement: `(done, total)` steps.
pub type Tick<'a> = &'a dyn Fn(u64, u64);

/// A [`Tick`] that reports nothing.
pub fn no_tick(_: u64, _: u64) {}

/// What a calibration varies besides the material's beams: the beam law,
/// the Weibull shape of the thresholds and the run's [`Readings`] (written
/// into `calibration.json` as one object).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationReadings {
    /// The beam law (Timoshenko or Euler-Bernoulli).
    pub beam_law: BeamLaw,
    /// Weibull shape k of the thresholds \[-\].
    pub weibull_shape: f64,
    /// The breaking rule and the contact law.
    #[serde(flatten)]
    pub readings: Readings,
}

impl Default for CalibrationReadings {
    /// The kernel's beam law and Weibull shape, the default readings.
    fn default() -> Self {
        Self {
            beam_law: BeamParams::default().material.law,
            weibull_shape: WeibullParams::default().shape,
            readings: Readings::default(),
        }
    }
}

// How a calibration's readings reach its specimens (the readings
// themselves are the material wing's).
impl CalibrationReadings {
    /// A short tag for file names and tables, e.g.
    /// `eb-k0.3-tension-rate-standard`.
    pub fn tag(&self) -> String {
        let law = match self.beam_law {
            BeamLaw::Timoshenko => "timo",
            BeamLaw::EulerBernoulli => "eb",
        };
        format!("{law}-k{}-{}", self.weibull_shape, self.readings.tag())
    }

    /// The kernel model of a calibration test on `specimen`: its materials
    /// with this reading's beam law, these readings, no plate, breaking as
    /// `breaking`, time step `dt` \[s\] ([`crate::material::model`]).
    pub fn model(&self, specimen: &ImpactSpecimen, dt: f64, breaking: bool) -> Model {
        let beam = BeamMaterial { law: self.beam_law, ..specimen.material.beam };
        let material = Material { beam, ..specimen.material };
        material::model(&material, Purpose::CalibrationTest { readings: self.readings, breaking }, dt)
    }

    /// Draws every beam's thresholds again with this reading's Weibull
    /// shape (scales of docs/model.md, "Parameters") under `seed`, by the rule of
    /// generation (beam k gets `thresholds_for(seed, k, ..)`).
    pub fn redraw_thresholds(&self, specimen: &mut ImpactSpecimen, seed: u64) {
        let p = WeibullParams { shape: self.weibull_shape, ..WeibullParams::default() };
        crate::specimen::trim::draw_thresholds(&mut specimen.beams, seed, &p);
        specimen.seed = seed;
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

/// Steps of a strain-controlled loading to `max_strain` \[-\] at `strain_rate`
/// \[1/s\] reached by a linear ramp over `ramp_time_s` \[s\] (the strain grows
/// at half the rate on average during the ramp), at time step `dt_s` \[s\],
/// the last step included.
pub fn strain_controlled_steps(max_strain: f64, strain_rate: f64, ramp_time_s: f64, dt_s: f64) -> u64 {
    let ramp_strain = 0.5 * strain_rate * ramp_time_s;
    let t_end = if max_strain <= ramp_strain {
        (2.0 * max_strain * ramp_time_s / strain_rate).sqrt()
    } else {
        ramp_time_s + (max_strain - ramp_strain) / strain_rate
    };
    (t_end / dt_s).ceil() as u64 + 1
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
