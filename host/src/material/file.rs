//! Material files: the calibrated micro-parameters of a material, as
//! `shatter calibrate --fit` writes them and as `specimen`, `impact`,
//! `sweep` and `calibrate` take them (`--material FILE`).
//!
//! A material is what the reset specimen does not fix: the beams' Young's
//! modulus and Poisson ratio, their law, the threshold distributions
//! (scales and Weibull shape), and, where the file names them, the readings
//! the material was fitted under (the breaking rule's strain term and
//! angle, the contact law's damping reading, Hertz prefactor and friction
//! law: a
//! threshold scale fitted under one breaking rule is not the material under
//! another). A reading the file leaves out is the built-in default; a
//! command-line flag overrides the file. The geometry (packing, beam network, rest
//! lengths) is the specimen's; the reset makes it stress-free under any
//! material, so one specimen serves every material (docs/model.md,
//! "Specimen"). The file is JSON with SI units; unknown keys are refused so
//! that a misspelt key is an error, not a silent default.

use std::path::Path;

use serde::{Deserialize, Serialize};
use shatter_kernel::params::BeamMaterial;
use shatter_kernel::weibull::WeibullParams;

use super::{Material, Readings};

/// The material file's format version.
pub const FORMAT: u32 = 1;

/// A material: beam moduli, law and threshold distributions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    /// Format version ([`FORMAT`]).
    pub format: u32,
    /// The beams' material, the kernel's own type: each field under its
    /// key (`beam_modulus_pa`, `beam_poisson`, `beam_law`, ...; the serde
    /// names in `shatter_kernel::params::BeamMaterial`), a key left out the
    /// kernel's default. Not the beam diameter nor the stiffness scale: the
    /// specimen's and the preparation's.
    #[serde(flatten)]
    pub beam: BeamMaterial,
    /// Weibull scale of the strain thresholds eps_0 \[-\].
    pub eps_0: f64,
    /// Weibull scale of the angle thresholds theta_0 \[rad\].
    pub theta_0_rad: f64,
    /// Weibull shape k \[-\].
    pub weibull_shape: f64,
    /// The readings the material was fitted under, each key as
    /// [`Readings`] names it (`breaking_rule`, `angle_rule`, `damping`,
    /// `hertz_prefactor`, `friction`, `compression_rule`, `bond_friction`,
    /// `bonded_contact`); a key left out is the built-in default.
    #[serde(flatten)]
    pub readings: Readings,
}

impl Default for MaterialFile {
    /// The built-in defaults (the fit to Table 1, docs/calibration.md).
    fn default() -> Self {
        let w = WeibullParams::default();
        Self {
            format: FORMAT,
            beam: BeamMaterial::default(),
            eps_0: w.eps_0,
            theta_0_rad: w.theta_0,
            weibull_shape: w.shape,
            readings: Readings::default(),
        }
    }
}

impl MaterialFile {
    /// Checks every value; the message names the key that is wrong.
    pub fn validate(&self) -> Result<(), String> {
        if self.format != FORMAT {
            return Err(format!("format: this build reads material format {FORMAT}, got {}", self.format));
        }
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(format!("{name} must be positive, got {v}")) }
        };
        check_beams(&self.beam)?;
        positive("eps_0", self.eps_0)?;
        positive("theta_0_rad", self.theta_0_rad)?;
        positive("weibull_shape", self.weibull_shape)?;
        // A draw is scale (-ln u)^(1/k) with -ln u in [2^-53, 37] for u of
        // the generator's [2^-53, 1): both ends must stay finite and
        // positive, or the kernel later refuses an infinite threshold
        // under a name the file does not use.
        for (name, scale) in [("eps_0", self.eps_0), ("theta_0_rad", self.theta_0_rad)] {
            let inv = 1.0 / self.weibull_shape;
            let (lo, hi) = (scale * f64::EPSILON.powf(inv), scale * 37f64.powf(inv));
            if !(lo > 0.0 && hi.is_finite()) {
                return Err(format!(
                    "weibull_shape = {:?} is too small for {name} = {scale:?}: the thresholds drawn would reach \
                     {hi:e} and {lo:e} (shapes below about 0.05 spread them past the range of f64)",
                    self.weibull_shape
                ));
            }
        }
        self.readings.validate()?;
        Ok(())
    }

    /// Reads and checks the material file at `path`; the error is one line
    /// naming the file.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read material {}: {e}", path.display()))?;
        let not_one = |e: String| format!("{}: not a material file of this version ({e})", path.display());
        let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| not_one(e.to_string()))?;
        // A misspelt key is named first: with the readings flattened in,
        // serde would report a required key missing before the unknown one.
        let known = serde_json::to_value(Self::default()).map_err(|e| not_one(e.to_string()))?;
        if let (Some(keys), Some(known)) = (value.as_object(), known.as_object())
            && let Some(k) = keys.keys().find(|k| !known.contains_key(*k))
        {
            return Err(not_one(format!("unknown field `{k}`")));
        }
        let m: Self = serde_json::from_value(value).map_err(|e| not_one(e.to_string()))?;
        m.validate().map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(m)
    }

    /// Writes the file atomically.
    pub fn save(&self, path: &Path) -> Result<(), String> {
        let mut bytes = serde_json::to_vec_pretty(self).map_err(|e| e.to_string())?;
        bytes.push(b'\n');
        crate::files::write_atomic(path, &bytes).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// This material with `keys` set (each a key of the file with its value:
    /// a number, or a name with `_` read as `-`), checked as a loaded file
    /// is: how the Python package makes one (`shatter.Material(**keys)`),
    /// so that a parameter added to the file's types is a keyword without
    /// a binding to write. The message of a bad key names it.
    pub fn with_keys(&self, keys: &serde_json::Map<String, serde_json::Value>) -> Result<Self, String> {
        let serde_json::Value::Object(mut all) = serde_json::to_value(self).map_err(|e| e.to_string())? else {
            return Err("a material serialises to an object".into());
        };
        for (k, v) in keys {
            if k == "format" || !all.contains_key(k) {
                return Err(format!("unknown field `{k}` of a material file"));
            }
            let v = super::names::spelt(v);
            let mut one = all.clone();
            one.insert(k.clone(), v.clone());
            serde_json::from_value::<Self>(serde_json::Value::Object(one))
                .map_err(|e| format!("invalid value {v} for {k}: {e}"))?;
            all.insert(k.clone(), v);
        }
        let m: Self = serde_json::from_value(serde_json::Value::Object(all)).map_err(|e| e.to_string())?;
        m.validate()?;
        Ok(m)
    }

    /// This file with the readings `r`.
    pub fn with_readings(self, r: &Readings) -> Self {
        Self { readings: *r, ..self }
    }

    /// The threshold distributions.
    pub fn thresholds(&self) -> WeibullParams {
        WeibullParams { eps_0: self.eps_0, theta_0: self.theta_0_rad, shape: self.weibull_shape }
    }

    /// `base` with this file's beams (the particles and the beam diameter
    /// stay `base`'s).
    pub fn beams(&self, base: Material) -> Material {
        Material { beam: self.beam, ..base }
    }
}

/// Checks the beams' material; the message names the file's key
/// (`beam_modulus_pa`, ...), which a specimen's parameters prefix with
/// `material.`. The one check of a beam material parameter's range.
pub fn check_beams(b: &BeamMaterial) -> Result<(), String> {
    let e = b.youngs_modulus;
    if !(e.is_finite() && e > 0.0) {
        return Err(format!("beam_modulus_pa must be positive, got {e}"));
    }
    if !(b.poisson_ratio > -1.0 && b.poisson_ratio < 0.5) {
        return Err(format!("beam_poisson must be in (-1, 0.5), got {}", b.poisson_ratio));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{DampingReading, FrictionReading};
    use shatter_kernel::params::StrainRule;

    #[test]
    fn round_trip_and_named_errors() {
        let dir = std::env::temp_dir().join(format!("shatter-material-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.json");
        let m = MaterialFile {
            beam: BeamMaterial { youngs_modulus: 7.1e9, ..BeamMaterial::default() },
            ..MaterialFile::default()
        };
        m.save(&path).unwrap();
        assert_eq!(MaterialFile::load(&path).unwrap(), m);
        std::fs::write(
            &path,
            serde_json::to_string(&MaterialFile { beam: BeamMaterial { poisson_ratio: 0.7, ..m.beam }, ..m }).unwrap(),
        )
        .unwrap();
        let e = MaterialFile::load(&path).unwrap_err();
        assert!(e.contains("beam_poisson must be in (-1, 0.5)") && !e.contains('\n'), "{e}");
        // A misspelt key is named, not the key it leaves missing
        // (tests/bad_input/impact-material-unknown-key.case).
        std::fs::write(&path, r#"{"format": 1, "beam_modulus": 6e9}"#).unwrap();
        let e = MaterialFile::load(&path).unwrap_err();
        assert!(e.contains("not a material file") && e.contains("unknown field `beam_modulus`"), "{e}");
        // The readings: absent in older files, then the defaults; named,
        // they travel with the material and a misspelt one is an error.
        std::fs::write(
            &path,
            r#"{"format": 1, "beam_modulus_pa": 7.1e9, "beam_poisson": 0.2, "beam_law": "timoshenko",
            "eps_0": 0.04, "theta_0_rad": 0.1, "weibull_shape": 3}"#,
        )
        .unwrap();
        assert_eq!(MaterialFile::load(&path).unwrap().readings, Readings::default());
        let named = m.with_readings(&Readings {
            breaking_rule: StrainRule::Squared,
            damping: DampingReading::Ratio,
            friction: FrictionReading::Spring,
            ..Readings::default()
        });
        named.save(&path).unwrap();
        let back = MaterialFile::load(&path).unwrap();
        assert_eq!(back, named);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\"breaking_rule\": \"squared\"") && !text.contains("bond\""), "{text}");
        std::fs::write(&path, text.replace("\"ratio\"", "\"ratios\"")).unwrap();
        assert!(MaterialFile::load(&path).unwrap_err().contains("not a material file"));
        std::fs::write(&path, text.replace("\"damping\"", "\"dampig\"")).unwrap();
        let e = MaterialFile::load(&path).unwrap_err();
        assert!(e.contains("unknown field `dampig`"), "{e}");
        let negative = named.with_readings(&Readings { bond_friction: -1.0, ..named.readings });
        std::fs::write(&path, serde_json::to_string(&negative).unwrap()).unwrap();
        let e = MaterialFile::load(&path).unwrap_err();
        assert!(e.contains("bond_friction must be a finite number >= 0"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
