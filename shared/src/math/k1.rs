//! K1, the slope of an axis' compensation DAC in nT per code, from the parallel/antiparallel
//! measurement of part 1 of the procedure.

use super::{MathError, finite};

/// The seed report's formula `K1 = −(Ft1 + Ft2) / (DAC1 − DAC2)`.
///
/// `f1_nt`, `f2_nt`: mean total field from the reference magnetometer over the minutes of the
/// parallel and antiparallel measurement; `dac1`, `dac2`: the DAC codes that nulled the axis in
/// those two positions.
pub fn k1_report(f1_nt: f64, f2_nt: f64, dac1: i32, dac2: i32) -> Result<f64, MathError> {
    let f1 = finite("Ft1", f1_nt)?;
    let f2 = finite("Ft2", f2_nt)?;
    if dac1 == dac2 {
        return Err(MathError::EqualDacCodes(dac1));
    }
    Ok(-(f1 + f2) / (f64::from(dac1) - f64::from(dac2)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Truth: K1 = 2.11668395996094 nT/code (the seed's K1x), F = 47 000 nT.
    /// Parallel: B = +F, nulled when F + K1·DAC1 = 0; antiparallel: −F + K1·DAC2 = 0.
    #[test]
    fn recovers_a_known_positive_k1() {
        let k1: f64 = 2.116_683_959_960_94;
        let f: f64 = 47_000.0;
        let dac1 = (-f / k1).round() as i32;
        let dac2 = (f / k1).round() as i32;
        let got = k1_report(f, f, dac1, dac2).expect("distinct codes");
        // Rounding the codes to integers costs at most 1 code in 44 000: < 25 ppm.
        assert!((got - k1).abs() / k1 < 25e-6, "got {got}");
    }

    #[test]
    fn recovers_a_known_negative_k1z() {
        let k1: f64 = -2.149_644_613_265_99;
        let f: f64 = 46_500.0;
        let dac1 = (-f / k1).round() as i32;
        let dac2 = (f / k1).round() as i32;
        let got = k1_report(f, f, dac1, dac2).expect("distinct codes");
        assert!(got < 0.0);
        assert!((got - k1).abs() / k1.abs() < 25e-6, "got {got}");
    }

    #[test]
    fn exact_example() {
        // −(46 000 + 46 010) / (−21 000 − 21 000) = 92 010 / 42 000
        let got = k1_report(46_000.0, 46_010.0, -21_000, 21_000).expect("distinct codes");
        assert_eq!(got, 92_010.0 / 42_000.0);
    }

    #[test]
    fn equal_codes_are_an_error() {
        assert_eq!(
            k1_report(46_000.0, 46_000.0, 5, 5),
            Err(MathError::EqualDacCodes(5))
        );
    }

    #[test]
    fn non_finite_field_is_named() {
        let err = k1_report(f64::NAN, 1.0, 1, 2).expect_err("NaN");
        assert!(err.to_string().contains("Ft1"));
    }
}
