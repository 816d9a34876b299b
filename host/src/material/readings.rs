//! The readings of the open points of the paper (docs/model.md,
//! "Readings"): where \[W08\] can be read more than one way, the way a run
//! takes. Each enum mirrors a kernel switch and names it on the command line
//! and in files.

use serde::{Deserialize, Serialize};
use shatter_kernel::params::{
    AngleRule, BeamParams, BreakingParams, ContactParams, Damping, HertzPrefactor, StrainRule, Tangential,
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
        format!("{law}-k{}-{breaking}{angle}-{damping}-{prefactor}{friction}", self.weibull_shape)
    }
}
