//! Flags take units and store SI (`shatter_host::units`): good input in
//! every accepted unit, bad input refused with a one-line message naming it.

use shatter_host::units::{lattice, length, non_negative_speed, positive_length, positive_time, size3, speed, time};

#[test]
fn good_input_is_stored_in_si() {
    assert_eq!(positive_length("16mm"), Ok(0.016));
    assert_eq!(positive_length("0.5mm"), Ok(5e-4));
    assert_eq!(length("8.5 mm"), Ok(0.0085));
    assert_eq!(length("1.6cm"), Ok(0.016));
    assert_eq!(length("475um"), Ok(4.75e-4));
    assert_eq!(speed("120m/s"), Ok(120.0));
    assert_eq!(non_negative_speed("0m/s"), Ok(0.0));
    assert_eq!(time("0.3ms"), Ok(3e-4));
    assert_eq!(positive_time("10us"), Ok(1e-5));
    assert_eq!(size3("16x8x8mm"), Ok([0.016, 0.008, 0.008]));
    assert_eq!(lattice("30"), Ok([30, 30, 30]));
}

#[test]
fn bad_input_is_refused_with_one_line() {
    let cases: [(Result<f64, _>, &str); 7] = [
        (positive_length("-3mm"), "length must be positive, got `-3mm`"),
        (
            positive_length("abc"),
            "invalid length `abc`: expected a number with a unit (m, cm, mm, um, µm, nm), e.g. `16mm`",
        ),
        (positive_length("16"), "length `16` has no unit: write e.g. `16mm`"),
        (
            positive_length("16 parsecs"),
            "invalid length `16 parsecs`: expected a number with a unit (m, cm, mm, um, µm, nm), e.g. `16mm`",
        ),
        (speed("120mm"), "invalid speed `120mm`: expected a number with a unit (m/s, km/s, cm/s, mm/s), e.g. `120m/s`"),
        (non_negative_speed("-1m/s"), "speed must not be negative, got `-1m/s`"),
        (positive_time("0s"), "time must be positive, got `0s`"),
    ];
    for (result, message) in cases {
        let e = result.expect_err(message).to_string();
        assert_eq!(e, message);
        assert!(!e.contains('\n'));
    }
    assert!(size3("16x8mm").unwrap_err().to_string().contains("expected three lengths"));
    assert!(size3("0x8x8mm").unwrap_err().to_string().contains("must be positive"));
    assert!(lattice("1x30x30").unwrap_err().to_string().contains("N >= 2"));
}
