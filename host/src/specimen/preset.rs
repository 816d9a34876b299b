//! The built-in specimens and how a command chooses its specimen: the
//! [`Preset`]s, the sphere of a given diameter ([`sphere_params`]), the
//! specimen cache ([`generate_cached`]), the impact speed a specimen gets
//! when none is given ([`default_velocity`]), and the flags
//! `--specimen/--preset/--diameter` that `shatter impact` and `shatter
//! sweep` share ([`SpecimenChoice`]).

use std::path::PathBuf;

use clap::ValueEnum;
use serde::{Deserialize, Serialize};

use super::{Error, Shape, Specimen, SpecimenParams, cache};
use crate::units;

/// The built-in specimens, [`SpecimenParams::small`] and
/// [`SpecimenParams::paper`]. The variants' doc comments are their `--help`
/// text, so they hold no links.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// An 8 mm sphere from a 15 x 15 x 15 lattice (about 2,400 particles).
    // `small`: the name `shatter specimen` gave it before there was one
    // enum.
    #[default]
    #[value(alias = "small")]
    Default,
    /// The paper's 16 mm sphere from a 30 x 30 x 30 lattice (about 21,000
    /// particles: 21,111 for seed 1).
    Paper,
}

/// Impact speed when none is given \[m/s\], unless the specimen is the
/// default preset's (see [`default_velocity`]): the paper's central
/// velocity.
pub const DEFAULT_VELOCITY: f64 = 120.0;

/// Impact speed of the default preset's 8 mm sphere when none is given
/// \[m/s\]: a velocity that fragments it under the calibrated defaults
/// (`docs/calibration.md`). In `shatter sweep --velocities 120:240:40`
/// (seed 1) its largest fragment held 0.71, 0.56, 0.32 and 0.10 of the mass
/// at 120, 160, 200 and 240 m/s; smaller spheres need faster impacts to
/// fragment (the paper's size effect).
pub const DEFAULT_PRESET_VELOCITY: f64 = 200.0;

impl Preset {
    /// Impact speed when none is given \[m/s\]: [`DEFAULT_PRESET_VELOCITY`]
    /// for the default 8 mm sphere, [`DEFAULT_VELOCITY`] for the paper's.
    pub fn default_velocity(self) -> f64 {
        match self {
            Self::Default => DEFAULT_PRESET_VELOCITY,
            Self::Paper => DEFAULT_VELOCITY,
        }
    }

    /// The specimen parameters.
    pub fn params(self) -> SpecimenParams {
        match self {
            Self::Default => SpecimenParams::small(),
            Self::Paper => SpecimenParams::paper(),
        }
    }
}

/// Impact speed when none is given \[m/s\], the one rule every command and
/// document follows: the preset's ([`Preset::default_velocity`]) when the
/// specimen is a preset's, else [`DEFAULT_VELOCITY`] (a specimen file or a
/// sphere of `--diameter`).
pub fn default_velocity(preset: Option<Preset>) -> f64 {
    preset.map_or(DEFAULT_VELOCITY, Preset::default_velocity)
}

/// Lattice sites per axis of the cluster that `shape` is cut from, for
/// particles of D_max `d_max` \[m\]: the one rule of every generated
/// specimen whose lattice is not given. The paper's 30 sites per 16 mm at
/// D_max = 0.5 mm, scaled to the diameter of the sphere about the shape (a
/// sphere's diameter, a bar's diagonal: the compacted cluster is round) and
/// to D_max, at least 4. The paper's sphere gets its 30, the default 8 mm
/// sphere 15, a 4 mm sphere 8 (512 sites for its ~250 particles instead of
/// the paper's 27,000).
pub fn lattice_for(shape: &Shape, d_max: f64) -> [u32; 3] {
    let paper = SpecimenParams::paper();
    let across = match *shape {
        Shape::Sphere { diameter } => diameter,
        Shape::Bar { size } => size.iter().map(|l| l * l).sum::<f64>().sqrt(),
    };
    // (x / x is exactly 1, so the paper's D_max keeps the bits of 30 D / 16 mm.)
    let sites = 30.0 * across / 0.016 * (paper.d_max / d_max);
    [(sites.ceil() as u32).max(4); 3]
}

/// Parameters of a generated sphere of diameter `d` \[m\]: the paper's
/// recipe with the lattice scaled to the diameter ([`lattice_for`]).
pub fn sphere_params(d: f64) -> SpecimenParams {
    let paper = SpecimenParams::paper();
    let shape = Shape::Sphere { diameter: d };
    SpecimenParams { lattice: lattice_for(&shape, paper.d_max), shape, ..paper }
}

/// The specimen of `params`, from the specimen cache when one can be named
/// ([`cache::default_dir`]), else generated here.
pub fn generate_cached(params: &SpecimenParams) -> Result<Specimen, Error> {
    match cache::default_dir() {
        Some(dir) => cache::load_or_generate(params, &dir),
        None => super::generate(params),
    }
}

/// The specimen flags of `shatter impact` and `shatter sweep`: a file, a
/// preset, or a sphere of a diameter. The fields' doc comments are their
/// `--help` text.
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct SpecimenChoice {
    /// A specimen file (`.shs`, from `shatter specimen`); a seed redraws its
    /// thresholds. Default: the preset's specimen.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["preset", "diameter"])]
    pub specimen: Option<PathBuf>,
    /// The built-in specimen: `default` (8 mm, fast) or `paper` (16 mm);
    /// generated once, then cached.
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Diameter of a generated sphere, e.g. `12mm` (the lattice is scaled
    /// from the paper's 30 sites per 16 mm).
    #[arg(long, allow_hyphen_values = true, value_name = "LENGTH", value_parser = units::positive_length)]
    pub diameter: Option<f64>,
}

impl SpecimenChoice {
    /// The preset whose specimen this is (`None`: a file or a sphere of
    /// `--diameter`; without flags, [`Preset::Default`]).
    pub fn preset(&self) -> Option<Preset> {
        (self.specimen.is_none() && self.diameter.is_none()).then(|| self.preset.unwrap_or_default())
    }

    /// Impact speed when none is given \[m/s\] ([`default_velocity`]).
    pub fn default_velocity(&self) -> f64 {
        default_velocity(self.preset())
    }

    /// The recipe of the generated specimen (with `--specimen` there is
    /// none: the file's own): the sphere of `--diameter`, else the preset's.
    pub fn recipe(&self) -> SpecimenParams {
        match self.diameter {
            Some(d) => sphere_params(d),
            None => self.preset.unwrap_or_default().params(),
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::{Parser, ValueEnum};

    use super::*;

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        choice: SpecimenChoice,
    }

    fn choice(args: &[&str]) -> SpecimenChoice {
        Cmd::try_parse_from(std::iter::once("cmd").chain(args.iter().copied())).expect("the flags parse").choice
    }

    #[test]
    fn presets_keep_their_names() {
        assert_eq!(Preset::from_str("small", false), Ok(Preset::Default));
        assert_eq!(Preset::from_str("default", false), Ok(Preset::Default));
        assert_eq!(serde_json::to_string(&Preset::Default).unwrap(), "\"default\"");
        assert_eq!(serde_json::to_string(&Preset::Paper).unwrap(), "\"paper\"");
    }

    #[test]
    fn the_lattice_follows_the_shape() {
        assert_eq!(sphere_params(0.016), SpecimenParams::paper());
        assert_eq!(sphere_params(0.008), SpecimenParams::small());
        assert_eq!(sphere_params(0.004).lattice, [8; 3]);
        assert_eq!(lattice_for(&Shape::PAPER, 2.5e-4), [60; 3]);
        // The bar's diagonal, 19.6 mm: 37 sites, the calibration bar's.
        assert_eq!(lattice_for(&Shape::BAR, 5e-4), [37; 3]);
    }

    #[test]
    fn one_rule_for_the_default_velocity() {
        assert_eq!(choice(&[]).default_velocity(), DEFAULT_PRESET_VELOCITY);
        assert_eq!(choice(&["--preset", "paper"]).default_velocity(), DEFAULT_VELOCITY);
        assert_eq!(choice(&["--diameter", "6mm"]).default_velocity(), DEFAULT_VELOCITY);
        assert_eq!(choice(&["--preset", "default", "--diameter", "6mm"]).preset(), None);
        assert_eq!(choice(&["--specimen", "x.shs"]).default_velocity(), DEFAULT_VELOCITY);
        assert!(Cmd::try_parse_from(["cmd", "--specimen", "x.shs", "--diameter", "6mm"]).is_err());
    }
}
