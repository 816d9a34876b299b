//! Every choice of the specimen recipe (docs/model.md, "Specimen") as a parameter in SI
//! units, with the defaults that make the paper's specimen.

use serde::{Deserialize, Serialize};
use shatter_kernel::params::{Attraction, BeamLaw, BeamMaterial, DEFAULT_BEAM_MODULUS_PA, DEFAULT_BEAM_POISSON};
use shatter_kernel::weibull::WeibullParams;

use super::Error;
use crate::material::{self, Material, Purpose};

/// The final shape cut from the relaxed cluster (docs/model.md, "Specimen", step 6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Shape {
    /// A sphere of diameter `diameter` \[m\] about the cluster centre: a
    /// particle stays when |x - x_c| <= D/2 - R_p (the paper's specimen,
    /// D = 16 mm).
    Sphere {
        /// Diameter D \[m\].
        diameter: f64,
    },
    /// An axis-aligned box of edges `size` \[m\] (x, y, z) about the cluster
    /// centre: a particle stays when |x_k - x_c,k| <= L_k/2 - R_p on every
    /// axis (the calibration bar, 16 x 8 x 8 mm, long axis x).
    Bar {
        /// Edge lengths \[m\].
        size: [f64; 3],
    },
}

impl Shape {
    /// The paper's specimen: a sphere of 16 mm.
    pub const PAPER: Self = Self::Sphere { diameter: 0.016 };
    /// The calibration bar of docs/model.md, "Calibration": 16 x 8 x 8 mm.
    pub const BAR: Self = Self::Bar { size: [0.016, 0.008, 0.008] };

    /// The shape's volume \[m^3\].
    pub fn volume(&self) -> f64 {
        match *self {
            Self::Sphere { diameter } => std::f64::consts::PI * diameter.powi(3) / 6.0,
            Self::Bar { size } => size[0] * size[1] * size[2],
        }
    }
}

/// The central attraction of the compaction (docs/model.md, "Specimen", step 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum CentralField {
    /// Constant acceleration towards the centre \[m/s^2\].
    Constant {
        /// g_c \[m/s^2\].
        acceleration: f64,
    },
    /// Harmonic attraction, acceleration -k (x - c) \[1/s^2\].
    Harmonic {
        /// k \[1/s^2\].
        stiffness: f64,
    },
}

impl CentralField {
    /// The kernel's attraction at a fraction `f` \[-\] of full strength.
    pub fn attraction(&self, f: f64) -> Attraction {
        match *self {
            Self::Constant { acceleration } => Attraction::Constant(acceleration * f),
            Self::Harmonic { stiffness } => Attraction::Harmonic(stiffness * f),
        }
    }

    /// The largest acceleration the field exerts within `radius` \[m\] of the
    /// centre \[m/s^2\].
    pub fn max_acceleration(&self, radius: f64) -> f64 {
        match *self {
            Self::Constant { acceleration } => acceleration,
            Self::Harmonic { stiffness } => stiffness * radius,
        }
    }
}

/// Randomisation: contacts only, no field, no damping (docs/model.md, "Specimen", step 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Randomise {
    /// How long the lattice gas runs before the field is switched on \[s\].
    pub time: f64,
}

/// Compaction by the central field with global damping (docs/model.md, "Specimen", step 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Compaction {
    /// The attraction towards the lattice centre.
    pub field: CentralField,
    /// Global damping rate gamma_g \[1/s\] (F = -gamma_g m v).
    pub damping: f64,
    /// Stop when the kinetic energy has fallen to this fraction of its peak
    /// during the compaction \[-\].
    pub kinetic_energy_ratio: f64,
    /// Stop after this much simulated time at the latest \[s\], unless the
    /// cluster's infall takes longer: then after [`INFALL_TIMES`] infall
    /// times ([`SpecimenParams::compaction_time_limit`]).
    pub max_time: f64,
    /// Time step of randomisation and compaction \[s\]; `None`: the Hertz
    /// contact duration of two D_min spheres at the reference speed divided
    /// by [`Compaction::contact_resolution`] (see
    /// [`SpecimenParams::contact_time_step`]).
    pub dt: Option<f64>,
    /// Steps per Hertz contact duration when `dt` is derived \[-\].
    pub contact_resolution: f64,
}

/// The shortest compaction in infall times ([`SpecimenParams::infall_time`])
/// \[-\]: one infall time assembles the cluster, and the kinetic energy
/// needs about half as long again to fall by two decades from its peak (the
/// trials of `packing`'s module doc; the paper's lattice, at its 3 ms, has
/// 2.0).
pub const INFALL_TIMES: f64 = 1.5;

/// Young's modulus of the preparation beam \[Pa\]: the beam that stiffens
/// the cluster (docs/model.md, "Specimen", step 4). The kernel's default beam
/// today, but named apart because it is part of the recipe, not of the
/// material: the reset (step 5) makes the specimen stress-free under any
/// beam, so a run's material is applied on top, and a specimen (and its
/// cache key) does not change when a run's beam material does.
pub const PREPARATION_BEAM_MODULUS_PA: f64 = DEFAULT_BEAM_MODULUS_PA;
/// Poisson ratio of the preparation beam \[-\] (see
/// [`PREPARATION_BEAM_MODULUS_PA`]).
pub const PREPARATION_BEAM_POISSON: f64 = DEFAULT_BEAM_POISSON;

/// Stiffening: beams ramped in while the field is ramped out (docs/model.md, "Specimen", step 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stiffening {
    /// Stiffness scale of the beams at the start of the ramp \[-\] (the ramp
    /// is geometric from here to 1).
    pub initial_scale: f64,
    /// Steps of the ramp; the field falls linearly to zero over them.
    pub ramp_steps: u64,
    /// Global damping rate at full stiffness \[1/s\]; during the ramp it is
    /// this times sqrt(scale) (a constant damping ratio for the beam
    /// network's modes, whose frequencies scale with sqrt(scale)), but never
    /// below the compaction's damping.
    pub damping: f64,
    /// Time step at full beam stiffness \[s\]; during the ramp
    /// dt = min(compaction dt, this / sqrt(scale)).
    pub dt: f64,
    /// After the ramp, settle until the kinetic energy is this fraction of
    /// its peak during stiffening \[-\] ...
    pub kinetic_energy_ratio: f64,
    /// ... or for at most this many steps.
    pub max_settle_steps: u64,
    /// Young's modulus of the beams while the cluster is stiffened \[Pa\].
    /// The reset (recipe step 5) makes the specimen stress-free under any
    /// beam material, so the run's material (`Material::beam_*`) is applied
    /// on top of the prepared geometry; this preparation beam (Timoshenko,
    /// Poisson ratio [`Self::beam_poisson`]) is part of the recipe, and a
    /// cached packing serves every run material.
    pub beam_modulus: f64,
    /// Poisson ratio of the beams while stiffening \[-\].
    pub beam_poisson: f64,
}

impl Stiffening {
    /// The preparation beam: [`Self::beam_modulus`], [`Self::beam_poisson`],
    /// the Timoshenko law and the kernel's default for anything else, so
    /// that the preparation never depends on the run's beam material (which
    /// the specimen cache's key leaves out).
    #[allow(clippy::needless_update, reason = "a parameter added to BeamMaterial takes its default here")]
    pub fn beam(&self) -> BeamMaterial {
        BeamMaterial {
            youngs_modulus: self.beam_modulus,
            poisson_ratio: self.beam_poisson,
            law: BeamLaw::Timoshenko,
            ..BeamMaterial::default()
        }
    }
}

/// The lattice spacing of the recipe's initial cubic lattice, in units of
/// D_max \[-\]: the sites are far enough apart that no two particles touch
/// before the randomisation, close enough that the compaction is short
/// (docs/model.md, "Specimen").
pub const DEFAULT_SPACING: f64 = 1.2;

/// The default beam cut-off, in units of D_max \[-\]: the plain Delaunay
/// graph of a random packing has about 13.5 edges per particle, the paper
/// 2 N_b/N_p = 12.35; dropping edges longer than 1.345 D_max leaves 12.37 with
/// a mean l0 of 0.527 mm (docs/model.md, "Specimen").
pub const DEFAULT_BEAM_CUTOFF: f64 = 1.345;

/// Everything that determines a specimen: the same parameters give the same
/// bits, for any thread count.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpecimenParams {
    /// Seed of the sizes, the velocities and the thresholds.
    pub seed: u64,
    /// Lattice sites along x, y, z.
    pub lattice: [u32; 3],
    /// Larger particle diameter D_max \[m\].
    pub d_max: f64,
    /// D_min / D_max \[-\]; equal numbers of each.
    pub size_ratio: f64,
    /// Lattice spacing \[m\].
    pub spacing: f64,
    /// Speed of the random initial velocities \[m/s\] (random directions,
    /// the mean then removed so the cluster does not drift).
    pub initial_speed: f64,
    /// Materials.
    pub material: Material,
    /// Randomisation.
    pub randomise: Randomise,
    /// Compaction.
    pub compaction: Compaction,
    /// Stiffening.
    pub stiffening: Stiffening,
    /// Longest Delaunay edge that becomes a beam, in units of D_max \[-\];
    /// `None`: every edge (docs/model.md, "Specimen").
    pub beam_cutoff: Option<f64>,
    /// The shape cut from the cluster.
    pub shape: Shape,
    /// Threshold distributions.
    pub thresholds: WeibullParams,
}

impl Default for SpecimenParams {
    /// The paper's specimen.
    fn default() -> Self {
        Self::paper()
    }
}

impl SpecimenParams {
    /// The paper's specimen: 30 x 30 x 30 sites 0.6 mm apart, D_max = 0.5 mm,
    /// a 16 mm sphere.
    pub fn paper() -> Self {
        let d_max = 5.0e-4;
        Self {
            seed: 1,
            lattice: [30; 3],
            d_max,
            size_ratio: 0.95,
            spacing: DEFAULT_SPACING * d_max,
            initial_speed: 1.0,
            material: Material::default(),
            randomise: Randomise { time: 3.0e-4 },
            compaction: Compaction {
                field: CentralField::Constant { acceleration: 1.0e5 },
                damping: 1.0e4,
                kinetic_energy_ratio: 1e-8,
                max_time: 3.0e-3,
                dt: None,
                contact_resolution: 20.0,
            },
            stiffening: Stiffening {
                initial_scale: 1e-3,
                ramp_steps: 1200,
                damping: 1.0e6,
                dt: shatter_kernel::params::DEFAULT_DT_S,
                kinetic_energy_ratio: 1e-6,
                max_settle_steps: 2000,
                beam_modulus: PREPARATION_BEAM_MODULUS_PA,
                beam_poisson: PREPARATION_BEAM_POISSON,
            },
            beam_cutoff: Some(DEFAULT_BEAM_CUTOFF),
            shape: Shape::PAPER,
            thresholds: WeibullParams::default(),
        }
    }

    /// The built-in small specimen: an 8 mm sphere from a 15 x 15 x 15
    /// lattice (about 2,400 particles: 2,420 for seed 1), otherwise as
    /// [`Self::paper`].
    pub fn small() -> Self {
        Self { lattice: [15; 3], shape: Shape::Sphere { diameter: 0.008 }, ..Self::paper() }
    }

    /// D_min \[m\].
    pub fn d_min(&self) -> f64 {
        self.d_max * self.size_ratio
    }

    /// Number of lattice sites.
    pub fn sites(&self) -> usize {
        self.lattice.iter().map(|&n| n as usize).product()
    }

    /// The reference speed for the contact time step \[m/s\]: twice the
    /// initial speed (two particles meeting head-on) plus the terminal speed
    /// of the infall, g/gamma_g, with g the field's largest acceleration
    /// within the lattice.
    pub fn reference_speed(&self) -> f64 {
        let half = self.lattice.iter().map(|&n| (n as f64 - 1.0) * self.spacing).fold(0.0, f64::max) * 0.5;
        let g = self.compaction.field.max_acceleration(half * 3f64.sqrt());
        2.0 * self.initial_speed + g / self.compaction.damping
    }

    /// The time the lattice's farthest corner takes to fall to the centre
    /// at the terminal speed of the compaction's field, g/gamma_g with g the
    /// field's largest acceleration within the lattice \[s\]: the time scale
    /// on which the cluster assembles, which grows with its size (1.51 ms
    /// for the paper's 30 x 30 x 30 sites 0.6 mm apart under the default
    /// field; 3.07 ms for 60 x 60 x 60, the lattice of a 32 mm sphere).
    pub fn infall_time(&self) -> f64 {
        let corner = 0.5 * self.spacing * self.lattice.iter().map(|&n| (n as f64 - 1.0).powi(2)).sum::<f64>().sqrt();
        let c = &self.compaction;
        corner / (c.field.max_acceleration(corner) / c.damping)
    }

    /// The simulated time after which the compaction stops if its
    /// kinetic-energy target was not reached \[s\]: `compaction.max_time`,
    /// or [`INFALL_TIMES`] infall times ([`Self::infall_time`]) where that
    /// is longer. A fixed limit would stop a large cluster before it has
    /// assembled (the 3 ms default is 2.0 infall times of the paper's
    /// lattice but 0.98 of a 32 mm sphere's); the floor scales with the
    /// cluster and leaves every lattice of up to 39 sites a side at
    /// the default spacing on `max_time` (both presets among them).
    pub fn compaction_time_limit(&self) -> f64 {
        self.compaction.max_time.max(INFALL_TIMES * self.infall_time())
    }

    /// Duration of an elastic Hertz collision of two D_min spheres meeting
    /// at `speed` \[m/s\] (docs/model.md, "Checks": t_c = 2.9433 xi_max/v with
    /// xi_max = (15 m_eff v^2/(16 E* sqrt(R_eff)))^(2/5)) \[s\].
    pub fn contact_time(&self, speed: f64) -> f64 {
        let r = 0.5 * self.d_min();
        let m = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * self.material.density;
        let (m_eff, r_eff) = (0.5 * m, 0.5 * r);
        let e_star = material::model(&self.material, Purpose::Preparation, 1.0).contact.pair_modulus();
        let xi_max = (15.0 * m_eff * speed * speed / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
        2.9433 * xi_max / speed
    }

    /// The time step of randomisation and compaction \[s\]: the explicit
    /// `compaction.dt`, or the contact time at [`Self::reference_speed`]
    /// over `contact_resolution` steps.
    pub fn contact_time_step(&self) -> f64 {
        self.compaction
            .dt
            .unwrap_or_else(|| self.contact_time(self.reference_speed().max(1e-3)) / self.compaction.contact_resolution)
    }

    /// Checks every parameter's range; the message names the parameter.
    pub fn validate(&self) -> Result<(), Error> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::Parameter(format!("{name} must be positive, got {v}")))
            }
        };
        let non_negative = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Error::Parameter(format!("{name} must not be negative, got {v}")))
            }
        };
        if self.lattice.iter().any(|&n| n < 2) {
            return Err(Error::Parameter(format!("lattice needs at least 2 sites per axis, got {:?}", self.lattice)));
        }
        if self.sites() > 20_000_000 {
            return Err(Error::Parameter(format!("lattice of {} sites is too large", self.sites())));
        }
        positive("d_max", self.d_max)?;
        if !(self.size_ratio > 0.0 && self.size_ratio <= 1.0) {
            return Err(Error::Parameter(format!("size_ratio must be in (0, 1], got {}", self.size_ratio)));
        }
        positive("spacing", self.spacing)?;
        if self.spacing <= self.d_max {
            return Err(Error::Parameter(format!(
                "spacing {} m must exceed d_max {} m so the lattice starts without overlaps",
                self.spacing, self.d_max
            )));
        }
        non_negative("initial_speed", self.initial_speed)?;
        let m = &self.material;
        positive("material.density", m.density)?;
        positive("material.particle_modulus", m.particle_modulus)?;
        if !(m.particle_poisson > -1.0 && m.particle_poisson < 0.5) {
            return Err(Error::Parameter(format!(
                "material.particle_poisson must be in (-1, 0.5), got {}",
                m.particle_poisson
            )));
        }
        material::file::check_beams(&m.beam).map_err(|e| Error::Parameter(format!("material.{e}")))?;
        positive("material.beam_diameter", m.beam_diameter)?;
        non_negative("randomise.time", self.randomise.time)?;
        let c = &self.compaction;
        match c.field {
            CentralField::Constant { acceleration } => positive("compaction.field.acceleration", acceleration)?,
            CentralField::Harmonic { stiffness } => positive("compaction.field.stiffness", stiffness)?,
        }
        positive("compaction.damping", c.damping)?;
        positive("compaction.kinetic_energy_ratio", c.kinetic_energy_ratio)?;
        positive("compaction.max_time", c.max_time)?;
        positive("stiffening.beam_modulus", self.stiffening.beam_modulus)?;
        if !(self.stiffening.beam_poisson > -1.0 && self.stiffening.beam_poisson < 0.5) {
            return Err(Error::Parameter(format!(
                "stiffening.beam_poisson must be in (-1, 0.5), got {}",
                self.stiffening.beam_poisson
            )));
        }
        if let Some(dt) = c.dt {
            positive("compaction.dt", dt)?;
        }
        positive("compaction.contact_resolution", c.contact_resolution)?;
        let s = &self.stiffening;
        if !(s.initial_scale > 0.0 && s.initial_scale <= 1.0) {
            return Err(Error::Parameter(format!(
                "stiffening.initial_scale must be in (0, 1], got {}",
                s.initial_scale
            )));
        }
        non_negative("stiffening.damping", s.damping)?;
        positive("stiffening.dt", s.dt)?;
        positive("stiffening.kinetic_energy_ratio", s.kinetic_energy_ratio)?;
        if let Some(l) = self.beam_cutoff {
            positive("beam_cutoff", l)?;
        }
        match self.shape {
            Shape::Sphere { diameter } => positive("shape.diameter", diameter)?,
            Shape::Bar { size } => {
                for (axis, v) in ["x", "y", "z"].iter().zip(size) {
                    positive(&format!("shape.size.{axis}"), v)?;
                }
            }
        }
        positive("thresholds.eps_0", self.thresholds.eps_0)?;
        positive("thresholds.theta_0", self.thresholds.theta_0)?;
        positive("thresholds.shape", self.thresholds.shape)?;
        let dt = self.contact_time_step();
        positive("compaction time step", dt)?;
        Ok(())
    }
}
