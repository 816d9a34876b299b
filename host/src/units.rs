//! Physical quantities on the command line: `16mm`, `0.5mm`, `120m/s`,
//! `16x8x8mm`, `2ms`, parsed into SI values (metres, metres per second,
//! seconds). A number must carry its unit; the parse errors are one-line
//! messages that name the input and say what was expected.

use std::fmt;

/// Why a quantity could not be parsed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnitError(String);

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UnitError {}

/// A kind of physical quantity and its accepted units, each with the power
/// of ten that converts it to SI.
struct Dimension {
    name: &'static str,
    example: &'static str,
    units: &'static [(&'static str, i32)],
}

const LENGTH: Dimension = Dimension {
    name: "length",
    example: "16mm",
    units: &[("m", 0), ("cm", -2), ("mm", -3), ("um", -6), ("µm", -6), ("nm", -9)],
};

const SPEED: Dimension =
    Dimension { name: "speed", example: "120m/s", units: &[("m/s", 0), ("km/s", 3), ("cm/s", -2), ("mm/s", -3)] };

const TIME: Dimension =
    Dimension { name: "time", example: "2ms", units: &[("s", 0), ("ms", -3), ("us", -6), ("µs", -6), ("ns", -9)] };

const PRESSURE: Dimension =
    Dimension { name: "pressure", example: "7.4GPa", units: &[("Pa", 0), ("kPa", 3), ("MPa", 6), ("GPa", 9)] };

/// A positive pressure or modulus such as `7.4GPa` or `110MPa`, in pascals
/// \[Pa\].
pub fn positive_pressure(text: &str) -> Result<f64, UnitError> {
    let v = parse(text, &PRESSURE)?;
    positive(text, v, "pressure")
}

/// Splits `text` into its number and unit and converts it to SI.
fn parse(text: &str, dim: &Dimension) -> Result<f64, UnitError> {
    let t = text.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '+' | '-' | 'e' | 'E'))).unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let unit = unit.trim();
    let bad = || {
        UnitError(format!(
            "invalid {} `{text}`: expected a number with a unit ({}), e.g. `{}`",
            dim.name,
            dim.units.iter().map(|u| u.0).collect::<Vec<_>>().join(", "),
            dim.example
        ))
    };
    let lower = t.trim_start_matches(['+', '-']).to_ascii_lowercase();
    if lower.starts_with("nan") || lower.starts_with("inf") {
        return Err(UnitError(format!("{} `{text}` is not finite", dim.name)));
    }
    let _: f64 = number.parse().map_err(|_| bad())?;
    if unit.is_empty() {
        return Err(UnitError(format!("{} `{text}` has no unit: write e.g. `{}`", dim.name, dim.example)));
    }
    let power = dim.units.iter().find(|u| u.0 == unit).map(|u| u.1).ok_or_else(bad)?;
    // Shift the decimal exponent and parse once, so that `10um` is exactly
    // the double nearest to 1e-5 (10 * 1e-6 would be 9.999999999999999e-6).
    let (mantissa, exponent) = match number.find(['e', 'E']) {
        Some(k) => (&number[..k], number[k + 1..].parse::<i32>().map_err(|_| bad())?),
        None => (number, 0),
    };
    let si: f64 = format!("{mantissa}e{}", exponent.saturating_add(power)).parse().map_err(|_| bad())?;
    if !si.is_finite() {
        return Err(UnitError(format!("{} `{text}` is not finite", dim.name)));
    }
    Ok(si)
}

fn positive(text: &str, value: f64, name: &str) -> Result<f64, UnitError> {
    if value > 0.0 { Ok(value) } else { Err(UnitError(format!("{name} must be positive, got `{text}`"))) }
}

fn non_negative(text: &str, value: f64, name: &str) -> Result<f64, UnitError> {
    if value >= 0.0 { Ok(value) } else { Err(UnitError(format!("{name} must not be negative, got `{text}`"))) }
}

/// A pressure that is not negative, such as `50MPa`, in pascals \[Pa\]; a
/// bare `0` is zero in any unit.
pub fn non_negative_pressure(text: &str) -> Result<f64, UnitError> {
    if text.trim().parse::<f64>() == Ok(0.0) {
        return Ok(0.0);
    }
    non_negative(text, parse(text, &PRESSURE)?, "pressure")
}

/// A length such as `16mm` or `0.5 mm`, in metres \[m\]; any sign.
pub fn length(text: &str) -> Result<f64, UnitError> {
    parse(text, &LENGTH)
}

/// A positive length \[m\].
pub fn positive_length(text: &str) -> Result<f64, UnitError> {
    positive(text, length(text)?, "length")
}

/// A speed such as `120m/s`, in metres per second \[m/s\]; any sign.
pub fn speed(text: &str) -> Result<f64, UnitError> {
    parse(text, &SPEED)
}

/// A speed that is not negative \[m/s\].
pub fn non_negative_speed(text: &str) -> Result<f64, UnitError> {
    non_negative(text, speed(text)?, "speed")
}

/// A time such as `2ms` or `10us`, in seconds \[s\]; any sign.
pub fn time(text: &str) -> Result<f64, UnitError> {
    parse(text, &TIME)
}

/// A positive time \[s\].
pub fn positive_time(text: &str) -> Result<f64, UnitError> {
    positive(text, time(text)?, "time")
}

/// A time that is not negative \[s\].
pub fn non_negative_time(text: &str) -> Result<f64, UnitError> {
    non_negative(text, time(text)?, "time")
}

/// A box size `LxWxH` such as `16x8x8mm` (the unit after the last number
/// applies to all three) or `16mmx8mmx8mm`, in metres \[m\]; every edge
/// positive.
pub fn size3(text: &str) -> Result<[f64; 3], UnitError> {
    let parts: Vec<&str> = text.trim().split(['x', 'X', '×']).collect();
    if parts.len() != 3 {
        return Err(UnitError(format!("invalid size `{text}`: expected three lengths `LxWxH`, e.g. `16x8x8mm`")));
    }
    let last = parts[2].trim();
    let unit_start = last
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '+' | '-' | 'e' | 'E')))
        .ok_or_else(|| UnitError(format!("size `{text}` has no unit: write e.g. `16x8x8mm`")))?;
    let unit = &last[unit_start..];
    let mut out = [0.0; 3];
    for (k, part) in parts.iter().enumerate() {
        let p = part.trim();
        let has_unit = p.chars().any(|c| c.is_alphabetic() || c == 'µ');
        let with_unit = if has_unit { p.to_string() } else { format!("{p}{unit}") };
        let v = length(&with_unit).map_err(|_| {
            UnitError(format!("invalid size `{text}`: `{p}` is not a length; expected `LxWxH`, e.g. `16x8x8mm`"))
        })?;
        out[k] = positive(text, v, "every edge of a size")?;
    }
    Ok(out)
}

/// A lattice size: `30` (a cube) or `30x20x10`, each at least 2.
pub fn lattice(text: &str) -> Result<[u32; 3], UnitError> {
    let bad = || UnitError(format!("invalid lattice `{text}`: expected `N` or `NxNxN` with N >= 2, e.g. `30x30x30`"));
    let parts: Vec<&str> = text.trim().split(['x', 'X']).collect();
    let nums: Vec<u32> = parts.iter().map(|p| p.trim().parse::<u32>().map_err(|_| bad())).collect::<Result<_, _>>()?;
    let n = match nums.as_slice() {
        [n] => [*n; 3],
        [a, b, c] => [*a, *b, *c],
        _ => return Err(bad()),
    };
    if n.iter().any(|&k| k < 2) {
        return Err(bad());
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_in_si() {
        assert_eq!(length("16mm").unwrap(), 0.016);
        assert_eq!(length("0.5mm").unwrap(), 0.0005);
        assert_eq!(length("0.5 mm").unwrap(), 0.0005);
        assert_eq!(length("2m").unwrap(), 2.0);
        assert_eq!(length("1.5cm").unwrap(), 0.015);
        assert_eq!(length("250um").unwrap(), 2.5e-4);
        assert_eq!(length("250µm").unwrap(), 2.5e-4);
        assert_eq!(length("5e-1mm").unwrap(), 5e-4);
        assert_eq!(length("-3mm").unwrap(), -0.003);
    }

    #[test]
    fn speeds_and_times_in_si() {
        assert_eq!(speed("120m/s").unwrap(), 120.0);
        assert_eq!(speed("1.2km/s").unwrap(), 1200.0);
        assert_eq!(speed("500mm/s").unwrap(), 0.5);
        assert_eq!(time("2ms").unwrap(), 0.002);
        assert_eq!(time("10us").unwrap(), 1e-5);
        assert_eq!(length("10um").unwrap(), 1e-5);
        assert_eq!(length("0.3mm").unwrap(), 3e-4);
        assert_eq!(length("2.5e2um").unwrap(), 2.5e-4);
        assert_eq!(time("1s").unwrap(), 1.0);
    }

    #[test]
    fn sizes_in_si() {
        assert_eq!(size3("16x8x8mm").unwrap(), [0.016, 0.008, 0.008]);
        assert_eq!(size3("16mmx8mmx8mm").unwrap(), [0.016, 0.008, 0.008]);
        assert_eq!(size3("1cmx8x8mm").unwrap(), [0.01, 0.008, 0.008]);
        assert_eq!(lattice("30").unwrap(), [30, 30, 30]);
        assert_eq!(lattice("30x20x10").unwrap(), [30, 20, 10]);
    }

    #[test]
    fn bad_input_is_refused_with_a_message() {
        assert_eq!(
            length("abc").unwrap_err().to_string(),
            "invalid length `abc`: expected a number with a unit (m, cm, mm, um, µm, nm), e.g. `16mm`"
        );
        assert_eq!(length("16").unwrap_err().to_string(), "length `16` has no unit: write e.g. `16mm`");
        assert!(length("16furlong").unwrap_err().to_string().starts_with("invalid length `16furlong`"));
        assert!(length("").is_err());
        assert!(length("mm").is_err());
        assert!(length("1..2mm").is_err());
        assert_eq!(positive_length("-3mm").unwrap_err().to_string(), "length must be positive, got `-3mm`");
        assert_eq!(positive_length("0mm").unwrap_err().to_string(), "length must be positive, got `0mm`");
        assert!(speed("120mm").is_err());
        assert!(speed("120").is_err());
        assert!(non_negative_speed("-1m/s").is_err());
        assert!(time("5").is_err());
        assert!(length("1e999mm").unwrap_err().to_string().contains("not finite"));
        for text in ["NaNmm", "-infmm", "inf", "+NaN m/s"] {
            assert!(length(text).unwrap_err().to_string().contains("not finite"), "{text}");
        }
        assert!(size3("16x8mm").is_err());
        assert!(size3("16x8x8").is_err());
        assert!(size3("16x-8x8mm").unwrap_err().to_string().contains("must be positive"));
        assert!(size3("16xax8mm").is_err());
        assert!(lattice("1").is_err());
        assert!(lattice("30x30").is_err());
        assert!(lattice("-5").is_err());
    }

    #[test]
    fn messages_are_one_line() {
        for e in [length("abc"), length("7"), positive_length("-1mm")] {
            assert!(!e.unwrap_err().to_string().contains('\n'));
        }
    }
}
