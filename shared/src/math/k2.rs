//! K2, the slope of an axis' ADC, transferred from K1 by stepping the DAC (part 2).
//!
//! # Model
//! Let `r` be the true residual field along an axis (ambient field plus compensation). The
//! ADC digitises it with its true slope `K2_true`; the instrument multiplies the code by the
//! slope it has stored, `K2_stored`, so the reading it shows is
//!
//! ```text
//! B = r · (K2_stored / K2_true)            (the ADC scale error)
//! ```
//!
//! A DAC step of `Δ` codes changes the true residual by `K1_true·Δ` (sign included: K1z is
//! negative on real instruments). Stepping from `DAC0` to `DAC0 ± step`:
//!
//! ```text
//! B+ − B− = 2·step·K1_true·(K2_stored / K2_true)
//! Field± = K1_stored·(±step)                  (the fictitious fields the instrument believes)
//! K = (Field+ − Field−)/(B+ − B−) = 2·K1_stored·step/(B+ − B−)
//!   = (K1_stored / K1_true)·(K2_true / K2_stored)
//! ```
//!
//! After part 1 (`K1_stored = K1_true`), `K = K2_true / K2_stored`, and
//! `K2_new = K2_stored·K = K2_true`: the readings become true and the next K is 1.
//!
//! The report simplifies K to `2|Field+|/(B+ − B−)`: with K1 < 0 both `Field+` and `B+ − B−`
//! are negative, so that form gives −K. [`k_report_form`] computes it only to show the
//! difference; the calibration uses [`k_signed`].
//!
//! # The 45° plot
//! The three points (DAC−, DAC0, DAC+) are plotted as fictitious field `x = K1·(DAC − DAC0)`
//! against measured change `y = B − B0`. From the model `y = x/K`: the fitted slope is `1/K`
//! (its arctangent is 45° when K = 1), and the residuals show drift of the field during the
//! measurement or non-linearity.
//!
//! # Drift
//! When the DAC0 windows before, between and after B± are given ([`K2DriftWindows`]), B± are
//! corrected for the field's drift by interpolating the baseline ([`super::drift`]); `k` is
//! then the corrected K, `k_plain` the report's, and the 45° line is drawn through the
//! corrected points with the between window as DAC0.

use nalgebra::{Matrix3x2, Vector3};
use serde::{Deserialize, Serialize};

use super::drift::{K2DriftCorrection, K2DriftWindows, k2_drift_correction};
use super::null::{check_dac, check_reading, predicted_reading};
use super::window::WindowStats;
use super::{MathError, finite, non_negative, non_zero};

/// The fictitious field of a DAC change: `K1·codes` (nT).
pub fn fictitious_field(k1_nt_per_code: f64, codes: i32) -> f64 {
    k1_nt_per_code * f64::from(codes)
}

/// The signed `K = (Field+ − Field−)/(B+ − B−)` with `Field± = K1·(DAC± − DAC0)`, i.e.
/// `K1·(DAC+ − DAC−)/(B+ − B−)`; for a symmetric step, `2·K1·step/(B+ − B−)`.
pub fn k_signed(
    k1_nt_per_code: f64,
    dac_plus: i32,
    dac_minus: i32,
    b_plus_nt: f64,
    b_minus_nt: f64,
) -> Result<f64, MathError> {
    let k1 = finite("K1", k1_nt_per_code)?;
    let bp = finite("B+", b_plus_nt)?;
    let bm = finite("B−", b_minus_nt)?;
    let measured = non_zero("B+ − B−", bp - bm)?;
    if dac_plus == dac_minus {
        return Err(MathError::Zero {
            name: "DAC+ − DAC−",
        });
    }
    Ok(k1 * (f64::from(dac_plus) - f64::from(dac_minus)) / measured)
}

/// The report's simplified `K = 2|Field+|/(B+ − B−)` with `Field+ = K1·step`. **Wrong for
/// K1 < 0** (it gives −K); kept only to show the operator what the report's form would say.
pub fn k_report_form(
    k1_nt_per_code: f64,
    step_codes: i32,
    b_plus_nt: f64,
    b_minus_nt: f64,
) -> Result<f64, MathError> {
    let k1 = finite("K1", k1_nt_per_code)?;
    let measured = non_zero(
        "B+ − B−",
        finite("B+", b_plus_nt)? - finite("B−", b_minus_nt)?,
    )?;
    Ok(2.0 * fictitious_field(k1, step_codes).abs() / measured)
}

/// `K2_new = K2_old·K`.
pub fn k2_new(k2_old: f64, k: f64) -> Result<f64, MathError> {
    Ok(finite("K2 old", k2_old)? * finite("K", k)?)
}

/// `|K − 1| ≤ tolerance`.
pub fn within_tolerance(k: f64, tolerance: f64) -> bool {
    (k - 1.0).abs() <= tolerance
}

/// The DAC codes of a K measurement and the readings they are expected to give.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct K2StepPlan {
    pub dac0: i32,
    pub dac_plus: i32,
    pub dac_minus: i32,
    /// Expected readings at DAC+ and DAC− from the reading at DAC0 and K1 (nT).
    pub predicted_plus_nt: f64,
    pub predicted_minus_nt: f64,
}

/// `DAC± = DAC0 ± step`, refused when a code leaves int16 or an expected reading leaves the
/// ±`measuring_range_nt` range (`reading0_nt` is the reading at DAC0).
pub fn k2_step_plan(
    dac0: i32,
    reading0_nt: f64,
    k1_nt_per_code: f64,
    step_codes: i32,
    measuring_range_nt: f64,
) -> Result<K2StepPlan, MathError> {
    let k1 = finite("K1", k1_nt_per_code)?;
    if step_codes == 0 {
        return Err(MathError::Zero { name: "K2 step" });
    }
    let reading0 = check_reading("reading at DAC0", reading0_nt, measuring_range_nt)?;
    let dac_plus = check_dac("DAC+", i64::from(dac0) + i64::from(step_codes))?;
    let dac_minus = check_dac("DAC−", i64::from(dac0) - i64::from(step_codes))?;
    let predicted_plus = check_reading(
        "predicted reading at DAC+",
        predicted_reading(reading0, dac0, k1, dac_plus),
        measuring_range_nt,
    )?;
    let predicted_minus = check_reading(
        "predicted reading at DAC−",
        predicted_reading(reading0, dac0, k1, dac_minus),
        measuring_range_nt,
    )?;
    Ok(K2StepPlan {
        dac0,
        dac_plus,
        dac_minus,
        predicted_plus_nt: predicted_plus,
        predicted_minus_nt: predicted_minus,
    })
}

/// One point of the 45° plot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinePoint {
    pub dac: i32,
    /// `x = K1·(DAC − DAC0)` (nT).
    pub fictitious_nt: f64,
    /// `y = B − B0` (nT).
    pub measured_change_nt: f64,
}

/// The least-squares line `y = slope·x + intercept` through the three points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThreePointLine {
    /// DAC−, DAC0, DAC+ in that order.
    pub points: [LinePoint; 3],
    /// dy/dx; `1/K` by the model (1 after calibration: the 45° line).
    pub slope: f64,
    /// y at x = 0 (nT); 0 unless the field drifted or the response is not linear.
    pub intercept_nt: f64,
    /// `y − (slope·x + intercept)` per point (nT).
    pub residuals_nt: [f64; 3],
    /// `atan(slope)` in degrees.
    pub angle_deg: f64,
}

/// The 45° plot of one K measurement: fictitious field against measured change at DAC−, DAC0,
/// DAC+, with its least-squares line.
pub fn three_point_line(
    k1_nt_per_code: f64,
    dac: [i32; 3],
    reading_nt: [f64; 3],
) -> Result<ThreePointLine, MathError> {
    let k1 = finite("K1", k1_nt_per_code)?;
    let [_, dac0, _] = dac;
    let [_, b0, _] = reading_nt;
    let mut points = [LinePoint {
        dac: 0,
        fictitious_nt: 0.0,
        measured_change_nt: 0.0,
    }; 3];
    for i in 0..3 {
        points[i] = LinePoint {
            dac: dac[i],
            fictitious_nt: fictitious_field(k1, dac[i] - dac0),
            measured_change_nt: finite("line reading", reading_nt[i])? - b0,
        };
    }
    let xs = points.map(|p| p.fictitious_nt);
    if xs.iter().all(|x| *x == xs[0]) {
        return Err(MathError::SingularFit);
    }
    let a = Matrix3x2::new(xs[0], 1.0, xs[1], 1.0, xs[2], 1.0);
    let y = Vector3::new(
        points[0].measured_change_nt,
        points[1].measured_change_nt,
        points[2].measured_change_nt,
    );
    let solution = a
        .svd(true, true)
        .solve(&y, 1e-12)
        .map_err(|_| MathError::SingularFit)?;
    let (slope, intercept) = (solution[0], solution[1]);
    let fitted = a * solution;
    let residuals = y - fitted;
    Ok(ThreePointLine {
        points,
        slope,
        intercept_nt: intercept,
        residuals_nt: [residuals[0], residuals[1], residuals[2]],
        angle_deg: slope.atan().to_degrees(),
    })
}

/// What one K measurement of an axis needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K2IterationInput {
    /// 1 for the first measurement of the axis.
    pub iteration: u32,
    /// K1 stored in the instrument (nT/code).
    pub k1_nt_per_code: f64,
    /// K2 stored in the instrument during this measurement.
    pub k2_old: f64,
    pub dac0: i32,
    pub dac_plus: i32,
    pub dac_minus: i32,
    /// Reading window at DAC0, if measured (needed for the 45° line without drift windows).
    pub b0: Option<WindowStats>,
    /// Settled reading windows at DAC+ and DAC−.
    pub b_plus: WindowStats,
    pub b_minus: WindowStats,
    /// |K − 1| tolerance.
    pub k_tolerance: f64,
    /// The DAC0 windows before, between and after B+ and B−: K is then drift-corrected.
    #[serde(default)]
    pub drift: Option<K2DriftWindows>,
}

/// The record of one K measurement of an axis.
///
/// Records stored before drift correction existed read with `k_plain = k` and no `drift`:
/// their K was the plain one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "StoredK2Iteration")]
pub struct K2Iteration {
    pub iteration: u32,
    pub k1_nt_per_code: f64,
    pub dac0: i32,
    pub dac_plus: i32,
    pub dac_minus: i32,
    /// The round's baseline window at DAC0 (the 45° line's DAC0 point when there is no drift
    /// correction; with it, the line uses `drift.windows.between`).
    pub b0: Option<WindowStats>,
    pub b_plus: WindowStats,
    pub b_minus: WindowStats,
    /// The fictitious fields `K1·(DAC± − DAC0)` (nT).
    pub field_plus_nt: f64,
    pub field_minus_nt: f64,
    /// The signed K that is used: drift-corrected when `drift` is present, else `k_plain`.
    pub k: f64,
    /// The report's signed K from B+ and B− alone, without drift correction.
    pub k_plain: f64,
    /// The drift correction, when the DAC0 windows around B± were measured.
    pub drift: Option<K2DriftCorrection>,
    /// Standard uncertainty of `k` from the standard errors of the window means, taken as
    /// independent: B+ and B−, and with drift correction the three DAC0 windows weighted as
    /// they enter `drift+ − drift−`. Not counted: window times (taken as exact), drift that is
    /// not linear between the windows, reading resolution. Absent when a window it needs has a
    /// single sample.
    pub k_uncertainty: Option<f64>,
    /// The report's `2|Field+|/(B+ − B−)`, shown beside K (wrong sign when K1 < 0; plain B±).
    pub k_report_form: f64,
    pub k2_old: f64,
    /// `K2_old·K`.
    pub k2_new: f64,
    /// `|K − 1| ≤ k_tolerance`.
    pub within_tolerance: bool,
    pub k_tolerance: f64,
    /// The 45° line, when B0 was measured (drift-corrected points when `drift` is present).
    pub line: Option<ThreePointLine>,
}

/// [`K2Iteration`] as stored, with the fields added for drift correction optional.
#[derive(Deserialize)]
struct StoredK2Iteration {
    iteration: u32,
    k1_nt_per_code: f64,
    dac0: i32,
    dac_plus: i32,
    dac_minus: i32,
    b0: Option<WindowStats>,
    b_plus: WindowStats,
    b_minus: WindowStats,
    field_plus_nt: f64,
    field_minus_nt: f64,
    k: f64,
    #[serde(default)]
    k_plain: Option<f64>,
    #[serde(default)]
    drift: Option<K2DriftCorrection>,
    k_uncertainty: Option<f64>,
    k_report_form: f64,
    k2_old: f64,
    k2_new: f64,
    within_tolerance: bool,
    k_tolerance: f64,
    line: Option<ThreePointLine>,
}

impl From<StoredK2Iteration> for K2Iteration {
    fn from(s: StoredK2Iteration) -> Self {
        K2Iteration {
            iteration: s.iteration,
            k1_nt_per_code: s.k1_nt_per_code,
            dac0: s.dac0,
            dac_plus: s.dac_plus,
            dac_minus: s.dac_minus,
            b0: s.b0,
            b_plus: s.b_plus,
            b_minus: s.b_minus,
            field_plus_nt: s.field_plus_nt,
            field_minus_nt: s.field_minus_nt,
            k: s.k,
            // Before drift correction the K recorded was the plain one.
            k_plain: s.k_plain.unwrap_or(s.k),
            drift: s.drift,
            k_uncertainty: s.k_uncertainty,
            k_report_form: s.k_report_form,
            k2_old: s.k2_old,
            k2_new: s.k2_new,
            within_tolerance: s.within_tolerance,
            k_tolerance: s.k_tolerance,
            line: s.line,
        }
    }
}

/// K (drift-corrected when the DAC0 windows are given), K2_new and the 45° line of one
/// measurement.
pub fn k2_iteration(input: K2IterationInput) -> Result<K2Iteration, MathError> {
    let tolerance = non_negative("K tolerance", input.k_tolerance)?;
    let k1 = input.k1_nt_per_code;
    let bp = input.b_plus.mean_nt;
    let bm = input.b_minus.mean_nt;
    let k_plain = k_signed(k1, input.dac_plus, input.dac_minus, bp, bm)?;
    // For the report's form the step is the DAC+ side's.
    let k_report = k_report_form(k1, input.dac_plus - input.dac0, bp, bm)?;
    let drift = match &input.drift {
        Some(windows) => Some(k2_drift_correction(windows, &input.b_plus, &input.b_minus)?),
        None => None,
    };
    let (k, k_uncertainty, line) = match &drift {
        Some(correction) => corrected_k(&input, correction)?,
        None => plain_k(&input, k_plain)?,
    };
    let k2_new = k2_new(input.k2_old, k)?;
    Ok(K2Iteration {
        iteration: input.iteration,
        k1_nt_per_code: k1,
        dac0: input.dac0,
        dac_plus: input.dac_plus,
        dac_minus: input.dac_minus,
        field_plus_nt: fictitious_field(k1, input.dac_plus - input.dac0),
        field_minus_nt: fictitious_field(k1, input.dac_minus - input.dac0),
        b0: input.b0,
        b_plus: input.b_plus,
        b_minus: input.b_minus,
        k,
        k_plain,
        drift,
        k_uncertainty,
        k_report_form: k_report,
        k2_old: input.k2_old,
        k2_new,
        within_tolerance: within_tolerance(k, tolerance),
        k_tolerance: tolerance,
        line,
    })
}

/// K, its uncertainty and the 45° line.
type KWithLine = (f64, Option<f64>, Option<ThreePointLine>);

/// Without drift windows: K from B± as measured, the line through the round's baseline.
fn plain_k(input: &K2IterationInput, k: f64) -> Result<KWithLine, MathError> {
    let bp = input.b_plus.mean_nt;
    let bm = input.b_minus.mean_nt;
    // K ∝ 1/(B+ − B−): relative uncertainty of K is that of the difference.
    let k_uncertainty = match (
        input.b_plus.standard_error_nt(),
        input.b_minus.standard_error_nt(),
    ) {
        (Some(sp), Some(sm)) => Some(k.abs() * (sp * sp + sm * sm).sqrt() / (bp - bm).abs()),
        _ => None,
    };
    let line = match &input.b0 {
        Some(b0) => Some(three_point_line(
            input.k1_nt_per_code,
            [input.dac_minus, input.dac0, input.dac_plus],
            [bm, b0.mean_nt, bp],
        )?),
        None => None,
    };
    Ok((k, k_uncertainty, line))
}

/// With drift windows: K from B±', the line through the corrected points with the `between`
/// window as DAC0 (its mean is the reference baseline, so y = 0 there).
fn corrected_k(
    input: &K2IterationInput,
    correction: &K2DriftCorrection,
) -> Result<KWithLine, MathError> {
    let (bp, bm) = (correction.b_plus_nt, correction.b_minus_nt);
    let k = k_signed(
        input.k1_nt_per_code,
        input.dac_plus,
        input.dac_minus,
        bp,
        bm,
    )?;
    // K ∝ 1/(B+' − B−') with B+' − B−' = B+ − B− − (drift+ − drift−): add the baseline term.
    let k_uncertainty = match (
        input.b_plus.standard_error_nt(),
        input.b_minus.standard_error_nt(),
        correction.drift_difference_uncertainty_nt(),
    ) {
        (Some(sp), Some(sm), Some(sd)) => {
            Some(k.abs() * (sp * sp + sm * sm + sd * sd).sqrt() / (bp - bm).abs())
        }
        _ => None,
    };
    let line = three_point_line(
        input.k1_nt_per_code,
        [input.dac_minus, input.dac0, input.dac_plus],
        [bm, correction.reference_nt, bp],
    )?;
    Ok((k, k_uncertainty, Some(line)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::DateTime;

    /// The instrument of the module docs: shows `(B_axis + K1_true·DAC)·K2_stored/K2_true`.
    struct Axis {
        b_axis_nt: f64,
        k1_true: f64,
        k2_true: f64,
    }

    impl Axis {
        fn reading(&self, dac: i32, k2_stored: f64) -> f64 {
            (self.b_axis_nt + self.k1_true * f64::from(dac)) * k2_stored / self.k2_true
        }
        /// The firmware's auto-compensation: the code nearest to a zero residual.
        fn dac0(&self) -> i32 {
            (-self.b_axis_nt / self.k1_true).round() as i32
        }
    }

    fn window(value_nt: f64, std_dev_nt: f64, count: usize) -> WindowStats {
        let t = DateTime::from_timestamp(1_426_000_000, 0).expect("valid time");
        WindowStats {
            count,
            mean_nt: value_nt,
            std_dev_nt: Some(std_dev_nt),
            min_nt: value_nt,
            max_nt: value_nt,
            first: t,
            last: t,
        }
    }

    /// One K measurement of `axis` with the instrument holding `k1_stored`, `k2_stored`.
    fn measure(axis: &Axis, k1_stored: f64, k2_stored: f64, iteration: u32) -> K2Iteration {
        let dac0 = axis.dac0();
        let plan = k2_step_plan(dac0, axis.reading(dac0, k2_stored), k1_stored, 1700, 4000.0)
            .expect("steps in range");
        k2_iteration(K2IterationInput {
            iteration,
            k1_nt_per_code: k1_stored,
            k2_old: k2_stored,
            dac0,
            dac_plus: plan.dac_plus,
            dac_minus: plan.dac_minus,
            b0: Some(window(axis.reading(dac0, k2_stored), 0.01, 60)),
            b_plus: window(axis.reading(plan.dac_plus, k2_stored), 0.01, 60),
            b_minus: window(axis.reading(plan.dac_minus, k2_stored), 0.01, 60),
            k_tolerance: 5e-4,
            drift: None,
        })
        .expect("valid measurement")
    }

    #[test]
    fn negative_k1z_gives_positive_k_and_the_reports_form_the_wrong_sign() {
        let k2_stored = 9.487_177_885_603_16e-5;
        let axis = Axis {
            b_axis_nt: 42_100.0,
            k1_true: -2.149_644_613_265_99,
            k2_true: k2_stored * 1.0003,
        };
        let it = measure(&axis, axis.k1_true, k2_stored, 1);
        assert!((it.k - 1.0003).abs() < 1e-12, "K {}", it.k);
        assert!(
            (it.k_report_form + 1.0003).abs() < 1e-12,
            "{}",
            it.k_report_form
        );
        assert!(it.within_tolerance);
        // K2_new is the truth.
        assert!((it.k2_new - axis.k2_true).abs() / axis.k2_true < 1e-12);
        // Field+ = K1·1700 < 0 and B+ < B−.
        assert!(it.field_plus_nt < 0.0 && it.b_plus.mean_nt < it.b_minus.mean_nt);
    }

    #[test]
    fn positive_k1_agrees_with_the_reports_form() {
        let k2_stored = -9.332_699_846_709_15e-5;
        let axis = Axis {
            b_axis_nt: 22_300.0,
            k1_true: 2.116_683_959_960_94,
            k2_true: k2_stored / 1.0008,
        };
        let it = measure(&axis, axis.k1_true, k2_stored, 1);
        // K = K2_true/K2_stored = 1/1.0008.
        assert!((it.k - 1.0 / 1.0008).abs() < 1e-12);
        assert!((it.k_report_form - it.k).abs() < 1e-12);
        assert!(!it.within_tolerance, "|K − 1| = 8e-4 > 5e-4");
    }

    #[test]
    fn uncalibrated_k1_enters_k_as_the_model_says() {
        let k2_stored = 9.6e-5;
        let axis = Axis {
            b_axis_nt: 1_000.0,
            k1_true: 2.18,
            k2_true: 9.6e-5 * 1.0002,
        };
        let k1_stored = 2.177_900_791_168_21;
        let it = measure(&axis, k1_stored, k2_stored, 1);
        let expected = (k1_stored / axis.k1_true) * (axis.k2_true / k2_stored);
        assert!((it.k - expected).abs() < 1e-12, "K {} vs {expected}", it.k);
    }

    #[test]
    fn iterating_converges_from_k2_one_per_mille_off() {
        let k2_true = -9.613_651_491_235_94e-5;
        let axis = Axis {
            b_axis_nt: -300.0,
            k1_true: 2.177_900_791_168_21,
            k2_true,
        };
        let mut k2_stored = k2_true * 1.001;
        let first = measure(&axis, axis.k1_true, k2_stored, 1);
        assert!(!first.within_tolerance, "K {}", first.k);
        k2_stored = first.k2_new;
        let second = measure(&axis, axis.k1_true, k2_stored, 2);
        assert!(second.within_tolerance);
        assert!((second.k - 1.0).abs() < 1e-12);
        assert!((second.k2_new - k2_true).abs() / k2_true.abs() < 1e-12);
    }

    #[test]
    fn line_of_a_calibrated_axis_is_at_45_degrees() {
        let axis = Axis {
            b_axis_nt: 42_100.0,
            k1_true: -2.149_644_613_265_99,
            k2_true: 1e-4,
        };
        let it = measure(&axis, axis.k1_true, 1e-4, 1);
        let line = it.line.expect("B0 measured");
        assert!((line.slope - 1.0).abs() < 1e-12);
        assert!((line.angle_deg - 45.0).abs() < 1e-9);
        assert!(line.intercept_nt.abs() < 1e-9);
        for r in line.residuals_nt {
            assert!(r.abs() < 1e-9);
        }
        // x = K1·(∓1700): DAC− gives +3654.4 nT for a negative K1.
        assert!((line.points[0].fictitious_nt - 1700.0 * 2.149_644_613_265_99).abs() < 1e-9);
    }

    #[test]
    fn line_fit_matches_the_closed_form_least_squares() {
        // B0 disturbed by +0.6 nT (drift): not collinear.
        let k1 = 2.0;
        let line = three_point_line(k1, [-1700, 0, 1700], [-3401.0, 0.6, 3399.0]).expect("fit");
        let x = [-3400.0, 0.0, 3400.0];
        let y = [-3401.6, 0.0, 3398.4];
        let xm = 0.0;
        let ym = (y[0] + y[1] + y[2]) / 3.0;
        let sxy: f64 = (0..3).map(|i| (x[i] - xm) * (y[i] - ym)).sum();
        let sxx: f64 = (0..3).map(|i| (x[i] - xm) * (x[i] - xm)).sum();
        let slope = sxy / sxx;
        let intercept = ym - slope * xm;
        assert!((line.slope - slope).abs() < 1e-12);
        assert!((line.intercept_nt - intercept).abs() < 1e-9);
        let sum: f64 = line.residuals_nt.iter().sum();
        assert!(
            sum.abs() < 1e-9,
            "residuals of a fit with intercept sum to 0"
        );
        assert!((line.residuals_nt[1] - (0.0 - intercept)).abs() < 1e-9);
        // The raised B0 lowers both outer changes, so the middle point sits above the line.
        assert!(line.residuals_nt[1] > 0.0);
    }

    #[test]
    fn coincident_points_cannot_be_fitted() {
        assert_eq!(
            three_point_line(2.0, [5, 5, 5], [1.0, 2.0, 3.0]),
            Err(MathError::SingularFit)
        );
    }

    #[test]
    fn step_plan_checks_int16_and_the_measuring_range() {
        let plan = k2_step_plan(10_000, 50.0, 2.116, 1700, 4000.0).expect("fits");
        assert_eq!((plan.dac_plus, plan.dac_minus), (11_700, 8_300));
        assert!((plan.predicted_plus_nt - (50.0 + 2.116 * 1700.0)).abs() < 1e-9);
        assert!((plan.predicted_minus_nt - (50.0 - 2.116 * 1700.0)).abs() < 1e-9);
        assert_eq!(
            k2_step_plan(31_500, 0.0, 2.116, 1700, 4000.0),
            Err(MathError::DacOutOfRange {
                name: "DAC+",
                code: 33_200
            })
        );
        // 500 + 2.116·1700 = 4097.2 nT: past the range.
        assert!(matches!(
            k2_step_plan(0, 500.0, 2.116, 1700, 4000.0),
            Err(MathError::ReadingOutOfRange {
                name: "predicted reading at DAC+",
                ..
            })
        ));
        assert!(matches!(
            k2_step_plan(0, -500.0, -2.15, 1700, 4000.0),
            Err(MathError::ReadingOutOfRange {
                name: "predicted reading at DAC+",
                ..
            })
        ));
    }

    #[test]
    fn k_uncertainty_from_the_window_standard_errors() {
        let it = k2_iteration(K2IterationInput {
            iteration: 1,
            k1_nt_per_code: 2.0,
            k2_old: 1e-4,
            dac0: 0,
            dac_plus: 1700,
            dac_minus: -1700,
            b0: None,
            b_plus: window(3400.0, 0.03, 100),
            b_minus: window(-3400.0, 0.04, 100),
            k_tolerance: 5e-4,
            drift: None,
        })
        .expect("valid");
        assert_eq!(it.k, 1.0);
        // √(0.003² + 0.004²) = 0.005 nT on 6800 nT.
        let u = it.k_uncertainty.expect("spreads given");
        assert!((u - 0.005 / 6800.0).abs() < 1e-15);
        assert!(it.line.is_none());
    }

    #[test]
    fn equal_readings_are_an_error() {
        assert_eq!(
            k_signed(2.0, 1700, -1700, 5.0, 5.0),
            Err(MathError::Zero {
                name: "B+ − B−"
            })
        );
        assert!(within_tolerance(1.0004, 5e-4));
        assert!(within_tolerance(0.9996, 5e-4));
        assert!(!within_tolerance(1.000_6, 5e-4));
    }

    /// The DAC0 → DAC+ → DAC0 → DAC− → DAC0 run: each window 60 s after a 10 s settling, in
    /// that order, the window starts (s) of the five.
    const EVEN_STARTS: [i64; 5] = [10, 80, 150, 220, 290];

    fn window_at(value_nt: f64, start_s: i64) -> WindowStats {
        let first = DateTime::from_timestamp(1_426_000_000 + start_s, 0).expect("valid time");
        WindowStats {
            count: 60,
            mean_nt: value_nt,
            std_dev_nt: Some(0.01),
            min_nt: value_nt,
            max_nt: value_nt,
            first,
            last: first + chrono::TimeDelta::seconds(59),
        }
    }

    /// Midpoint (s) of the window starting at `start_s`.
    fn mid(start_s: i64) -> f64 {
        start_s as f64 + 29.5
    }

    /// A calibrated-K1 axis whose K2 is 3e-4 off (K = 1.0003), K1z negative.
    fn z_axis() -> (Axis, f64) {
        let k2_stored = 9.487_177_885_603_16e-5;
        let axis = Axis {
            b_axis_nt: 42_100.0,
            k1_true: -2.149_644_613_265_99,
            k2_true: k2_stored * 1.0003,
        };
        (axis, k2_stored)
    }

    /// One K measurement with the field along the axis drifting by `drift(t)` nT; a window
    /// mean is the reading at its midpoint (exact for a linear drift; for a quadratic one the
    /// averaging adds the same offset to every window, which cancels).
    fn measure_drifting(
        axis: &Axis,
        k2_stored: f64,
        starts: [i64; 5],
        drift: impl Fn(f64) -> f64,
        with_windows: bool,
    ) -> K2Iteration {
        let dac0 = axis.dac0();
        let (dac_plus, dac_minus) = (dac0 + 1700, dac0 - 1700);
        let scale = k2_stored / axis.k2_true;
        let at = |dac: i32, start: i64| {
            window_at(
                axis.reading(dac, k2_stored) + drift(mid(start)) * scale,
                start,
            )
        };
        let [before, plus, between, minus, after] = starts;
        k2_iteration(K2IterationInput {
            iteration: 1,
            k1_nt_per_code: axis.k1_true,
            k2_old: k2_stored,
            dac0,
            dac_plus,
            dac_minus,
            b0: Some(at(dac0, 0)),
            b_plus: at(dac_plus, plus),
            b_minus: at(dac_minus, minus),
            k_tolerance: 5e-4,
            drift: with_windows.then(|| K2DriftWindows {
                before: at(dac0, before),
                between: at(dac0, between),
                after: at(dac0, after),
            }),
        })
        .expect("valid measurement")
    }

    /// The plain K the model predicts when the field changes by `delta_nt` from B+ to B−.
    fn plain_k_with_drift(axis: &Axis, k2_stored: f64, delta_nt: f64) -> f64 {
        let scale = k2_stored / axis.k2_true;
        let true_difference = axis.k1_true * 3400.0 * scale;
        axis.k1_true * 3400.0 / (true_difference - delta_nt * scale)
    }

    fn ppm(got: f64, want: f64) -> f64 {
        (got - want) / want * 1e6
    }

    #[test]
    fn linear_drift_of_0_3_nt_is_removed_from_k() {
        let (axis, k2_stored) = z_axis();
        // 0.3 nT from the first to the last DAC0 window (280 s): 0.15 nT from B+ to B−.
        let rate = 0.3 / 280.0;
        let it = measure_drifting(&axis, k2_stored, EVEN_STARTS, |t| rate * t, true);
        let truth = 1.0003;
        let expected_plain = plain_k_with_drift(&axis, k2_stored, 0.15);
        assert!((it.k_plain - expected_plain).abs() < 1e-12 * truth);
        // B+ − B− ≈ −7309 nT grows by 0.15 nT in size: K drops by ≈ 20.5 ppm.
        let off = ppm(it.k_plain, truth);
        assert!((-21.0..-20.0).contains(&off), "plain K off by {off} ppm");
        assert!(ppm(it.k, truth).abs() < 1.0, "corrected K {}", it.k);
        assert!((it.k2_new - axis.k2_true).abs() / axis.k2_true < 1e-6);
        let c = it.drift.as_ref().expect("drift windows given");
        let scale = k2_stored / axis.k2_true;
        assert!((c.drift_plus_nt + 0.075 * scale).abs() < 1e-9);
        assert!((c.drift_minus_nt - 0.075 * scale).abs() < 1e-9);
        assert!(c.baseline_curvature_nt.abs() < 1e-9);
        // The corrected points lie on a line through the origin.
        let line = it.line.expect("line");
        assert!(line.intercept_nt.abs() < 1e-9);
        assert!(line.residuals_nt.iter().all(|r| r.abs() < 1e-9));
        assert!((line.slope - 1.0 / it.k).abs() < 1e-12);
    }

    #[test]
    fn quadratic_drift_leaves_the_interpolation_error_difference_and_shows_in_the_line() {
        let (axis, k2_stored) = z_axis();
        let scale = k2_stored / axis.k2_true;
        let truth = 1.0003;
        // Curvature: 0.3 nT at the last window, rising from 0 at the first.
        let t0 = mid(EVEN_STARTS[0]);
        let c = 0.3 / 280f64.powi(2);
        let drift = |t: f64| c * (t - t0).powi(2);
        let it = measure_drifting(&axis, k2_stored, EVEN_STARTS, drift, true);
        // Plain: the field changes by d(t−) − d(t+) = c·(210² − 70²) = 0.15 nT.
        let expected_plain = plain_k_with_drift(&axis, k2_stored, c * (210f64.powi(2) - 4900.0));
        assert!((it.k_plain - expected_plain).abs() < 1e-12);
        assert!(ppm(it.k_plain, truth) < -20.0);
        // Evenly spaced windows: the chord errors at t± are equal (c·70²) and cancel in K.
        assert!(ppm(it.k, truth).abs() < 1.0, "corrected K {}", it.k);
        // Their sum shows: intercept −2·c·70²/3, and the between window lies c·(2·70)² below
        // the before–after chord.
        let e = c * 4900.0 * scale;
        let line = it.line.expect("line");
        assert!((line.intercept_nt + 2.0 * e / 3.0).abs() < 1e-9, "{line:?}");
        let curvature = it.drift.expect("drift").baseline_curvature_nt;
        assert!((curvature + 4.0 * e).abs() < 1e-9, "curvature {curvature}");

        // Uneven spacing (a longer wait before B−): the chord errors c·(t − a)(b − t) differ,
        // and their difference stays in K.
        let starts = [10, 80, 150, 250, 320];
        let it = measure_drifting(&axis, k2_stored, starts, drift, true);
        let [tb, tp, tm, tn, ta] = starts.map(mid);
        let e_plus = c * (tp - tb) * (tm - tp);
        let e_minus = c * (tn - tm) * (ta - tn);
        let true_difference = axis.k1_true * 3400.0 * scale;
        let expected = axis.k1_true * 3400.0 / (true_difference - (e_plus - e_minus) * scale);
        assert!((it.k - expected).abs() < 1e-12, "K {} vs {expected}", it.k);
        assert!(ppm(it.k, truth).abs() > 1.0, "the non-linear part remains");
        assert!(ppm(it.k, truth).abs() < ppm(it.k_plain, truth).abs());
    }

    #[test]
    fn without_drift_windows_k_is_the_plain_k_bit_for_bit() {
        let (axis, k2_stored) = z_axis();
        let rate = 0.3 / 280.0;
        let it = measure_drifting(&axis, k2_stored, EVEN_STARTS, |t| rate * t, false);
        let (bp, bm) = (it.b_plus.mean_nt, it.b_minus.mean_nt);
        let plain = k_signed(axis.k1_true, it.dac_plus, it.dac_minus, bp, bm).expect("K");
        assert_eq!(it.k.to_bits(), plain.to_bits());
        assert_eq!(it.k_plain.to_bits(), plain.to_bits());
        let se = 0.01 / 60f64.sqrt();
        let u = plain.abs() * (se * se + se * se).sqrt() / (bp - bm).abs();
        assert_eq!(it.k_uncertainty.map(f64::to_bits), Some(u.to_bits()));
        assert!(it.drift.is_none());
        let b0 = it.b0.as_ref().expect("b0").mean_nt;
        let line = three_point_line(
            axis.k1_true,
            [it.dac_minus, it.dac0, it.dac_plus],
            [bm, b0, bp],
        )
        .expect("line");
        assert_eq!(it.line, Some(line));
    }

    #[test]
    fn k_uncertainty_counts_the_baseline_windows_as_they_enter_the_correction() {
        let (axis, k2_stored) = z_axis();
        let it = measure_drifting(&axis, k2_stored, EVEN_STARTS, |_| 0.0, true);
        // Even spacing: weights ½, 0, −½, so the baseline adds ½·se² to the variance.
        let se = 0.01 / 60f64.sqrt();
        let c = it.drift.as_ref().expect("drift");
        let difference = c.b_plus_nt - c.b_minus_nt;
        let u = it.k.abs() * (2.5 * se * se).sqrt() / difference.abs();
        let got = it.k_uncertainty.expect("spreads");
        assert!((got - u).abs() < 1e-15 * it.k, "{got} vs {u}");
    }

    #[test]
    fn drift_windows_out_of_order_are_refused() {
        let (axis, k2_stored) = z_axis();
        let dac0 = axis.dac0();
        let at = |dac: i32, start: i64| window_at(axis.reading(dac, k2_stored), start);
        let err = k2_iteration(K2IterationInput {
            iteration: 1,
            k1_nt_per_code: axis.k1_true,
            k2_old: k2_stored,
            dac0,
            dac_plus: dac0 + 1700,
            dac_minus: dac0 - 1700,
            b0: None,
            // B− taken before B+: the between window comes after B−.
            b_plus: at(dac0 + 1700, 220),
            b_minus: at(dac0 - 1700, 80),
            k_tolerance: 5e-4,
            drift: Some(K2DriftWindows {
                before: at(dac0, 10),
                between: at(dac0, 150),
                after: at(dac0, 290),
            }),
        })
        .expect_err("out of order");
        let message = err.to_string();
        assert!(
            message.contains("B+ window") && message.contains("DAC0 window between"),
            "{message}"
        );
    }

    #[test]
    fn a_stored_iteration_without_the_drift_fields_still_reads() {
        let (axis, k2_stored) = z_axis();
        let it = measure_drifting(&axis, k2_stored, EVEN_STARTS, |_| 0.0, false);
        let mut old = serde_json::to_value(&it).expect("serialises");
        let fields = old.as_object_mut().expect("an object");
        fields.remove("k_plain");
        fields.remove("drift");
        let read: K2Iteration = serde_json::from_value(old).expect("old record reads");
        assert_eq!(read, it);
        assert_eq!(read.k_plain, read.k);
        // And the drift-corrected record round-trips.
        let corrected = measure_drifting(&axis, k2_stored, EVEN_STARTS, |t| t * 1e-3, true);
        let json = serde_json::to_string(&corrected).expect("serialises");
        let back: K2Iteration = serde_json::from_str(&json).expect("reads");
        assert_eq!(back, corrected);
        // An old input without `drift` reads too.
        let input = serde_json::json!({
            "iteration": 1, "k1_nt_per_code": 2.0, "k2_old": 1e-4, "dac0": 0,
            "dac_plus": 1700, "dac_minus": -1700, "b0": null,
            "b_plus": serde_json::to_value(window(3400.0, 0.01, 60)).expect("window"),
            "b_minus": serde_json::to_value(window(-3400.0, 0.01, 60)).expect("window"),
            "k_tolerance": 5e-4
        });
        let input: K2IterationInput = serde_json::from_value(input).expect("old input");
        assert_eq!(input.drift, None);
    }

    mod zero_drift {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #[test]
            fn corrected_k_equals_the_plain_k(
                k1 in prop_oneof![-2.3f64..-1.9, 1.9f64..2.3],
                step in 200i32..2500,
                dac0 in -20_000i32..20_000,
                b0 in -100.0f64..100.0,
                ratio in 0.99f64..1.01,
                gaps in proptest::array::uniform5(1i64..200),
                length in 1i64..120,
            ) {
                let mut start = 0;
                let starts = gaps.map(|gap| { start += gap + length; start });
                let at = |value: f64, i: usize| WindowStats {
                    last: window_at(value, starts[i]).first + chrono::TimeDelta::seconds(length - 1),
                    ..window_at(value, starts[i])
                };
                let b_plus = b0 + k1 * f64::from(step) * ratio;
                let b_minus = b0 - k1 * f64::from(step) * ratio;
                let it = k2_iteration(K2IterationInput {
                    iteration: 1,
                    k1_nt_per_code: k1,
                    k2_old: 1e-4,
                    dac0,
                    dac_plus: dac0 + step,
                    dac_minus: dac0 - step,
                    b0: None,
                    b_plus: at(b_plus, 1),
                    b_minus: at(b_minus, 3),
                    k_tolerance: 5e-4,
                    drift: Some(K2DriftWindows {
                        before: at(b0, 0),
                        between: at(b0, 2),
                        after: at(b0, 4),
                    }),
                }).expect("valid");
                prop_assert!((it.k - it.k_plain).abs() <= 1e-12 * it.k_plain.abs());
            }
        }
    }
}
