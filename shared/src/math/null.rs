//! The one-step null: the DAC code that brings an axis reading to zero.
//!
//! The instrument shows `R = B + K1·DAC` (see [`crate::math::k1`]). Changing the code by `Δ`
//! changes the reading by `K1·Δ`, so from any reading inside the measuring range one step
//! `DAC ← DAC − round(R / K1)` leaves a residual of at most `|K1|/2` (plus the error of the K1
//! used). The code must fit the DAC's 16-bit register, and a reading outside the ±4000 nT
//! measuring range is saturated, so it cannot be used to predict anything.

use serde::{Deserialize, Serialize};

use super::{MathError, finite, non_zero};

/// Smallest DAC code (int16).
pub const DAC_MIN: i32 = i16::MIN as i32;
/// Largest DAC code (int16).
pub const DAC_MAX: i32 = i16::MAX as i32;

/// `code` if it fits the DAC register, else [`MathError::DacOutOfRange`] naming `name`.
pub fn check_dac(name: &'static str, code: i64) -> Result<i32, MathError> {
    if (i64::from(DAC_MIN)..=i64::from(DAC_MAX)).contains(&code) {
        // In range of i16, hence of i32.
        Ok(code as i32)
    } else {
        Err(MathError::DacOutOfRange { name, code })
    }
}

/// The reading expected after moving the DAC from `dac` to `new_dac`, given the reading
/// `reading_nt` at `dac` and the slope `k1` (nT/code): `R + K1·(new − old)`.
pub fn predicted_reading(reading_nt: f64, dac: i32, k1: f64, new_dac: i32) -> f64 {
    reading_nt + k1 * (f64::from(new_dac) - f64::from(dac))
}

/// `reading_nt` if it is finite and inside ±`range_nt`.
pub fn check_reading(name: &'static str, reading_nt: f64, range_nt: f64) -> Result<f64, MathError> {
    let r = finite(name, reading_nt)?;
    if r.abs() > range_nt {
        Err(MathError::ReadingOutOfRange {
            name,
            reading_nt: r,
            range_nt,
        })
    } else {
        Ok(r)
    }
}

/// The result of a one-step null.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NullStep {
    /// The code to send.
    pub dac: i32,
    /// `dac − old code`: the change sent (`−round(R / K1)`).
    pub change_codes: i32,
    /// The reading expected at `dac` if `k1` is right (nT).
    pub predicted_reading_nt: f64,
}

/// The code that nulls the reading: `DAC − round(R / K1)`.
///
/// `dac`: the current code; `reading_nt`: the reading at that code; `k1`: the slope believed
/// (the instrument's stored K1 or a measured one, sign included); `measuring_range_nt`: the
/// instrument's range (±4000 nT), which both the current and the predicted reading must be in.
pub fn one_step_null(
    dac: i32,
    reading_nt: f64,
    k1: f64,
    measuring_range_nt: f64,
) -> Result<NullStep, MathError> {
    let k1 = non_zero("K1", k1)?;
    let reading = check_reading("current reading", reading_nt, measuring_range_nt)?;
    let steps = (reading / k1).round();
    // |R| ≤ range and |K1| could be tiny: guard the conversion before adding.
    if steps.abs() > 1e12 {
        return Err(MathError::DacOutOfRange {
            name: "nulling DAC code",
            code: if steps > 0.0 { i64::MIN } else { i64::MAX },
        });
    }
    let new_code = check_dac("nulling DAC code", i64::from(dac) - steps as i64)?;
    let predicted = predicted_reading(reading, dac, k1, new_code);
    check_reading("predicted reading", predicted, measuring_range_nt)?;
    Ok(NullStep {
        dac: new_code,
        change_codes: new_code - dac,
        predicted_reading_nt: predicted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_brings_a_reading_within_half_a_code() {
        // Truth: B = 46 993.4 nT along a positive-K1 axis; the code −21 750 leaves
        // R = 46 993.4 − 2.11668·21 750 ≈ +955.5 nT.
        let k1 = 2.116_683_959_960_94;
        let b = 46_993.4;
        let dac = -21_750;
        let r = b + k1 * f64::from(dac);
        let step = one_step_null(dac, r, k1, 4000.0).expect("in range");
        let expected_code = dac - (r / k1).round() as i32;
        assert_eq!(step.dac, expected_code);
        assert_eq!(step.change_codes, expected_code - dac);
        let residual = b + k1 * f64::from(step.dac);
        assert!(residual.abs() <= k1 / 2.0, "residual {residual}");
        assert!((step.predicted_reading_nt - residual).abs() < 1e-9);
    }

    #[test]
    fn negative_k1_moves_the_code_the_other_way() {
        let k1 = -2.149_644_613_265_99;
        let b = 42_000.0;
        let dac = 19_500; // R = 42 000 − 2.1496·19 500 = 81.93 nT
        let r = b + k1 * f64::from(dac);
        let step = one_step_null(dac, r, k1, 4000.0).expect("in range");
        // R > 0 and K1 < 0: the code must grow.
        assert!(step.change_codes > 0);
        let residual = b + k1 * f64::from(step.dac);
        assert!(residual.abs() <= k1.abs() / 2.0, "residual {residual}");
    }

    #[test]
    fn saturated_reading_is_refused() {
        let err = one_step_null(0, 4000.5, 2.0, 4000.0).expect_err("saturated");
        assert_eq!(
            err,
            MathError::ReadingOutOfRange {
                name: "current reading",
                reading_nt: 4000.5,
                range_nt: 4000.0
            }
        );
    }

    #[test]
    fn code_outside_int16_is_refused() {
        // From 32 000 a reading of −3000 nT with K1 = 2 needs +1500 codes: 33 500.
        let err = one_step_null(32_000, -3000.0, 2.0, 4000.0).expect_err("overflow");
        assert_eq!(
            err,
            MathError::DacOutOfRange {
                name: "nulling DAC code",
                code: 33_500
            }
        );
        assert_eq!(check_dac("c", -32_768), Ok(-32_768));
        assert!(check_dac("c", -32_769).is_err());
        assert_eq!(check_dac("c", 32_767), Ok(32_767));
    }

    #[test]
    fn zero_or_non_finite_k1_is_refused() {
        assert_eq!(
            one_step_null(0, 10.0, 0.0, 4000.0),
            Err(MathError::Zero { name: "K1" })
        );
        assert!(matches!(
            one_step_null(0, f64::NAN, 2.0, 4000.0),
            Err(MathError::NotFinite { .. })
        ));
    }

    #[test]
    fn predicted_reading_is_linear_in_the_code() {
        assert_eq!(predicted_reading(10.0, 100, 2.0, 90), -10.0);
        assert_eq!(predicted_reading(10.0, 100, -2.0, 90), 30.0);
    }
}
