//! Materials and the one place a kernel [`Model`] is made.
//!
//! * [`Material`]: the particles' and beams' materials of a specimen
//!   (Table 1 of \[W08\]);
//! * [`MaterialFile`] ([`file`](mod@file)): a calibrated material as `shatter
//!   calibrate --fit` writes it and `--material FILE` reads it;
//! * [`Readings`] ([`readings`]): the readings of the paper's open points;
//! * [`model`]: the kernel model of a material for a [`Purpose`] (the
//!   preparation of a specimen, a calibration test, an impact). Specimen,
//!   calibration, impact and sweep ask it, and nobody else builds a model.

pub mod file;
pub mod readings;

pub use file::MaterialFile;
pub use readings::{
    AngleReading, BondChoice, BondReadings, BondedContactReading, BreakingReading, CompressionReading,
    DEFAULT_BOND_FRICTION, DampingReading, FrictionReading, PrefactorReading, Readings,
};

use serde::{Deserialize, Serialize};
use shatter_kernel::Model;
use shatter_kernel::params::{BeamLaw, BeamParams, BreakingParams, ContactParams, PlateParams};
use shatter_kernel::weibull::WeibullParams;

/// Particle and beam materials (Table 1 of \[W08\]; docs/model.md, "Parameters").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Particle density rho_p \[kg/m^3\].
    pub density: f64,
    /// Particle Young's modulus E_p \[Pa\].
    pub particle_modulus: f64,
    /// Particle Poisson ratio nu_p \[-\].
    pub particle_poisson: f64,
    /// Beam Young's modulus E_b \[Pa\].
    pub beam_modulus: f64,
    /// Beam Poisson ratio nu_b \[-\]: G_b = E_b/(2 (1 + nu_b)).
    pub beam_poisson: f64,
    /// Beam diameter D_b \[m\].
    pub beam_diameter: f64,
    /// The beam's bending law.
    pub beam_law: BeamLawName,
}

/// The beam law, as files and the command line name it (mirrors the
/// kernel's `BeamLaw`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BeamLawName {
    /// Shear-flexible Timoshenko beam (default).
    Timoshenko,
    /// Euler-Bernoulli beam (no shear deformation).
    EulerBernoulli,
}

impl From<BeamLawName> for BeamLaw {
    fn from(n: BeamLawName) -> Self {
        match n {
            BeamLawName::Timoshenko => BeamLaw::Timoshenko,
            BeamLawName::EulerBernoulli => BeamLaw::EulerBernoulli,
        }
    }
}

impl From<BeamLaw> for BeamLawName {
    fn from(l: BeamLaw) -> Self {
        match l {
            BeamLaw::Timoshenko => BeamLawName::Timoshenko,
            BeamLaw::EulerBernoulli => BeamLawName::EulerBernoulli,
        }
    }
}

impl Default for Material {
    fn default() -> Self {
        let (c, b) = (ContactParams::default(), BeamParams::default());
        Self {
            density: 3000.0,
            particle_modulus: c.youngs_modulus,
            particle_poisson: c.poisson_ratio,
            beam_modulus: b.youngs_modulus,
            beam_poisson: b.poisson_ratio,
            beam_diameter: b.diameter,
            beam_law: b.law.into(),
        }
    }
}

/// The Weibull threshold distributions (Eq. 6; docs/model.md, "Breaking"), serialisable.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Thresholds {
    /// Strain scale eps_0 \[-\].
    pub eps_0: f64,
    /// Bending-angle scale theta_0 \[rad\].
    pub theta_0: f64,
    /// Shape k \[-\].
    pub shape: f64,
}

impl From<Thresholds> for WeibullParams {
    fn from(t: Thresholds) -> Self {
        Self { eps_0: t.eps_0, theta_0: t.theta_0, shape: t.shape }
    }
}

impl From<WeibullParams> for Thresholds {
    fn from(w: WeibullParams) -> Self {
        Self { eps_0: w.eps_0, theta_0: w.theta_0, shape: w.shape }
    }
}

/// What a model is for: each purpose fixes the plate and the breaking, and
/// carries the readings where they apply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Purpose {
    /// The preparation of a specimen (docs/model.md, "Specimen"): the
    /// kernel's contact law (practically undamped), no plate, no breaking,
    /// the field off. No reading applies: one packing serves every
    /// reading.
    Preparation,
    /// A calibration test (docs/model.md, "Calibration"): no plate, the
    /// readings' contact law and breaking rule, breaking as `breaking`.
    CalibrationTest {
        /// The readings of the test.
        readings: Readings,
        /// Whether beams break.
        breaking: bool,
    },
    /// An impact (docs/model.md, "Impact"): the default plate at z = 0,
    /// breaking on under the readings' rule and contact law.
    Impact {
        /// The readings of the run.
        readings: Readings,
    },
}

/// The kernel model of `material` for `purpose`, time step `dt` \[s\]: the
/// particles' modulus and Poisson ratio in the contact law, the beams'
/// modulus, Poisson ratio, diameter and law, then the plate, the breaking
/// and the readings of the purpose; everything else the kernel's default.
pub fn model(material: &Material, purpose: Purpose, dt: f64) -> Model {
    let mut m = Model { dt, plate: None, ..Model::default() };
    m.contact.youngs_modulus = material.particle_modulus;
    m.contact.poisson_ratio = material.particle_poisson;
    m.beam.youngs_modulus = material.beam_modulus;
    m.beam.poisson_ratio = material.beam_poisson;
    m.beam.diameter = material.beam_diameter;
    m.beam.law = material.beam_law.into();
    let (readings, breaking) = match purpose {
        Purpose::Preparation => {
            m.breaking.enabled = false;
            return m;
        }
        Purpose::CalibrationTest { readings, breaking } => (readings, breaking),
        Purpose::Impact { readings } => {
            m.plate = Some(PlateParams::default());
            (readings, true)
        }
    };
    m.breaking = BreakingParams {
        enabled: breaking,
        strain_rule: readings.breaking.into(),
        angle_rule: readings.angle.into(),
        compression: readings.bond.compression(),
    };
    m.contact.bonded = readings.bond.bonded_contact.into();
    m.contact.damping = readings.damping.into();
    m.contact.prefactor = readings.prefactor.into();
    m.contact.tangential = readings.friction.law(&m.contact);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_readings_are_the_kernels_defaults() {
        let material = Material::default();
        let readings = Readings::default();
        let impact = model(&material, Purpose::Impact { readings }, 1e-9);
        assert_eq!(impact.contact, Model::default().contact);
        assert_eq!(impact.breaking, BreakingParams::default());
        assert_eq!(impact.plate, Some(PlateParams::default()));
        let test = model(&material, Purpose::CalibrationTest { readings, breaking: false }, 1e-9);
        assert_eq!((test.plate, test.breaking.enabled), (None, false));
        let prep = model(&material, Purpose::Preparation, 1e-9);
        assert_eq!(prep.contact, ContactParams::default());
        assert_eq!((prep.plate, prep.breaking.enabled), (None, false));
        let literal = Readings { prefactor: PrefactorReading::Literal, ..readings };
        assert_ne!(model(&material, Purpose::Impact { readings: literal }, 1e-9).contact, impact.contact);
        let spring = Readings { friction: FrictionReading::Spring, ..readings };
        let law = model(&material, Purpose::Impact { readings: spring }, 1e-9).contact.tangential;
        let mindlin =
            shatter_kernel::params::Tangential::Spring { stiffness_ratio: 1.6 / 1.8, bonded_pairs: false, plate: true };
        assert_eq!(law, mindlin);
        let free_plate = Readings { friction: FrictionReading::SpringParticles, ..readings };
        let law = model(&material, Purpose::Impact { readings: free_plate }, 1e-9).contact.tangential;
        let free = shatter_kernel::params::Tangential::Spring {
            stiffness_ratio: 1.6 / 1.8,
            bonded_pairs: false,
            plate: false,
        };
        assert_eq!(law, free);
    }
}
