//! The readings of the open points of the paper (docs/model.md,
//! "Readings"): where \[W08\] can be read more than one way, the way a run
//! takes. Each enum mirrors a kernel switch and names it on the command line
//! and in files.

use serde::{Deserialize, Serialize};
use shatter_kernel::params::{
    AngleRule, BeamParams, BondedContact, BreakingParams, CompressionRule, ContactParams, Damping, HertzPrefactor,
    StrainRule, Tangential,
};
use shatter_kernel::weibull::WeibullParams;

use super::BeamLawName;

/// The readings of the open points (docs/model.md, "Readings") that change a measured
/// property; everything else is the kernel's default. The contact law
/// (`damping`, `prefactor`, `friction`) and the breaking rule (`angle`, `breaking`)
/// reach the model through [`super::Purpose`]; the beam law and the Weibull
/// shape are choices of the material (its beams, its thresholds) that a
/// calibration varies.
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
    /// The tangential (friction) law of the contacts.
    #[serde(default)]
    pub friction: FrictionReading,
    /// How compression and an intact bond act (the compression rule of the
    /// breaking rule, the contact between bonded particles).
    #[serde(default)]
    pub bond: BondReadings,
}

/// The bond friction mu_b of the Mohr-Coulomb compression rule \[-\]: the
/// kernel's default, set from the bar's failure envelope (docs/envelope.md).
pub const DEFAULT_BOND_FRICTION: f64 = shatter_kernel::params::BOND_FRICTION;

/// How a beam's compression enters the breaking rule, and what acts between
/// overlapping particles still joined by an intact beam (docs/model.md,
/// "Breaking" and "Contacts").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BondReadings {
    /// How compression acts on the angle term.
    pub compression_rule: CompressionReading,
    /// The bond friction mu_b of [`CompressionReading::Friction`] \[-\].
    pub bond_friction: f64,
    /// The contact between particles joined by an intact beam.
    pub bonded_contact: BondedContactReading,
}

impl Default for BondReadings {
    /// The kernel's defaults (the compression rule and the bonded contact)
    /// with [`DEFAULT_BOND_FRICTION`].
    fn default() -> Self {
        Self {
            compression_rule: BreakingParams::default().compression.into(),
            bond_friction: match BreakingParams::default().compression {
                CompressionRule::Friction { mu } => mu,
                _ => DEFAULT_BOND_FRICTION,
            },
            bonded_contact: ContactParams::default().bonded.into(),
        }
    }
}

impl BondReadings {
    /// The kernel's compression rule.
    pub fn compression(&self) -> CompressionRule {
        match self.compression_rule {
            CompressionReading::Unaffected => CompressionRule::Unaffected,
            CompressionReading::Holds => CompressionRule::Holds,
            CompressionReading::Friction => CompressionRule::Friction { mu: self.bond_friction },
        }
    }

    /// Checks the bond friction; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.bond_friction.is_finite() && self.bond_friction >= 0.0 {
            Ok(())
        } else {
            Err(format!("bond_friction must be a finite number >= 0, got {}", self.bond_friction))
        }
    }
}

/// The bond readings a command names (`--compression-rule`,
/// `--bond-friction`, `--bonded-contact`): each one named here, else the
/// material file's, else the default.
#[derive(Clone, Copy, Debug, Default, PartialEq, clap::Args)]
pub struct BondChoice {
    /// How a beam's compression acts on the angle term of the breaking rule:
    /// `unaffected` (Eq. 5 as printed), `holds` (a compressed beam never
    /// breaks: a diagnostic) or `friction` (Mohr-Coulomb: the angle
    /// threshold rises by mu_b times the compression over the strain
    /// threshold) (docs/model.md, "Breaking"; default: the material file's,
    /// else friction).
    #[arg(long, value_enum)]
    pub compression_rule: Option<CompressionReading>,
    /// The bond friction mu_b of `--compression-rule friction` (default: the
    /// material file's, else 4, set from the bar's failure envelope:
    /// docs/envelope.md).
    #[arg(long, value_name = "MU")]
    pub bond_friction: Option<f64>,
    /// What acts between overlapping particles joined by an intact beam:
    /// `hertz` (the full contact law), `undamped` (Hertz without the contact
    /// damping) or `excluded` (nothing until the beam breaks)
    /// (docs/model.md, "Contacts"; default: the material file's, else hertz).
    #[arg(long, value_enum)]
    pub bonded_contact: Option<BondedContactReading>,
}

impl BondChoice {
    /// `base` with the readings named here.
    pub fn over(&self, base: BondReadings) -> BondReadings {
        BondReadings {
            compression_rule: self.compression_rule.unwrap_or(base.compression_rule),
            bond_friction: self.bond_friction.unwrap_or(base.bond_friction),
            bonded_contact: self.bonded_contact.unwrap_or(base.bonded_contact),
        }
    }
}

/// How compression acts on the angle term (mirrors [`CompressionRule`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum CompressionReading {
    /// The angle term acts alike in compression and tension (Eq. 5 as printed).
    Unaffected,
    /// A compressed beam never breaks (a diagnostic bound).
    Holds,
    /// Mohr-Coulomb: the angle threshold rises by mu_b times the compression
    /// in units of the strain threshold (default).
    #[default]
    Friction,
}

impl From<CompressionRule> for CompressionReading {
    fn from(c: CompressionRule) -> Self {
        match c {
            CompressionRule::Unaffected => CompressionReading::Unaffected,
            CompressionRule::Holds => CompressionReading::Holds,
            CompressionRule::Friction { .. } => CompressionReading::Friction,
        }
    }
}

/// The contact between particles joined by an intact beam (mirrors
/// [`BondedContact`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BondedContactReading {
    /// The full contact law beside the beam.
    #[default]
    Hertz,
    /// Hertz without the contact damping.
    Undamped,
    /// No contact while the beam is intact (LAMMPS' bonded-particle models).
    Excluded,
}

impl From<BondedContactReading> for BondedContact {
    fn from(b: BondedContactReading) -> Self {
        match b {
            BondedContactReading::Hertz => BondedContact::Hertz,
            BondedContactReading::Undamped => BondedContact::Undamped,
            BondedContactReading::Excluded => BondedContact::Excluded,
        }
    }
}

impl From<BondedContact> for BondedContactReading {
    fn from(b: BondedContact) -> Self {
        match b {
            BondedContact::Hertz => BondedContactReading::Hertz,
            BondedContact::Undamped => BondedContactReading::Undamped,
            BondedContact::Excluded => BondedContactReading::Excluded,
        }
    }
}

impl Default for Readings {
    /// The kernel's defaults (docs/model.md, "Readings").
    fn default() -> Self {
        Self {
            beam_law: BeamParams::default().law.into(),
            angle: AngleReading::default(),
            weibull_shape: WeibullParams::default().shape,
            breaking: BreakingReading::default(),
            damping: DampingReading::default(),
            prefactor: PrefactorReading::default(),
            friction: FrictionReading::default(),
            bond: BondReadings::default(),
        }
    }
}

/// The angle of the breaking rule (mirrors [`AngleRule`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum AngleReading {
    /// The larger end bending angle, measured from the chord.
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BreakingReading {
    /// Only tension breaks: eps_+ = max(eps, 0).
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum DampingReading {
    /// Rates per unit reduced mass, gamma_n = 0.25 1/s, gamma_t = 0.05 1/s
    /// (the kernel's default: the kernel's third reading, viscoelastic, has
    /// no name here, so this default is spelled here;
    /// `material::tests::the_default_readings_are_the_kernels_defaults`
    /// holds it to the kernel's).
    #[default]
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

/// The tangential law of the contacts (mirrors
/// [`shatter_kernel::params::Tangential`]; Table 1's mu = 1 either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionReading {
    /// Haff and Werner's history-free viscous force capped at mu F_n (under
    /// the rate reading of gamma_t practically frictionless).
    Viscous,
    /// Cundall and Strack's tangential spring (k_t/k_n Mindlin's 2(1 -
    /// nu_p)/(2 - nu_p)) sliding at mu F_n, between particles not joined by
    /// an intact beam and at the plate.
    Spring,
    /// The same spring between particles only; the plate keeps the
    /// history-free law (frictionless, as the companion paper calls it).
    SpringParticles,
}

impl FrictionReading {
    /// The kernel's tangential law for the contact parameters `c`.
    pub fn law(self, c: &ContactParams) -> shatter_kernel::params::Tangential {
        match self {
            FrictionReading::Viscous => shatter_kernel::params::Tangential::Viscous,
            FrictionReading::Spring => c.spring(),
            FrictionReading::SpringParticles => match c.spring() {
                shatter_kernel::params::Tangential::Spring { stiffness_ratio, bonded_pairs, .. } => {
                    shatter_kernel::params::Tangential::Spring { stiffness_ratio, bonded_pairs, plate: false }
                }
                viscous => viscous,
            },
        }
    }
}

// Each reading's default is the kernel's (docs/model.md, "Readings"), named
// once there: the files, the CLI and the drivers take it from here.

impl Default for AngleReading {
    fn default() -> Self {
        BreakingParams::default().angle_rule.into()
    }
}

impl Default for BreakingReading {
    fn default() -> Self {
        match BreakingParams::default().strain_rule {
            StrainRule::TensionOnly => BreakingReading::TensionOnly,
            StrainRule::Squared => BreakingReading::Squared,
        }
    }
}

impl Default for PrefactorReading {
    fn default() -> Self {
        match ContactParams::default().prefactor {
            HertzPrefactor::Standard => PrefactorReading::Standard,
            HertzPrefactor::Literal => PrefactorReading::Literal,
        }
    }
}

impl Default for FrictionReading {
    fn default() -> Self {
        match ContactParams::default().tangential {
            Tangential::Viscous => FrictionReading::Viscous,
            Tangential::Spring { plate: true, .. } => FrictionReading::Spring,
            Tangential::Spring { plate: false, .. } => FrictionReading::SpringParticles,
        }
    }
}

impl From<DampingReading> for Damping {
    fn from(d: DampingReading) -> Self {
        match d {
            DampingReading::Rate => Damping::Rate { gamma_n: 0.25, gamma_t: 0.05 },
            DampingReading::Ratio => Damping::Ratio { zeta_n: 0.25, zeta_t: 0.05 },
        }
    }
}

impl From<PrefactorReading> for HertzPrefactor {
    fn from(p: PrefactorReading) -> Self {
        match p {
            PrefactorReading::Standard => HertzPrefactor::Standard,
            PrefactorReading::Literal => HertzPrefactor::Literal,
        }
    }
}

impl Readings {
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
        let friction = match self.friction {
            FrictionReading::Viscous => "",
            FrictionReading::Spring => "-spring",
            FrictionReading::SpringParticles => "-spring-particles",
        };
        let compression = match self.bond.compression_rule {
            CompressionReading::Unaffected => String::new(),
            CompressionReading::Holds => "-holds".into(),
            CompressionReading::Friction => format!("-mc{}", self.bond.bond_friction),
        };
        let bonded = match self.bond.bonded_contact {
            BondedContactReading::Hertz => "",
            BondedContactReading::Undamped => "-bonded-undamped",
            BondedContactReading::Excluded => "-bonded-excluded",
        };
        format!("{law}-k{}-{breaking}{angle}{compression}-{damping}-{prefactor}{friction}{bonded}", self.weibull_shape)
    }
}
