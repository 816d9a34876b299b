//! Every default a user can set, read from its one definition, as one table:
//! `shatter defaults` prints it (Markdown, or JSON with `--json`), and
//! docs/model.md, "Parameters", is this table (a test holds the page to it),
//! so that no default is written down twice.
//!
//! Each row names where its value lives (the kernel's parameter types, the
//! material, the readings, the specimen recipe, the calibration targets) by
//! reading it there; the notes say what the value is and why.

use serde::Serialize;
use shatter_kernel::Model;
use shatter_kernel::params::{BeamParams, ContactParams, PlateParams};
use shatter_kernel::weibull::WeibullParams;

use crate::calibration::paper;
use crate::material::names::serde_name as name;
use crate::material::{DampingReading, Readings};
use crate::specimen::SpecimenParams;
use crate::specimen::preset::{DEFAULT_PRESET_VELOCITY, DEFAULT_VELOCITY};

/// One default: what it is, its value with units, and where a user sets it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Default {
    /// The group: particle, beam, breaking, contact, plate, system, target.
    pub group: &'static str,
    /// The symbol of docs/model.md (or a short name).
    pub symbol: &'static str,
    /// The value, with its SI unit.
    pub value: String,
    /// Where a user sets it: a flag, a material-file key, or "-" (fixed).
    pub set_by: &'static str,
    /// What it is and why this value.
    pub note: &'static str,
}

/// A number in the table's style (and the help texts'): four significant digits, trailing zeros
/// dropped, in exponent form outside 1e-3..1e4.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e4).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    } else {
        let s = format!("{x:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
        format!("{m}e{e}")
    }
}

/// Every default, in the order of the table (one row a line: the table is
/// read as a table).
#[rustfmt::skip]
pub fn all() -> Vec<Default> {
    let (paper_sphere, small) = (SpecimenParams::paper(), SpecimenParams::small());
    let material = paper_sphere.material;
    let (beam, contact, plate) = (BeamParams::default(), ContactParams::default(), PlateParams::default());
    let (weibull, model) = (WeibullParams::default(), Model::default());
    let readings = Readings::default();
    let diameter = |s: &SpecimenParams| match s.shape {
        crate::specimen::Shape::Sphere { diameter } => num(diameter) + " m",
        other => format!("{other:?}"),
    };
    let d = |group, symbol, value: String, set_by, note| Default { group, symbol, value, set_by, note };
    let gamma = match readings.damping {
        DampingReading::Rate => "1/s (rates)",
        DampingReading::Ratio => "(ratios)",
    };
    vec![
        d("particle", "E_p", num(material.particle_modulus) + " Pa", "-", "Hertz contact modulus (Table 1)"),
        d("particle", "nu_p", num(material.particle_poisson), "-", "not given by [W08] (\"Readings\")"),
        d("particle", "rho_p", num(material.density) + " kg/m^3", "-", "Table 1"),
        d("particle", "D_max", num(paper_sphere.d_max) + " m", "`--d-max`", "[W08]'s D_1, read as the larger diameter (\"Specimen\")"),
        d("particle", "D_min/D_max", num(paper_sphere.size_ratio), "-", "two sizes in equal numbers (\"Specimen\")"),
        d("particle", "lattice spacing", num(crate::specimen::DEFAULT_SPACING) + " D_max", "`--spacing`", "the recipe's initial cubic lattice (\"Specimen\")"),
        d("beam", "E_b", num(beam.material.youngs_modulus) + " Pa", "material file `beam_modulus_pa`", "Table 1's; with nu_b the fit to Table 1's E and nu (docs/calibration.md)"),
        d("beam", "nu_b", num(beam.material.poisson_ratio), "material file `beam_poisson`", "sets G_b = E_b/(2 (1 + nu_b)) (\"Beam\")"),
        d("beam", "law", name(&beam.material.law), "material file `beam_law`, `calibrate --beam-law`", "shear-flexible: the beams are stubby, l0/D_b ~ 1.05 (\"Beam\")"),
        d("beam", "D_b", num(material.beam_diameter) + " m", "`--beam-diameter` (follows `--d-max`)", "A = pi D_b^2/4, I = pi D_b^4/64, J = pi D_b^4/32"),
        d("beam", "l0", "per beam".into(), "-", "each beam's rest length from the specimen (\"Specimen\")"),
        d("beam", "longest beam", paper_sphere.beam_cutoff.map_or("every Delaunay edge".into(), |c| num(c) + " D_max"), "`--max-beam-length`", "Delaunay edges up to this length become beams: a mean coordination 2 N_b/N_p of 12.37 against the paper's 12.35 (\"Specimen\")"),
        d("beam", "eps_0", num(weibull.eps_0), "material file `eps_0`", "Weibull scale of the strain threshold, fitted to [C08]'s tensile failure at 0.019 (docs/calibration.md)"),
        d("beam", "theta_0", format!("{} rad ({} deg)", num(weibull.theta_0), num(weibull.theta_0.to_degrees())), "material file `theta_0_rad`", "Weibull scale of the angle threshold, in the printed ratio to eps_0 (0.02 : 3 deg)"),
        d("beam", "k", num(weibull.shape), "material file `weibull_shape`, `calibrate --weibull-shape`", "Weibull shape (\"Breaking\")"),
        d("breaking", "strain term", name(&readings.breaking_rule), "`--breaking-rule`", "only stretching counts in Eq. 5 (\"Breaking\")"),
        d("breaking", "angle term", name(&readings.angle_rule), "`--angle-rule`", "the larger end-bending angle (\"Breaking\")"),
        d("breaking", "compression", name(&readings.compression_rule), "`--compression-rule`", "Mohr-Coulomb bond: the angle threshold rises with the beam's compression (\"Breaking\", docs/envelope.md)"),
        d("breaking", "mu_b", num(readings.bond_friction), "`--bond-friction`", "from the bar's triaxial envelope (docs/envelope.md)"),
        d("contact", "mu", num(contact.friction), "-", "Coulomb friction (Table 1)"),
        d("contact", "gamma_n, gamma_t", format!("{}, {} {gamma}", num(shatter_kernel::params::TABLE_DAMPING.0), num(shatter_kernel::params::TABLE_DAMPING.1)), "`--damping`", "Table 1's numbers, read as rates per reduced mass: practically elastic contacts (\"Contacts\")"),
        d("contact", "damping reading", name(&readings.damping), "`--damping`", "how gamma_n, gamma_t are read (\"Contacts\")"),
        d("contact", "Hertz prefactor", name(&readings.hertz_prefactor), "`--hertz-prefactor`", "the standard E* of two spheres (\"Contacts\")"),
        d("contact", "tangential law", name(&readings.friction), "`--friction`", "history-free; `spring` is the Cundall-Strack law (\"Contacts\")"),
        d("contact", "bonded pairs", name(&readings.bonded_contact), "`--bonded-contact`", "overlapping bonded particles in Hertz contact, xi0 subtracted (\"Contacts\")"),
        d("plate", "E_w", num(plate.youngs_modulus) + " Pa", "-", "Table 1"),
        d("plate", "nu_w", num(plate.poisson_ratio), "-", "not given by [W08]"),
        d("system", "dt", num(model.dt) + " s", "`--dt`", "checked against omega_max dt <= 0.25 at start (\"Time step\")"),
        d("system", "Gear c_0", num(model.gear_c0), "-", "3/16 for velocity-dependent forces (\"Integrator\")"),
        d("system", "skin", num(model.skin) + " R_max", "-", "neighbour-list margin, a fraction of the largest radius"),
        d("system", "D (paper)", diameter(&paper_sphere), "`--preset paper`", "the paper's sphere"),
        d("system", "D (default)", diameter(&small), "`--preset default`", "the built-in small sphere"),
        d("system", "v (paper)", num(DEFAULT_VELOCITY) + " m/s", "`--velocity`", "the paper's central velocity"),
        d("system", "v (default)", num(DEFAULT_PRESET_VELOCITY) + " m/s", "`--velocity`", "fragments the small sphere"),
        d("target", "E", num(paper::YOUNGS_MODULUS_PA) + " Pa", "`calibrate --target-youngs-modulus`", "Table 1 (+- 0.5e9)"),
        d("target", "nu", num(paper::POISSON_RATIO), "`calibrate --target-poisson-ratio`", "Table 1"),
        d("target", "rho", num(paper::DENSITY_KG_M3) + " kg/m^3", "-", "Table 1"),
        d("target", "p-wave speed", num(paper::P_WAVE_SPEED_M_S) + " m/s", "-", "Table 1 (+- 100)"),
        d("target", "tensile failure strain", num(paper::TENSILE_FAILURE_STRAIN), "`calibrate --target-tensile-strain`", "[C08] Fig. 2 (+- 0.002)"),
        d("target", "sigma_c", num(paper::STRENGTH_PA) + " Pa", "`calibrate --target-strength`", "Table 1's system strength (\"Readings\")"),
        d("target", "contact time", num(paper::CONTACT_TIME_S) + " s", "-", "at 115 m/s"),
    ]
}

/// The table in Markdown, as docs/model.md, "Parameters", holds it.
pub fn markdown() -> String {
    let mut out = String::from("| group | symbol | default | set by | note |\n|---|---|---|---|---|\n");
    for r in all() {
        out += &format!("| {} | {} | {} | {} | {} |\n", r.group, r.symbol, r.value, r.set_by, r.note);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_short_and_exact_enough() {
        assert_eq!(num(3.0e9), "3e9");
        assert_eq!(num(0.2), "0.2");
        assert_eq!(num(1.0e-8), "1e-8");
        assert_eq!(num(0.04068934837136895), "0.04069");
        assert_eq!(num(3000.0), "3000");
        assert_eq!(num(5.0e-4), "5e-4");
        assert_eq!(num(120.0), "120");
        assert_eq!(num(31.4e-6), "3.14e-5");
    }

    #[test]
    fn the_table_reads_the_definitions() {
        let rows = all();
        let value = |s: &str| rows.iter().find(|r| r.symbol == s).map(|r| r.value.clone()).unwrap();
        assert_eq!(value("E_b"), format!("{} Pa", num(BeamParams::default().material.youngs_modulus)));
        assert_eq!(value("mu_b"), num(shatter_kernel::params::BOND_FRICTION));
        assert_eq!(value("compression"), name(&Readings::default().compression_rule));
        assert_eq!(value("law"), name(&BeamParams::default().material.law));
        assert!(markdown().lines().count() == rows.len() + 2);
    }
}
