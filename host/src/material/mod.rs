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
pub mod names;
pub mod readings;

pub use file::MaterialFile;
pub use readings::{
    CompressionReading, DEFAULT_BOND_FRICTION, DampingReading, FrictionReading, ReadingChoice, Readings,
};

use serde::{Deserialize, Serialize};
use shatter_kernel::Model;
use shatter_kernel::params::{BeamMaterial, BeamParams, BreakingParams, ContactParams, PlateParams};

/// Particle and beam materials (Table 1 of \[W08\]; docs/model.md, "Parameters").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Particle density rho_p \[kg/m^3\].
    pub density: f64,
    /// Particle Young's modulus E_p \[Pa\].
    pub particle_modulus: f64,
    /// Particle Poisson ratio nu_p \[-\].
    pub particle_poisson: f64,
    /// Beam diameter D_b \[m\]: the specimen's (it follows D_max,
    /// `shatter specimen --d-max`), not the material file's.
    pub beam_diameter: f64,
    /// The beams' material, the kernel's own type under the material file's
    /// keys (`beam_modulus_pa`, `beam_poisson`, `beam_law`, ...): a material
    /// file's beams are applied as this one value ([`MaterialFile::beams`]).
    #[serde(flatten)]
    pub beam: BeamMaterial,
}

impl Default for Material {
    fn default() -> Self {
        let (c, b) = (ContactParams::default(), BeamParams::default());
        Self {
            density: 3000.0,
            particle_modulus: c.youngs_modulus,
            particle_poisson: c.poisson_ratio,
            beam_diameter: b.diameter,
            beam: b.material,
        }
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
/// material and diameter, then the plate, the breaking
/// and the readings of the purpose; everything else the kernel's default.
pub fn model(material: &Material, purpose: Purpose, dt: f64) -> Model {
    let mut m = Model { dt, plate: None, ..Model::default() };
    m.contact.youngs_modulus = material.particle_modulus;
    m.contact.poisson_ratio = material.particle_poisson;
    m.beam.material = material.beam;
    m.beam.diameter = material.beam_diameter;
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
        strain_rule: readings.breaking_rule,
        angle_rule: readings.angle_rule,
        compression: readings.compression(),
    };
    m.contact.bonded = readings.bonded_contact;
    m.contact.damping = readings.damping.into();
    m.contact.prefactor = readings.hertz_prefactor;
    m.contact.tangential = readings.friction.law(&m.contact);
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use shatter_kernel::params::HertzPrefactor;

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
        let literal = Readings { hertz_prefactor: HertzPrefactor::Literal, ..readings };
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
