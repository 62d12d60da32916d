//! Fast reading of the decimal numbers of data records (`20873.75`, `-9.99`, `99999.00`).

/// 10^k for k = 0..=22: every one is exact in f64.
const POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Largest integer below which every integer is exact in f64.
const EXACT_INTEGER_LIMIT: u64 = 1 << 53;

/// Parses a plain decimal (`[-+]digits[.digits]`) to the same f64 as `str::parse::<f64>`, and
/// anything else (exponents, very long numbers) through `str::parse`. `None` if the field is
/// not a finite number.
///
/// Fast path: with at most 19 digits the digits form an integer `m`; when `m < 2^53` it is
/// exact, and so is `10^k` for `k ≤ 22`, so the single IEEE division `m / 10^k` is correctly
/// rounded — exactly what a correct decimal parser returns.
pub(crate) fn parse_decimal(field: &[u8]) -> Option<f64> {
    let (negative, digits) = match field.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, field),
    };
    let mut mantissa: u64 = 0;
    let mut digit_count = 0usize;
    let mut fraction_digits = 0usize;
    let mut seen_point = false;
    for &byte in digits {
        match byte {
            b'0'..=b'9' => {
                if digit_count == 19 {
                    return parse_slow(field);
                }
                mantissa = mantissa * 10 + u64::from(byte - b'0');
                digit_count += 1;
                fraction_digits += usize::from(seen_point);
            }
            b'.' if !seen_point => seen_point = true,
            _ => return parse_slow(field),
        }
    }
    if digit_count == 0 {
        return None;
    }
    if mantissa >= EXACT_INTEGER_LIMIT || fraction_digits >= POWERS_OF_TEN.len() {
        return parse_slow(field);
    }
    let magnitude = mantissa as f64 / POWERS_OF_TEN[fraction_digits];
    Some(if negative { -magnitude } else { magnitude })
}

fn parse_slow(field: &[u8]) -> Option<f64> {
    let value: f64 = std::str::from_utf8(field).ok()?.parse().ok()?;
    value.is_finite().then_some(value)
}

/// Parses an unsigned decimal integer of 1 to `max_digits` digits.
pub(crate) fn parse_unsigned(field: &[u8], max_digits: usize) -> Option<u32> {
    if field.is_empty() || field.len() > max_digits {
        return None;
    }
    field.iter().try_fold(0u32, |acc, &byte| {
        byte.is_ascii_digit()
            .then(|| acc * 10 + u32::from(byte - b'0'))
    })
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn std_parse(text: &str) -> Option<f64> {
        text.parse::<f64>().ok().filter(|v| v.is_finite())
    }

    #[test]
    fn data_record_numbers() {
        assert_eq!(parse_decimal(b"20873.75"), Some(20873.75));
        assert_eq!(parse_decimal(b"-9.99"), Some(-9.99));
        assert_eq!(parse_decimal(b"99999.00"), Some(99_999.0));
        assert_eq!(parse_decimal(b"88888"), Some(88_888.0));
        assert_eq!(parse_decimal(b"+1.5"), Some(1.5));
        assert_eq!(parse_decimal(b".5"), Some(0.5));
        assert_eq!(parse_decimal(b"5."), Some(5.0));
        let negative_zero = parse_decimal(b"-0.00").expect("number");
        assert!(negative_zero == 0.0 && negative_zero.is_sign_negative());
    }

    #[test]
    fn not_numbers() {
        for text in [
            "", "-", ".", "1.2.3", "20x73.75", "--1", "1-", "nan", "inf", "1e999",
        ] {
            assert_eq!(parse_decimal(text.as_bytes()), None, "{text:?}");
        }
    }

    #[test]
    fn long_and_exponent_forms_go_through_the_standard_parser() {
        for text in [
            "1e5",
            "2.5E-3",
            "12345678901234567890.5",
            "9007199254740993.0",
        ] {
            assert_eq!(parse_decimal(text.as_bytes()), std_parse(text), "{text}");
        }
    }

    #[test]
    fn unsigned_integers() {
        assert_eq!(parse_unsigned(b"305", 3), Some(305));
        assert_eq!(parse_unsigned(b"5", 3), Some(5));
        assert_eq!(parse_unsigned(b"1234", 3), None);
        assert_eq!(parse_unsigned(b"3O5", 3), None);
        assert_eq!(parse_unsigned(b"", 3), None);
    }

    proptest! {
        /// The fast path gives bit-identical results to the standard library's parser.
        #[test]
        fn same_as_std_parse(text in "[-+]?[0-9]{0,20}(\\.[0-9]{0,20})?") {
            let got = parse_decimal(text.as_bytes());
            let expected = std_parse(&text);
            prop_assert_eq!(got.map(f64::to_bits), expected.map(f64::to_bits), "{:?}", text);
        }

        #[test]
        fn hundredths_parse_exactly(hundredths in -10_000_000i64..10_000_000) {
            let text = format!("{:.2}", hundredths as f64 / 100.0);
            let got = parse_decimal(text.as_bytes()).expect("number");
            prop_assert_eq!(got.to_bits(), (hundredths as f64 / 100.0).to_bits());
        }
    }
}
