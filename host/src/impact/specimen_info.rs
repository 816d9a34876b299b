//! What a run knows of its specimen besides its particles: the seed, the
//! shape's volume and mass, the initial centre (the axis of the maps and
//! profiles). Its own file, so that the record and the instruments that
//! read it ([`super::forensics`]) both import it from below.

/// What a run knows about its specimen besides the kernel state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpecimenInfo {
    /// Seed of the specimen's thresholds.
    pub seed: u64,
    /// Volume of its shape \[m^3\].
    pub volume_m3: f64,
    /// Total mass \[kg\].
    pub mass_kg: f64,
    /// Centre of mass in the initial (placed) configuration \[m\]; the
    /// vertical axis through it is the specimen's axis.
    pub centre_m: [f64; 3],
}

impl SpecimenInfo {
    /// Diameter of the sphere of the specimen's volume \[m\].
    pub fn diameter_m(&self) -> f64 {
        (6.0 * self.volume_m3 / std::f64::consts::PI).cbrt()
    }
}
