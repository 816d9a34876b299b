//! The readings of the open points of the paper (docs/model.md,
//! "Readings"): where \[W08\] can be read more than one way, the way a run
//! takes.
//!
//! [`Readings`] is the one struct of them: the material file, the impact
//! configuration (and so the checkpoint) and the sweep manifest embed it
//! (`#[serde(flatten)]`) under the material file's key names, and each
//! reading has its one default there. [`ReadingChoice`] is what a command
//! names of them (its flags, the Python keywords). Where a reading is one of
//! the kernel's own switches ([`StrainRule`], [`AngleRule`],
//! [`HertzPrefactor`], [`BondedContact`]) it is that type; the three below
//! that are not ([`DampingReading`], [`FrictionReading`],
//! [`CompressionReading`]) name a kernel switch together with the numbers
//! the paper gives it.

use serde::{Deserialize, Serialize};
use shatter_kernel::params::{
    AngleRule, BondedContact, BreakingParams, CompressionRule, ContactParams, Damping, HertzPrefactor, StrainRule,
    TABLE_DAMPING, Tangential,
};

use super::names::named;

/// The readings of a run (docs/model.md, "Readings"). The key names are the
/// material file's (docs/impact.md); the impact configurations and sweep
/// manifests written before they shared this struct spelled three of them
/// otherwise (`strain_rule` or `breaking`, `angle`, `prefactor`) and nested
/// the last three under `bond`: those still load ([`lift_nested_bond`]).
/// A key left out is its default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Readings {
    /// The strain term of the breaking rule.
    #[serde(alias = "strain_rule", alias = "breaking")]
    pub breaking_rule: StrainRule,
    /// The angle of the breaking rule.
    #[serde(alias = "angle")]
    pub angle_rule: AngleRule,
    /// The reading of the contacts' damping constants gamma_n, gamma_t.
    pub damping: DampingReading,
    /// The Hertz prefactor between particles.
    #[serde(alias = "prefactor")]
    pub hertz_prefactor: HertzPrefactor,
    /// The tangential (friction) law of the contacts.
    pub friction: FrictionReading,
    /// How compression acts on the angle term of the breaking rule.
    pub compression_rule: CompressionReading,
    /// The bond friction mu_b of [`CompressionReading::Friction`] \[-\].
    pub bond_friction: f64,
    /// What acts between overlapping particles joined by an intact beam.
    pub bonded_contact: BondedContact,
}

/// The bond friction mu_b of the Mohr-Coulomb compression rule \[-\]: the
/// kernel's default, set from the bar's failure envelope (docs/envelope.md).
pub const DEFAULT_BOND_FRICTION: f64 = shatter_kernel::params::BOND_FRICTION;

impl Default for Readings {
    /// The kernel's defaults (docs/model.md, "Readings"), and
    /// [`DEFAULT_BOND_FRICTION`] where the kernel's default compression
    /// rule has no friction.
    fn default() -> Self {
        let (breaking, contact) = (BreakingParams::default(), ContactParams::default());
        Self {
            breaking_rule: breaking.strain_rule,
            angle_rule: breaking.angle_rule,
            damping: DampingReading::default(),
            hertz_prefactor: contact.prefactor,
            friction: FrictionReading::of(contact.tangential),
            compression_rule: breaking.compression.into(),
            bond_friction: match breaking.compression {
                CompressionRule::Friction { mu } => mu,
                _ => DEFAULT_BOND_FRICTION,
            },
            bonded_contact: contact.bonded,
        }
    }
}

impl Readings {
    /// The kernel's compression rule.
    pub fn compression(&self) -> CompressionRule {
        match self.compression_rule {
            CompressionReading::Unaffected => CompressionRule::Unaffected,
            CompressionReading::Holds => CompressionRule::Holds,
            CompressionReading::Friction => CompressionRule::Friction { mu: self.bond_friction },
        }
    }

    /// Checks the bond friction; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        if self.bond_friction.is_finite() && self.bond_friction >= 0.0 {
            Ok(())
        } else {
            Err(format!("bond_friction must be a finite number >= 0, got {}", self.bond_friction))
        }
    }

    /// A short tag for file names and tables, e.g. `tension-rate-standard`
    /// (a reading at its default adds nothing where it is an addition).
    pub fn tag(&self) -> String {
        let angle = match self.angle_rule {
            AngleRule::EndBending => "",
            AngleRule::BendingAndTwist => "-twist",
            AngleRule::Curvature => "-curv",
            AngleRule::Moment => "-moment",
        };
        let breaking = match self.breaking_rule {
            StrainRule::TensionOnly => "tension",
            StrainRule::Squared => "squared",
        };
        let damping = match self.damping {
            DampingReading::Rate => "rate",
            DampingReading::Ratio => "ratio",
        };
        let prefactor = match self.hertz_prefactor {
            HertzPrefactor::Standard => "standard",
            HertzPrefactor::Literal => "literal",
        };
        let friction = match self.friction {
            FrictionReading::Viscous => "",
            FrictionReading::Spring => "-spring",
            FrictionReading::SpringParticles => "-spring-particles",
        };
        let compression = match self.compression_rule {
            CompressionReading::Unaffected => String::new(),
            CompressionReading::Holds => "-holds".into(),
            CompressionReading::Friction => format!("-mc{}", self.bond_friction),
        };
        let bonded = match self.bonded_contact {
            BondedContact::Hertz => "",
            BondedContact::Undamped => "-bonded-undamped",
            BondedContact::Excluded => "-bonded-excluded",
        };
        format!("{breaking}{angle}{compression}-{damping}-{prefactor}{friction}{bonded}")
    }
}

/// Moves the keys of an object `bond` (how impact configurations and sweep
/// manifests held `compression_rule`, `bond_friction` and `bonded_contact`
/// before they embedded [`Readings`]) up into `value`, so that a file of
/// that time loads with its values.
pub fn lift_nested_bond(value: &mut serde_json::Value) {
    let Some(object) = value.as_object_mut() else { return };
    if let Some(serde_json::Value::Object(bond)) = object.remove("bond") {
        for (key, v) in bond {
            object.entry(key).or_insert(v);
        }
    }
}

/// The readings a command names (`--breaking-rule`, `--angle-rule`,
/// `--damping`, `--hertz-prefactor`, `--friction`, `--compression-rule`,
/// `--bond-friction`, `--bonded-contact`; the same keywords in Python):
/// each one named here, else the material file's, else the default. Its
/// serde form (the keys of [`Readings`], each optional) is how the Python
/// package names them ([`ReadingChoice::from_keys`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, clap::Args)]
#[serde(deny_unknown_fields)]
pub struct ReadingChoice {
    /// The strain term of the breaking rule: `tension-only` or `squared`
    /// (default: the material file's, else tension-only).
    #[arg(long, value_parser = named::<StrainRule>())]
    pub breaking_rule: Option<StrainRule>,
    /// The angle of the breaking rule: `end-bending` (the larger end angle
    /// from the chord), `curvature` (half the ends' relative rotation),
    /// `moment` (the larger end moment over the end stiffness) or
    /// `bending-and-twist` (default: the material file's, else end-bending).
    #[arg(long, value_parser = named::<AngleRule>())]
    pub angle_rule: Option<AngleRule>,
    /// Reading of the contacts' gamma_n, gamma_t: `rate` (per unit reduced
    /// mass) or `ratio` (damping ratios) (docs/model.md, "Contacts";
    /// default: the material file's, else rate).
    #[arg(long, value_enum)]
    pub damping: Option<DampingReading>,
    /// Hertz prefactor between particles: `standard` or `literal` (Eq. 1 as
    /// printed; default: the material file's, else standard).
    #[arg(long, value_parser = named::<HertzPrefactor>())]
    pub hertz_prefactor: Option<HertzPrefactor>,
    /// Tangential law of the contacts: `viscous` (Haff-Werner, no history),
    /// `spring` (Cundall-Strack spring sliding at mu F_n, mu = 1, at the
    /// plate too) or `spring-particles` (the plate frictionless)
    /// (docs/model.md, "Contacts"; default: the material file's, else viscous).
    #[arg(long, value_enum)]
    pub friction: Option<FrictionReading>,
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
    #[arg(long, value_parser = named::<BondedContact>())]
    pub bonded_contact: Option<BondedContact>,
}

impl ReadingChoice {
    /// The readings named by `keys` (each a key of [`Readings`] with its
    /// file value: a name, `_` taken for `-` as the CLI takes it, or the
    /// bond friction's number); the message of a bad one names its key, and
    /// the bond friction is checked as a file's.
    pub fn from_keys(keys: &serde_json::Map<String, serde_json::Value>) -> Result<Self, String> {
        let mut named = serde_json::Map::new();
        for (k, v) in keys {
            let v = super::names::spelt(v);
            let one = serde_json::Value::Object([(k.clone(), v.clone())].into_iter().collect());
            if let Err(e) = serde_json::from_value::<Self>(one) {
                let e = e.to_string();
                return Err(if e.starts_with("unknown field") { e } else { format!("invalid value {v} for {k}: {e}") });
            }
            named.insert(k.clone(), v);
        }
        let choice: Self = serde_json::from_value(serde_json::Value::Object(named)).map_err(|e| e.to_string())?;
        if let Some(mu) = choice.bond_friction {
            Readings { bond_friction: mu, ..Readings::default() }.validate()?;
        }
        Ok(choice)
    }

    /// `base` with the readings named here.
    pub fn over(&self, base: Readings) -> Readings {
        Readings {
            breaking_rule: self.breaking_rule.unwrap_or(base.breaking_rule),
            angle_rule: self.angle_rule.unwrap_or(base.angle_rule),
            damping: self.damping.unwrap_or(base.damping),
            hertz_prefactor: self.hertz_prefactor.unwrap_or(base.hertz_prefactor),
            friction: self.friction.unwrap_or(base.friction),
            compression_rule: self.compression_rule.unwrap_or(base.compression_rule),
            bond_friction: self.bond_friction.unwrap_or(base.bond_friction),
            bonded_contact: self.bonded_contact.unwrap_or(base.bonded_contact),
        }
    }
}

/// How compression acts on the angle term (the kernel's
/// [`CompressionRule`] without its number: the bond friction is a reading
/// of its own, [`Readings::bond_friction`]).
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

/// The reading of gamma_n, gamma_t: the kernel's [`Damping`] (a) and (b)
/// with Table 1's numbers (the kernel's [`TABLE_DAMPING`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum DampingReading {
    /// Rates per unit reduced mass, gamma_n = 0.25 1/s, gamma_t = 0.05 1/s
    /// (the kernel's default; its third reading, viscoelastic, has no name
    /// here, so this default is the variant's, and
    /// `material::tests::the_default_readings_are_the_kernels_defaults`
    /// holds it to the kernel's).
    #[default]
    Rate,
    /// Damping ratios zeta_n = 0.25, zeta_t = 0.05.
    Ratio,
}

impl From<DampingReading> for Damping {
    fn from(d: DampingReading) -> Self {
        let (normal, tangential) = TABLE_DAMPING;
        match d {
            DampingReading::Rate => Damping::Rate { gamma_n: normal, gamma_t: tangential },
            DampingReading::Ratio => Damping::Ratio { zeta_n: normal, zeta_t: tangential },
        }
    }
}

/// The tangential law of the contacts (the kernel's [`Tangential`] with
/// Mindlin's stiffness ratio; Table 1's mu = 1 either way).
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

impl Default for FrictionReading {
    /// The kernel's default tangential law.
    fn default() -> Self {
        Self::of(ContactParams::default().tangential)
    }
}

impl FrictionReading {
    /// The reading of the kernel's tangential law `t`.
    fn of(t: Tangential) -> Self {
        match t {
            Tangential::Viscous => FrictionReading::Viscous,
            Tangential::Spring { plate: true, .. } => FrictionReading::Spring,
            Tangential::Spring { plate: false, .. } => FrictionReading::SpringParticles,
        }
    }

    /// The kernel's tangential law for the contact parameters `c`.
    pub fn law(self, c: &ContactParams) -> Tangential {
        match self {
            FrictionReading::Viscous => Tangential::Viscous,
            FrictionReading::Spring => c.spring(),
            FrictionReading::SpringParticles => match c.spring() {
                Tangential::Spring { stiffness_ratio, bonded_pairs, .. } => {
                    Tangential::Spring { stiffness_ratio, bonded_pairs, plate: false }
                }
                viscous => viscous,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The impact configurations and manifests of before the one struct:
    /// their spellings and the nested `bond` load with their values.
    #[test]
    fn the_older_spellings_load_with_their_values() {
        let mut old = serde_json::json!({
            "strain_rule": "squared", "angle_rule": "moment", "prefactor": "literal", "friction": "spring",
            "bond": {"compression_rule": "friction", "bond_friction": 0.5, "bonded_contact": "excluded"}
        });
        lift_nested_bond(&mut old);
        let r: Readings = serde_json::from_value(old).unwrap();
        let expected = Readings {
            breaking_rule: StrainRule::Squared,
            angle_rule: AngleRule::Moment,
            hertz_prefactor: HertzPrefactor::Literal,
            friction: FrictionReading::Spring,
            compression_rule: CompressionReading::Friction,
            bond_friction: 0.5,
            bonded_contact: BondedContact::Excluded,
            ..Readings::default()
        };
        assert_eq!(r, expected);
        let calibration: Readings = serde_json::from_str(r#"{"breaking": "squared", "angle": "moment"}"#).unwrap();
        assert_eq!((calibration.breaking_rule, calibration.angle_rule), (StrainRule::Squared, AngleRule::Moment));
        // Written, they are the material file's names, and read back equal.
        let text = serde_json::to_string(&expected).unwrap();
        assert!(text.contains("\"breaking_rule\":\"squared\"") && text.contains("\"hertz_prefactor\""), "{text}");
        assert_eq!(serde_json::from_str::<Readings>(&text).unwrap(), expected);
        assert_eq!(serde_json::from_str::<Readings>("{}").unwrap(), Readings::default());
    }

    /// The Python keywords: every key of [`Readings`] names a reading, a bad
    /// value's message names its key, an unknown key is refused.
    #[test]
    fn readings_by_their_keys() {
        let other = Readings {
            breaking_rule: StrainRule::Squared,
            compression_rule: CompressionReading::Holds,
            bond_friction: 0.5,
            bonded_contact: BondedContact::Excluded,
            ..Readings::default()
        };
        let serde_json::Value::Object(all) = serde_json::to_value(other).unwrap() else { panic!() };
        assert_eq!(ReadingChoice::from_keys(&all).unwrap().over(Readings::default()), other);
        let one = |k: &str, v: serde_json::Value| ReadingChoice::from_keys(&[(k.to_owned(), v)].into_iter().collect());
        let c = one("compression_rule", "unaffected".into()).unwrap();
        assert_eq!(c, ReadingChoice { compression_rule: Some(CompressionReading::Unaffected), ..Default::default() });
        let e = one("bonded_contact", "glued".into()).unwrap_err();
        assert!(e.starts_with("invalid value \"glued\" for bonded_contact: unknown variant `glued`"), "{e}");
        let c = one("breaking_rule", "tension_only".into()).unwrap();
        assert_eq!(c.breaking_rule, Some(StrainRule::TensionOnly));
        let e = one("bond_friction", (-1.0).into()).unwrap_err();
        assert!(e.contains("bond_friction must be a finite number >= 0"), "{e}");
        let e = one("bond_friction", "high".into()).unwrap_err();
        assert!(e.starts_with("invalid value \"high\" for bond_friction: invalid type"), "{e}");
        let e = one("bond", 1.0.into()).unwrap_err();
        assert!(e.contains("unknown field `bond`"), "{e}");
    }
}
