//! The number format of the vendor `.def` file: `-2.14964461326599E+0000`.
//!
//! A sign or a space, 15 significant digits (one digit, `.`, 14 digits), `E`, the exponent's
//! sign and four exponent digits. This is what the vendor's Windows program writes; 15 digits
//! are less than an f64 needs (17) but far more than a float32 needs (9), and the instrument
//! stores float32.

/// Writes `value` in the vendor layout, e.g. `K2x`'s ` -9.33269984670915E-0005` (without the
/// key). `None` for NaN and ±infinity, which the format cannot express.
///
/// Negative zero is written `-0.00000000000000E+0000` so that it reads back as negative zero.
/// Rounding to 15 digits may carry into the exponent (9.999999999999999 → `1.0…E+0001`); the
/// digits come from Rust's exactly rounded `{:.14e}` formatting, which handles that and
/// subnormals.
pub fn format_vendor_number(value: f64) -> Option<String> {
    if !value.is_finite() {
        return None;
    }
    let sign = if value.is_sign_negative() { '-' } else { ' ' };
    // `{:.14e}` of a non-negative finite number is `d.dddddddddddddde<exp>`, exp like `0`,
    // `-5`, `308`.
    let rust = format!("{:.14e}", value.abs());
    let (mantissa, exponent) = rust.split_once('e')?;
    let (exponent_sign, exponent_digits) = match exponent.strip_prefix('-') {
        Some(digits) => ('-', digits),
        None => ('+', exponent),
    };
    Some(format!(
        "{sign}{mantissa}E{exponent_sign}{exponent_digits:0>4}"
    ))
}

/// Reads a number as the vendor software wrote it, returning the f64 the writer started from
/// whenever that value was a float32.
///
/// The decimal text is parsed to the nearest f64; if the nearest float32 to it prints as the
/// same 15 digits, the float32 is returned instead. Fifteen digits cannot tell the two apart,
/// and the instrument only holds float32 values, so the float32 is what the file means. This
/// makes writing then reading bit-identical for every float32 value (every instrument value);
/// any other f64 reads back within one unit of the 15th digit (relative error below 10⁻¹⁴), and
/// writing it again gives the same text.
///
/// Surrounding whitespace is ignored. Accepts any decimal Rust's `f64` parser accepts (`2.5`, `-1e-3`, `+7.5E+0000`); `None` for
/// text that is not a number, and for NaN and infinities.
pub fn parse_vendor_number(text: &str) -> Option<f64> {
    // The writer's sign position holds a space for positive numbers.
    let parsed: f64 = text.trim().parse().ok()?;
    if !parsed.is_finite() {
        return None;
    }
    Some(snap_to_float32(parsed))
}

fn snap_to_float32(parsed: f64) -> f64 {
    // The float32 nearest to the decimal: the candidate value the vendor software printed.
    let candidate = f64::from(parsed as f32);
    if candidate.to_bits() == parsed.to_bits() || !candidate.is_finite() {
        return parsed;
    }
    match (
        format_vendor_number(candidate),
        format_vendor_number(parsed),
    ) {
        (Some(a), Some(b)) if a == b => candidate,
        _ => parsed,
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn fmt(value: f64) -> String {
        format_vendor_number(value).expect("finite")
    }

    #[test]
    fn vendor_layout_of_the_seed_values() {
        assert_eq!(fmt(-2.149_644_613_265_99), "-2.14964461326599E+0000");
        assert_eq!(fmt(-9.332_699_846_709_15e-5), "-9.33269984670915E-0005");
        assert_eq!(fmt(0.0), " 0.00000000000000E+0000");
        assert_eq!(fmt(-236.0), "-2.36000000000000E+0002");
        assert_eq!(fmt(7.515_999_488_532_54e-3), " 7.51599948853254E-0003");
    }

    #[test]
    fn negative_zero_keeps_its_sign() {
        assert_eq!(fmt(-0.0), "-0.00000000000000E+0000");
        let back = parse_vendor_number(&fmt(-0.0)).expect("number");
        assert!(back == 0.0 && back.is_sign_negative());
    }

    #[test]
    fn rounding_carries_into_the_exponent() {
        // 9.9999999999999995 has 17 nines-ish: 15 digits round it up to 10.
        assert_eq!(fmt(9.999_999_999_999_999_5), " 1.00000000000000E+0001");
        assert_eq!(fmt(-0.099_999_999_999_999_99), "-1.00000000000000E-0001");
        assert_eq!(fmt(9.999_999_999_999_4), " 9.99999999999940E+0000");
    }

    #[test]
    fn extremes_use_all_four_exponent_digits_when_needed() {
        assert_eq!(fmt(f64::MAX), " 1.79769313486232E+0308");
        assert_eq!(fmt(f64::MIN_POSITIVE), " 2.22507385850720E-0308");
        // Smallest subnormal f64 and float32.
        assert_eq!(fmt(f64::from_bits(1)), " 4.94065645841247E-0324");
        assert_eq!(fmt(f64::from(f32::from_bits(1))), " 1.40129846432482E-0045");
    }

    #[test]
    fn nan_and_infinity_cannot_be_written_or_read() {
        assert_eq!(format_vendor_number(f64::NAN), None);
        assert_eq!(format_vendor_number(f64::INFINITY), None);
        assert_eq!(format_vendor_number(f64::NEG_INFINITY), None);
        assert_eq!(parse_vendor_number("NaN"), None);
        assert_eq!(parse_vendor_number("inf"), None);
        assert_eq!(parse_vendor_number("1e400"), None);
        assert_eq!(parse_vendor_number("2.1166839599609E+"), None);
        assert_eq!(parse_vendor_number(""), None);
    }

    #[test]
    fn reading_a_float32_printout_gives_the_float32() {
        // The seed's K1x is the float32 2.1166839599609375 printed with 15 digits.
        let k1x = parse_vendor_number("2.11668395996094E+0000").expect("number");
        assert_eq!(k1x, f64::from(2.116_684_f32));
        assert_eq!(k1x, 2.116_683_959_960_937_5);
    }

    #[test]
    fn a_decimal_that_is_not_a_float32_printout_stays_as_parsed() {
        // 0.1 as float32 prints 1.00000001490116E-0001, so "0.1" is not a float32 printout.
        assert_eq!(
            parse_vendor_number(" 1.00000000000000E-0001".trim()),
            Some(0.1)
        );
        assert_eq!(parse_vendor_number("2.5"), Some(2.5));
    }

    proptest! {
        /// Every float32 value (subnormals and ±0 included) survives write → read bit for bit.
        #[test]
        fn float32_values_round_trip_bit_identical(
            // Subnormals (and zeros) drawn on purpose besides uniformly random bit patterns.
            bits in prop_oneof![any::<u32>(), 0u32..0x0080_0000, 0x8000_0000u32..0x8080_0000],
        ) {
            let value = f32::from_bits(bits);
            prop_assume!(value.is_finite());
            let value = f64::from(value);
            let text = fmt(value);
            let back = parse_vendor_number(&text).expect("number");
            prop_assert_eq!(back.to_bits(), value.to_bits(), "{} -> {}", value, text);
        }

        /// Any f64 reads back within the 15-digit rounding, and rewriting gives the same text.
        #[test]
        fn any_f64_round_trips_to_15_digits(bits in any::<u64>()) {
            let value = f64::from_bits(bits);
            prop_assume!(value.is_finite());
            let text = fmt(value);
            prop_assert_eq!(text.len(), 23);
            let back = parse_vendor_number(&text).expect("number");
            // One unit of the 15th digit, plus half the spacing of subnormals.
            let tolerance = value.abs() * 1e-14 + f64::from_bits(1);
            prop_assert!((back - value).abs() <= tolerance,
                "{} -> {} -> {}", value, text, back);
            prop_assert_eq!(fmt(back), text);
        }
    }
}
