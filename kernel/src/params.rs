//! The model's parameters (Table 1 of \[W08\], SI units) and the switches for
//! every open reading of the paper (docs/model.md, "Readings", which says
//! why each default was chosen; the strain term and the Weibull shape were
//! settled by the calibration against Table 1, `docs/calibration.md`).

use crate::codec::coded_struct;
use crate::error::KernelError;
use crate::math::Vec3;

coded_struct! {
/// The beams' material (docs/model.md, "Beam"): what a material file
/// carries (`shatter calibrate --fit` writes it) and a run applies to any
/// specimen, while the diameter follows the specimen and the stiffness
/// scale the preparation ([`BeamParams`]). The serde names are the
/// material file's keys; a key a file leaves out is the default, so that
/// files written before a parameter existed still load.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct BeamMaterial {
    /// Young's modulus of the beams E_b \[Pa\] (`beam_modulus_pa`; specimen
    /// files before the material was one struct spelt it `beam_modulus`).
    #[cfg_attr(feature = "serde", serde(rename = "beam_modulus_pa", alias = "beam_modulus"))]
    pub youngs_modulus: f64,
    /// Poisson ratio of the beams nu_b \[-\] (-1 < nu_b < 0.5): it sets the
    /// shear modulus G_b = E_b/(2 (1 + nu_b)) (shear and torsion) and the
    /// shear coefficient kappa = 6 (1 + nu_b)/(7 + 6 nu_b) of a circular
    /// section. nu_b = -0.5 is Table 1 read literally (G_b = E_b).
    #[cfg_attr(feature = "serde", serde(rename = "beam_poisson"))]
    pub poisson_ratio: f64,
    /// How bending and shear share a beam's deflection.
    #[cfg_attr(feature = "serde", serde(rename = "beam_law"))]
    pub law: BeamLaw,
}
}

coded_struct! {
/// Beam (bond) material and cross-section (docs/model.md, "Beam").
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BeamParams {
    /// The beams' material: moduli and law.
    pub material: BeamMaterial,
    /// Beam diameter D_b \[m\]: A = pi D^2/4, I = pi D^4/64, J = pi D^4/32
    /// (a specimen's: it follows the particle size).
    pub diameter: f64,
    /// Scale on both moduli \[-\]: 1 in production; ramped from ~0 to 1 while a
    /// specimen is stiffened (specimen recipe, step 4).
    pub stiffness_scale: f64,
}
}

/// The beam's bending law (docs/model.md, "Beam").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum BeamLaw {
    /// Shear-flexible Timoshenko beam, Phi = 12 E_b I/(kappa G_b A l0^2) per
    /// beam (default: the paper's beams are stubby, l0/D_b ~ 1.05, far
    /// outside Euler-Bernoulli's range, and Table 1 lists a beam shear
    /// modulus).
    Timoshenko,
    /// Euler-Bernoulli beam (Phi = 0): no shear deformation.
    EulerBernoulli,
}

impl BeamLaw {
    /// Every beam law, in the order of the declaration (for the names a host
    /// offers on its command line and in files).
    pub const ALL: [Self; 2] = [Self::Timoshenko, Self::EulerBernoulli];
}

/// The default beam Young's modulus E_b \[Pa\]: 6 GPa, \[W08\] Table 1's,
/// which with [`DEFAULT_BEAM_POISSON`] and the Timoshenko law is also the fit
/// to Table 1's E and nu (E = 7.42 GPa, nu = 0.183 on the 16 x 8 x 8 mm bar,
/// docs/calibration.md).
pub const DEFAULT_BEAM_MODULUS_PA: f64 = 6.0e9;
/// The default beam Poisson ratio nu_b \[-\] (with [`DEFAULT_BEAM_MODULUS_PA`]).
pub const DEFAULT_BEAM_POISSON: f64 = 0.2;

impl Default for BeamMaterial {
    /// E_b = [`DEFAULT_BEAM_MODULUS_PA`] with nu_b = [`DEFAULT_BEAM_POISSON`]
    /// and the Timoshenko law.
    fn default() -> Self {
        Self { youngs_modulus: DEFAULT_BEAM_MODULUS_PA, poisson_ratio: DEFAULT_BEAM_POISSON, law: BeamLaw::Timoshenko }
    }
}

impl Default for BeamParams {
    /// The default [`BeamMaterial`], the paper's D_b = 0.5 mm, full stiffness.
    fn default() -> Self {
        Self { material: BeamMaterial::default(), diameter: 5.0e-4, stiffness_scale: 1.0 }
    }
}

impl BeamParams {
    /// Cross-section area A \[m^2\].
    pub fn area(&self) -> f64 {
        core::f64::consts::PI * self.diameter * self.diameter / 4.0
    }
    /// Second moment of area I \[m^4\].
    pub fn second_moment(&self) -> f64 {
        core::f64::consts::PI * libm::pow(self.diameter, 4.0) / 64.0
    }
    /// Polar moment J \[m^4\].
    pub fn polar_moment(&self) -> f64 {
        2.0 * self.second_moment()
    }
    /// Shear modulus G_b = E_b/(2 (1 + nu_b)) \[Pa\].
    pub fn shear_modulus(&self) -> f64 {
        self.material.youngs_modulus / (2.0 * (1.0 + self.material.poisson_ratio))
    }
    /// Timoshenko shear coefficient of a circular section,
    /// kappa = 6 (1 + nu_b)/(7 + 6 nu_b) \[-\] (Cowper 1966).
    pub fn shear_coefficient(&self) -> f64 {
        let nu = self.material.poisson_ratio;
        6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
    }
    /// Phi l0^2 = 12 E_b I/(kappa G_b A) \[m^2\]: a beam of rest length l0 has
    /// the shear-flexibility ratio Phi = this/l0^2 (0 for Euler-Bernoulli).
    pub fn shear_flexibility(&self) -> f64 {
        match self.material.law {
            BeamLaw::EulerBernoulli => 0.0,
            BeamLaw::Timoshenko => {
                12.0 * self.material.youngs_modulus * self.second_moment()
                    / (self.shear_coefficient() * self.shear_modulus() * self.area())
            }
        }
    }
}

/// How the strain enters the breaking rule, Eq. 5.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum StrainRule {
    /// Only tension breaks: eps_+ = max(eps, 0) (default: \[W08\] attributes
    /// the damage to tension and shear, and this reading gives its meridional
    /// crack planes and wedge fragments; docs/results.md).
    TensionOnly,
    /// The literal squared rule: compression breaks as well (it pulverises
    /// the compressed zone under the contact).
    Squared,
}

impl StrainRule {
    /// Every strain rule, in the order of the declaration (for the names a host
    /// offers on its command line and in files).
    pub const ALL: [Self; 2] = [Self::TensionOnly, Self::Squared];
}

/// Which angle enters the breaking rule, Eq. 5.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum AngleRule {
    /// The larger end bending angle max(|theta_i|, |theta_j|), each measured
    /// from the chord (default).
    EndBending,
    /// sqrt(|theta_k|^2 + (psi/2)^2): bending plus half the twist.
    BendingAndTwist,
    /// |theta_i - theta_j|/2, the relative rotation of the two ends
    /// (curvature): blind to the shear mode theta_i = theta_j.
    Curvature,
    /// The larger end moment over the end's own rotational stiffness,
    /// max_k |theta_k + r theta_other| with r = (2 - Phi)/(4 + Phi): the
    /// bending moment against a threshold.
    Moment,
}

impl AngleRule {
    /// Every angle rule, in the order of the declaration (for the names a host
    /// offers on its command line and in files).
    pub const ALL: [Self; 4] = [Self::EndBending, Self::BendingAndTwist, Self::Curvature, Self::Moment];
}

/// How a beam's compression acts on the angle term of Eq. 5 (docs/model.md,
/// "Breaking"). \[W08\] is silent; a cemented bond under compression is
/// stronger in shear, as the Mohr-Coulomb bonds of rock-mechanics
/// bonded-particle models have it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum CompressionRule {
    /// The angle term acts the same in compression as in tension (Eq. 5 as
    /// printed: it crushes the contact zone into single particles,
    /// docs/results.md).
    Unaffected,
    /// A compressed beam (eps < 0) never breaks: a diagnostic bound, the
    /// limit of infinite bond friction.
    Holds,
    /// A Mohr-Coulomb bond: the angle threshold rises with the compression,
    /// theta_th' = theta_th (1 + mu_b max(-eps, 0)/eps_th), i.e. the bond's
    /// shear strength is its cohesion (the unconfined threshold) plus mu_b
    /// times the normal compression in units of the tensile threshold
    /// (default, with mu_b = [`BOND_FRICTION`]).
    Friction {
        /// Bond friction coefficient mu_b \[-\] (>= 0).
        mu: f64,
    },
}

/// The default bond friction mu_b of [`CompressionRule::Friction`] \[-\]:
/// the smallest of the measured values (1, 2, 4, 10) at which the lattice's
/// triaxial strength rises with the confinement at least as fast as the
/// confinement itself (slope q of sigma_1 against sigma_3 >= 1 over
/// 0-400 MPa, as in every brittle solid; q = 0.24 with the rule
/// unaffected, 1.31 at mu_b = 4, 1.49 in the limit `Holds`), set from the
/// failure envelope of the bar, never from an impact (docs/envelope.md).
pub const BOND_FRICTION: f64 = 4.0;

coded_struct! {
/// Breaking of beams, Eq. 5 and 6.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BreakingParams {
    /// Whether beams break at all (off for elastic calibration).
    pub enabled: bool,
    /// Strain term of Eq. 5.
    pub strain_rule: StrainRule,
    /// Angle term of Eq. 5.
    pub angle_rule: AngleRule,
    /// How compression acts on the angle term.
    pub compression: CompressionRule,
}
}

impl Default for BreakingParams {
    fn default() -> Self {
        Self {
            enabled: true,
            strain_rule: StrainRule::TensionOnly,
            angle_rule: AngleRule::EndBending,
            compression: CompressionRule::Friction { mu: BOND_FRICTION },
        }
    }
}

/// The reading of the damping constants gamma_n, gamma_t of Table 1 (docs/model.md, "Contacts").
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Damping {
    /// (a) Rates per unit reduced mass: F_n^diss = gamma_n m_eff xi_dot,
    /// tangential coefficient gamma_t m_eff (default, gamma_n = 0.25 1/s,
    /// gamma_t = 0.05 1/s: practically undamped and frictionless).
    Rate {
        /// Normal rate \[1/s\].
        gamma_n: f64,
        /// Tangential rate \[1/s\].
        gamma_t: f64,
    },
    /// (b) Dimensionless damping ratios: F^diss = 2 zeta sqrt(m_eff k_n(xi)) xi_dot
    /// with k_n = 2 E* sqrt(R_eff xi); the tangential coefficient likewise.
    Ratio {
        /// Normal damping ratio \[-\].
        zeta_n: f64,
        /// Tangential damping ratio \[-\].
        zeta_t: f64,
    },
    /// (c) Brilliantov et al. viscoelastic Hertz: F = (4/3) E* sqrt(R_eff)
    /// (xi^1.5 + 1.5 A sqrt(xi) xi_dot); tangential as a rate.
    Viscoelastic {
        /// Material time constant A \[s\].
        a: f64,
        /// Tangential rate \[1/s\].
        gamma_t: f64,
    },
}

/// The prefactor of Hertz's law between two particles (docs/model.md, "Contacts").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum HertzPrefactor {
    /// Standard Hertz: 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j (default).
    Standard,
    /// \[W08\] Eq. 1 as printed: E* = E_p/(1 - nu_p^2), twice the standard
    /// value for two equal spheres.
    Literal,
}

impl HertzPrefactor {
    /// Every prefactor, in the order of the declaration (for the names a host
    /// offers on its command line and in files).
    pub const ALL: [Self; 2] = [Self::Standard, Self::Literal];
}

/// The tangential (friction) law of a contact (docs/model.md, "Contacts").
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Tangential {
    /// Haff and Werner: F_t = -min(gamma_t' |v_t|, mu F_n) v_t/|v_t|, a
    /// viscous force capped by Coulomb's limit, with no history (default;
    /// under the rate reading of gamma_t practically frictionless).
    Viscous,
    /// Cundall and Strack: a tangential spring s \[m\] accumulates the
    /// tangential displacement of the contact point (s += v_t dt, turned into
    /// the current tangent plane each step), F_t = -k_t s - gamma_t' v_t with
    /// k_t = `stiffness_ratio` k_n(xi), k_n = 2 E* sqrt(R_eff xi); where
    /// |F_t| > mu F_n the contact slides: F_t is scaled to mu F_n and s to the
    /// spring of that force. The springs are state ([`crate::ContactHistory`]
    /// for pairs, the particles' `plate_spring` for the plate).
    Spring {
        /// k_t/k_n \[-\] (Mindlin's 2(1 - nu)/(2 - nu) for two equal
        /// particles: [`ContactParams::mindlin_ratio`]).
        stiffness_ratio: f64,
        /// Whether pairs joined by an intact beam carry a spring too (false:
        /// the beam is their cemented interface and already resists shear;
        /// they keep the viscous law, and friction acts once the beam broke
        /// or between particles that were never bonded).
        bonded_pairs: bool,
        /// Whether the plate contact carries a spring too (false: the plate
        /// keeps the viscous law, practically frictionless under the rate
        /// reading, as \[C08\] calls the plate).
        plate: bool,
    },
}

/// What acts between two overlapping particles still joined by an intact
/// beam (docs/model.md, "Contacts").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum BondedContact {
    /// The full contact law, beside the beam (\[W08\] read literally: contacts
    /// act between all overlapping pairs).
    Hertz,
    /// Hertz's elastic force without the contact's damping: the damping
    /// constants are the restitution of colliding (broken or never bonded)
    /// material, not a damping of the bonded solid.
    Undamped,
    /// No contact force while the beam is intact: the beam is the pair's
    /// whole interaction, as in LAMMPS' bonded-particle models (special
    /// bonds); the contact starts when the beam breaks.
    Excluded,
}

impl BondedContact {
    /// Every bonded contact, in the order of the declaration (for the names a host
    /// offers on its command line and in files).
    pub const ALL: [Self; 3] = [Self::Hertz, Self::Undamped, Self::Excluded];
}

/// Table 1's damping constants (gamma_n, gamma_t) = (0.25, 0.05), in the
/// units of their reading: rates \[1/s\] in the default [`Damping::Rate`],
/// dimensionless in [`Damping::Ratio`].
pub const TABLE_DAMPING: (f64, f64) = (0.25, 0.05);

coded_struct! {
/// Particle-particle contacts (docs/model.md, "Contacts").
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactParams {
    /// Particle Young's modulus E_p \[Pa\].
    pub youngs_modulus: f64,
    /// Particle Poisson ratio nu_p \[-\] (0.2: not given by \[W08\]).
    pub poisson_ratio: f64,
    /// Coulomb friction coefficient mu \[-\].
    pub friction: f64,
    /// Reading of the damping constants.
    pub damping: Damping,
    /// Hertz prefactor between particles.
    pub prefactor: HertzPrefactor,
    /// Tangential law.
    pub tangential: Tangential,
    /// What acts between overlapping particles joined by an intact beam.
    pub bonded: BondedContact,
}
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            youngs_modulus: 3.0e9,
            poisson_ratio: 0.2,
            friction: 1.0,
            damping: Damping::Rate { gamma_n: TABLE_DAMPING.0, gamma_t: TABLE_DAMPING.1 },
            prefactor: HertzPrefactor::Standard,
            tangential: Tangential::Viscous,
            bonded: BondedContact::Hertz,
        }
    }
}

impl ContactParams {
    /// Mindlin's ratio of the tangential to the normal stiffness of two
    /// equal elastic spheres, k_t/k_n = 2(1 - nu_p)/(2 - nu_p) \[-\] (0.889 for
    /// nu_p = 0.2).
    pub fn mindlin_ratio(&self) -> f64 {
        let nu = self.poisson_ratio;
        2.0 * (1.0 - nu) / (2.0 - nu)
    }

    /// The Cundall-Strack law with Mindlin's stiffness ratio, friction
    /// between particles not joined by an intact beam and at the plate.
    pub fn spring(&self) -> Tangential {
        Tangential::Spring { stiffness_ratio: self.mindlin_ratio(), bonded_pairs: false, plate: true }
    }

    /// The effective modulus E* between two particles \[Pa\].
    pub fn pair_modulus(&self) -> f64 {
        let e = self.youngs_modulus / (1.0 - self.poisson_ratio * self.poisson_ratio);
        match self.prefactor {
            HertzPrefactor::Standard => 0.5 * e,
            HertzPrefactor::Literal => e,
        }
    }
}

coded_struct! {
/// The rigid, immovable target plate z = `height` with normal +z (docs/model.md, "Plate").
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlateParams {
    /// Height of the plate surface z_w \[m\].
    pub height: f64,
    /// Plate Young's modulus E_w \[Pa\].
    pub youngs_modulus: f64,
    /// Plate Poisson ratio nu_w \[-\] (0.25: not given by \[W08\]).
    pub poisson_ratio: f64,
}
}

impl Default for PlateParams {
    fn default() -> Self {
        Self { height: 0.0, youngs_modulus: 7.0e10, poisson_ratio: 0.25 }
    }
}

coded_struct! {
/// The central field and global damping used to compact and relax a
/// specimen (docs/model.md, "Field"); off in impacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldParams {
    /// Centre of attraction \[m\].
    pub center: Vec3,
    /// The attraction.
    pub attraction: Attraction,
    /// Global viscous damping rate gamma_g \[1/s\]: F = -gamma_g m v and
    /// T = -gamma_g I omega.
    pub damping: f64,
}
}

/// A central attraction towards [`FieldParams::center`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Attraction {
    /// No field.
    None,
    /// Constant acceleration g_c towards the centre \[m/s^2\].
    Constant(f64),
    /// Harmonic: acceleration -k (x - c), k \[1/s^2\].
    Harmonic(f64),
}

impl Default for FieldParams {
    fn default() -> Self {
        Self { center: Vec3::zeros(), attraction: Attraction::None, damping: 0.0 }
    }
}

coded_struct! {
/// How a group of particles moves and what external load it carries.
/// Group 0 is always free and unloaded; groups 1.. may have a prescribed
/// velocity along the flagged axes (calibration boundaries) and a constant
/// load on each of their particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupMotion {
    /// Prescribed velocity \[m/s\] (used only along the flagged axes).
    pub velocity: Vec3,
    /// Which of x, y, z are prescribed.
    pub axes: [bool; 3],
    /// Whether the orientation is held fixed.
    pub fix_rotation: bool,
    /// External force on each particle of the group \[N\].
    pub force: Vec3,
    /// External torque on each particle of the group \[N m\].
    pub torque: Vec3,
}
}

const ZERO: Vec3 = Vec3::new(0.0, 0.0, 0.0);

impl Default for GroupMotion {
    fn default() -> Self {
        Self::FREE
    }
}

impl GroupMotion {
    /// A free, unloaded group.
    pub const FREE: Self = Self { velocity: ZERO, axes: [false; 3], fix_rotation: false, force: ZERO, torque: ZERO };
    /// A group clamped in place (position and orientation).
    pub const FIXED: Self = Self { velocity: ZERO, axes: [true; 3], fix_rotation: true, force: ZERO, torque: ZERO };
    /// A free group loaded by `force` \[N\] and `torque` \[N m\] per particle.
    pub const fn loaded(force: Vec3, torque: Vec3) -> Self {
        Self { velocity: ZERO, axes: [false; 3], fix_rotation: false, force, torque }
    }
}

/// Number of motion groups (group ids 0..GROUPS).
pub const GROUPS: usize = 8;

/// The default time step \[s\]: the paper's 1e-8 s (docs/model.md, "Time
/// step"). Every driver that does not choose its own takes this one.
pub const DEFAULT_DT_S: f64 = 1.0e-8;

coded_struct! {
/// Everything the step needs besides the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Time step dt \[s\].
    pub dt: f64,
    /// Beams.
    pub beam: BeamParams,
    /// Breaking.
    pub breaking: BreakingParams,
    /// Contacts.
    pub contact: ContactParams,
    /// The plate, if any.
    pub plate: Option<PlateParams>,
    /// Central field and global damping.
    pub field: FieldParams,
    /// Motion of groups 1..GROUPS (entry 0 is ignored: group 0 is free).
    pub groups: [GroupMotion; GROUPS],
    /// Gear corrector coefficient c0 \[-\] (docs/model.md, "Integrator": 3/16 for velocity-dependent
    /// forces; 3/20 for purely positional ones).
    pub gear_c0: f64,
    /// Skin of the contact neighbour list, as a fraction of the largest
    /// radius \[-\] (>= 0): pairs closer than R_i + R_j + skin are listed, and
    /// the list is rebuilt when a particle has moved half the skin. Larger
    /// skins rebuild less often but filter more candidates every step.
    pub skin: f64,
}
}

impl Default for Model {
    fn default() -> Self {
        Self {
            dt: DEFAULT_DT_S,
            beam: BeamParams::default(),
            breaking: BreakingParams::default(),
            contact: ContactParams::default(),
            plate: Some(PlateParams::default()),
            field: FieldParams::default(),
            groups: [GroupMotion::FREE; GROUPS],
            gear_c0: 3.0 / 16.0,
            skin: 0.2,
        }
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), KernelError> {
    if value.is_finite() && value > 0.0 { Ok(()) } else { Err(KernelError::BadParameter { name, value }) }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), KernelError> {
    if value.is_finite() && value >= 0.0 { Ok(()) } else { Err(KernelError::BadParameter { name, value }) }
}

fn poisson(name: &'static str, value: f64) -> Result<(), KernelError> {
    if value.is_finite() && value > -1.0 && value < 0.5 {
        Ok(())
    } else {
        Err(KernelError::BadParameter { name, value })
    }
}

impl Model {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), KernelError> {
        positive("dt", self.dt)?;
        positive("beam.youngs_modulus", self.beam.material.youngs_modulus)?;
        poisson("beam.poisson_ratio", self.beam.material.poisson_ratio)?;
        positive("beam.diameter", self.beam.diameter)?;
        non_negative("beam.stiffness_scale", self.beam.stiffness_scale)?;
        positive("contact.youngs_modulus", self.contact.youngs_modulus)?;
        poisson("contact.poisson_ratio", self.contact.poisson_ratio)?;
        non_negative("contact.friction", self.contact.friction)?;
        match self.contact.damping {
            Damping::Rate { gamma_n, gamma_t } => {
                non_negative("contact.damping.gamma_n", gamma_n)?;
                non_negative("contact.damping.gamma_t", gamma_t)?;
            }
            Damping::Ratio { zeta_n, zeta_t } => {
                non_negative("contact.damping.zeta_n", zeta_n)?;
                non_negative("contact.damping.zeta_t", zeta_t)?;
            }
            Damping::Viscoelastic { a, gamma_t } => {
                non_negative("contact.damping.a", a)?;
                non_negative("contact.damping.gamma_t", gamma_t)?;
            }
        }
        if let CompressionRule::Friction { mu } = self.breaking.compression {
            non_negative("breaking.compression.mu", mu)?;
        }
        if let Tangential::Spring { stiffness_ratio, .. } = self.contact.tangential {
            positive("contact.tangential.stiffness_ratio", stiffness_ratio)?;
        }
        if let Some(p) = &self.plate {
            if !p.height.is_finite() {
                return Err(KernelError::BadParameter { name: "plate.height", value: p.height });
            }
            positive("plate.youngs_modulus", p.youngs_modulus)?;
            poisson("plate.poisson_ratio", p.poisson_ratio)?;
        }
        for (name, v) in [
            ("field.center.x", self.field.center.x),
            ("field.center.y", self.field.center.y),
            ("field.center.z", self.field.center.z),
        ] {
            if !v.is_finite() {
                return Err(KernelError::BadParameter { name, value: v });
            }
        }
        non_negative("field.damping", self.field.damping)?;
        match self.field.attraction {
            Attraction::None => {}
            Attraction::Constant(g) => non_negative("field.attraction", g)?,
            Attraction::Harmonic(k) => non_negative("field.attraction", k)?,
        }
        for g in &self.groups {
            for c in g.velocity.iter().chain(g.force.iter()).chain(g.torque.iter()) {
                if !c.is_finite() {
                    return Err(KernelError::BadParameter { name: "groups.velocity", value: *c });
                }
            }
        }
        if !(self.gear_c0 > 0.0 && self.gear_c0 < 1.0) {
            return Err(KernelError::BadParameter { name: "gear_c0", value: self.gear_c0 });
        }
        non_negative("skin", self.skin)?;
        Ok(())
    }

    /// The effective modulus E* between a particle and the plate \[Pa\].
    pub fn plate_modulus(&self, plate: &PlateParams) -> f64 {
        let c = &self.contact;
        1.0 / ((1.0 - c.poisson_ratio * c.poisson_ratio) / c.youngs_modulus
            + (1.0 - plate.poisson_ratio * plate.poisson_ratio) / plate.youngs_modulus)
    }
}
