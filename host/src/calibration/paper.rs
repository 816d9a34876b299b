//! \[W08\] Table 1 and the checks of docs/model.md, "Parameters" and "Checks".
//! The targets the calibration measures against, each named once.

/// Young's modulus \[Pa\] (+- 0.5e9).
pub const YOUNGS_MODULUS_PA: f64 = 7.4e9;
/// Poisson's ratio \[-\].
pub const POISSON_RATIO: f64 = 0.2;
/// Density \[kg/m^3\].
pub const DENSITY_KG_M3: f64 = 1920.0;
/// "System strength" sigma_c \[Pa\] (read as compressive: docs/model.md, "Readings").
pub const STRENGTH_PA: f64 = 1.1e8;
/// p-wave speed \[m/s\] (+- 100).
pub const P_WAVE_SPEED_M_S: f64 = 2210.0;
/// Contact time at 115 m/s \[s\].
pub const CONTACT_TIME_S: f64 = 31.4e-6;
/// Strain at the abrupt failure of the tensile test of \[C08\], Fig. 2
/// (+- 0.002 read off the figure) \[-\].
pub const TENSILE_FAILURE_STRAIN: f64 = 0.019;

#[cfg(test)]
mod tests {
    /// The default of keyword `name` in the stub's `def fit(` (the Python
    /// package's `.pyi`, which cannot import these constants).
    fn stub_default(stub: &str, name: &str) -> f64 {
        let fit = &stub[stub.find("def fit(").expect("the stub declares fit")..];
        let fit = &fit[..fit.find(')').expect("fit's signature closes")];
        let line = fit
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{name}:")))
            .unwrap_or_else(|| panic!("fit has no keyword {name}"));
        let value =
            line.split('=').nth(1).unwrap_or_else(|| panic!("{name} has no default")).trim().trim_end_matches(',');
        value.parse().unwrap_or_else(|e| panic!("{name}'s default `{value}`: {e}"))
    }

    #[test]
    fn the_python_stub_defaults_to_table_1s_targets() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/python/python/shatter/_shatter.pyi");
        let stub = std::fs::read_to_string(path).expect("the stub is readable");
        assert_eq!(stub_default(&stub, "youngs_modulus"), super::YOUNGS_MODULUS_PA);
        assert_eq!(stub_default(&stub, "poisson_ratio"), super::POISSON_RATIO);
    }
}
