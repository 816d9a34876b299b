//! A specimen as a run takes it ([`ImpactSpecimen`]): its particles,
//! beams, materials and size, from a generated or loaded [`Specimen`] or
//! made by hand; and a material file applied to a recipe or a specimen.

use shatter_kernel::sets::{BeamInit, ParticleInit};

use super::{Material, Specimen, SpecimenParams, trim};
use crate::material::MaterialFile;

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
}

impl From<&Specimen> for ImpactSpecimen {
    fn from(s: &Specimen) -> Self {
        Self::from_specimen(s)
    }
}

impl MaterialFile {
    /// Generation parameters with this material (the beams and thresholds).
    pub fn apply_params(&self, p: &mut SpecimenParams) {
        p.material = self.beams(p.material);
        p.thresholds = self.thresholds();
    }

    /// A loaded specimen with this material: its beams' moduli and law, and
    /// thresholds redrawn by the generation's rule under `seed`.
    pub fn apply_specimen(&self, s: &mut ImpactSpecimen, seed: u64) {
        s.material = self.beams(s.material);
        trim::draw_thresholds(&mut s.beams, seed, &self.thresholds());
        s.seed = seed;
    }
}
