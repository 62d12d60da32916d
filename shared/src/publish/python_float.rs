//! Python's `repr()`/`str()` of a float, which MARTAS writes into its MQTT payloads
//! (`','.join(map(str, values))`): the shortest decimal that reads back as the same double, in
//! fixed notation unless the decimal exponent is below −4 or at least 16, and always with a
//! fractional part or an exponent (`21.0`, `1e-05`, `1e+16`, `-0.0`). Collectors parse the text,
//! so writing it exactly as MARTAS does is what lets a MARTAS collector, or a script written
//! against one, read our stream without noticing the difference.

/// `value` as CPython 3 writes `repr(value)`.
pub fn python_repr(value: f64) -> String {
    if value.is_nan() {
        return "nan".into();
    }
    if value.is_infinite() {
        return if value > 0.0 { "inf" } else { "-inf" }.into();
    }
    // Rust's `{:e}` gives the shortest round-trip digits (the same digits as Python's repr):
    // `d[.ddd]e[-]x`.
    let sci = format!("{value:e}");
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(rest) => ("-", rest),
        None => ("", mantissa),
    };
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    if !(-4..16).contains(&exponent) {
        let mut out = String::from(sign);
        out.push_str(&digits[..1]);
        if digits.len() > 1 {
            out.push('.');
            out.push_str(&digits[1..]);
        }
        out.push('e');
        out.push(if exponent < 0 { '-' } else { '+' });
        out.push_str(&format!("{:02}", exponent.unsigned_abs()));
        return out;
    }
    // Fixed notation: the point after `exponent + 1` digits.
    let point = exponent + 1;
    let mut out = String::from(sign);
    if point <= 0 {
        out.push_str("0.");
        for _ in 0..(-point) {
            out.push('0');
        }
        out.push_str(&digits);
    } else {
        let point = point as usize;
        if digits.len() <= point {
            out.push_str(&digits);
            for _ in digits.len()..point {
                out.push('0');
            }
            out.push_str(".0");
        } else {
            out.push_str(&digits[..point]);
            out.push('.');
            out.push_str(&digits[point..]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::python_repr;
    use proptest::prelude::*;

    #[test]
    fn known_values_as_cpython_writes_them() {
        // Each right-hand side is what `python3 -c 'print(repr(x))'` prints.
        for (value, text) in [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (1.0, "1.0"),
            (21.0, "21.0"),
            (-30.0, "-30.0"),
            (0.1, "0.1"),
            (0.0001, "0.0001"),
            (0.00001, "1e-05"),
            (0.000012345, "1.2345e-05"),
            (-0.000012345, "-1.2345e-05"),
            (123456789012345.6, "123456789012345.6"),
            (1e15, "1000000000000000.0"),
            (1e16, "1e+16"),
            (1.5e16, "1.5e+16"),
            (1e300, "1e+300"),
            (5e-324, "5e-324"),
            (21.543210983276367, "21.543210983276367"),
            // A float32 reading as MARTAS unpacks it, and after its `* 1000. / 1000.`.
            (f64::from(21.54321_f32), "21.543209075927734"),
            (
                f64::from(21.54321_f32) * 1000.0 / 1000.0,
                "21.543209075927734",
            ),
            (46512.3, "46512.3"),
            (f64::NAN, "nan"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(python_repr(value), text, "{value:?}");
        }
    }

    proptest! {
        /// Whatever the value, the text reads back as the same double (what makes it a repr),
        /// in Python's notation: a point or an exponent always.
        #[test]
        fn reads_back_exactly(bits in any::<u64>()) {
            let value = f64::from_bits(bits);
            prop_assume!(value.is_finite());
            let text = python_repr(value);
            prop_assert_eq!(text.parse::<f64>().map(f64::to_bits), Ok(value.to_bits()), "{}", text);
            prop_assert!(text.contains('.') || text.contains('e'), "{}", text);
        }
    }
}
