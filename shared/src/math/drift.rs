//! Drift correction of a K measurement (part 2): the field moves while the DAC is stepped.
//!
//! # Why
//! A K measurement takes minutes, and the ambient field drifts meanwhile. A drift of only
//! 0.15 nT between the B+ and B− windows is 20 ppm of `B+ − B− ≈ 7310 nT`, forty times less
//! than the ±5e-4 tolerance but as large as the K1 uncertainty it is meant to transfer.
//!
//! # Method
//! Each K measurement of an axis is run as `DAC0 → DAC+ → DAC0 → DAC− → DAC0`, giving five
//! settled windows: `before`, `B+`, `between`, `B−`, `after`. A window's time is the midpoint
//! of its first and last sample. The baseline `B0(t)` is the piecewise-linear interpolation
//! through the three DAC0 means at their times; the reference baseline `B0_ref` is the
//! `between` mean (it cancels in `B+' − B−'`, and it is the DAC0 point of the 45° line):
//!
//! ```text
//! drift± = B0(t±) − B0_ref
//! B±'    = B± − drift±
//! K      = K1·(DAC+ − DAC−)/(B+' − B−')
//! ```
//!
//! With `t+` between `before` and `between`, and `t−` between `between` and `after`:
//!
//! ```text
//! w_before = (t_between − t+)/(t_between − t_before)    drift+ = w_before·(B0_before − B0_between)
//! w_after  = (t− − t_between)/(t_after − t_between)     drift− = w_after ·(B0_after − B0_between)
//! ```
//!
//! A drift linear over the sequence is removed exactly. A drift that is not linear within a
//! segment leaves interpolation errors `e±` at `t±`: their difference `e+ − e−` stays in K
//! (it cannot be told from a change of K), their sum shows as the intercept and residuals of
//! the 45° line, and the departure of `between` from the before–after line
//! ([`K2DriftCorrection::baseline_curvature_nt`]) shows the curvature directly.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use super::window::WindowStats;
use super::{MathError, finite};

/// The three DAC0 windows of a K measurement run as `DAC0 → DAC+ → DAC0 → DAC− → DAC0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K2DriftWindows {
    /// At DAC0 before stepping to DAC+.
    pub before: WindowStats,
    /// At DAC0 between the DAC+ and the DAC− window; the reference baseline.
    pub between: WindowStats,
    /// At DAC0 after the DAC− window.
    pub after: WindowStats,
}

/// The drift correction applied to one K measurement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K2DriftCorrection {
    pub windows: K2DriftWindows,
    /// `B0_ref`, the `between` mean (nT): the baseline the corrected readings refer to.
    pub reference_nt: f64,
    /// `B0(t+) − B0_ref` and `B0(t−) − B0_ref`, the interpolated drift at the B± windows (nT).
    pub drift_plus_nt: f64,
    pub drift_minus_nt: f64,
    /// `B+' = B+ − drift+` and `B−' = B− − drift−` (nT).
    pub b_plus_nt: f64,
    pub b_minus_nt: f64,
    /// `B0_between` minus the straight line from `before` to `after` at its time (nT): 0 for a
    /// linear drift; otherwise the drift is curved and part of it may remain in K.
    pub baseline_curvature_nt: f64,
    /// Interpolation weights of the `before`, `between` and `after` means in
    /// `drift+ − drift−` (see [`DriftWeights`]).
    pub weights: DriftWeights,
}

/// How the three baseline means enter `drift+ − drift−`:
/// `drift+ − drift− = before·B0_before + between·B0_between + after·B0_after`.
/// Their sum is 0: a constant offset of the baseline changes nothing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DriftWeights {
    pub before: f64,
    pub between: f64,
    pub after: f64,
}

/// Midpoint of a window's first and last sample.
pub fn window_midpoint(window: &WindowStats) -> DateTime<Utc> {
    window.first + (window.last - window.first) / 2
}

/// The five windows of a K measurement, in the order they must have been taken.
struct Sequence<'a> {
    windows: [(&'static str, &'a WindowStats); 5],
}

impl<'a> Sequence<'a> {
    fn new(drift: &'a K2DriftWindows, b_plus: &'a WindowStats, b_minus: &'a WindowStats) -> Self {
        Sequence {
            windows: [
                ("DAC0 window before", &drift.before),
                ("B+ window", b_plus),
                ("DAC0 window between", &drift.between),
                ("B− window", b_minus),
                ("DAC0 window after", &drift.after),
            ],
        }
    }

    /// Each window must end before the next one starts: the interpolation brackets B+ by
    /// `before` and `between`, and B− by `between` and `after`.
    fn check_order(&self) -> Result<(), MathError> {
        for pair in self.windows.windows(2) {
            let [(earlier, a), (later, b)] = [pair[0], pair[1]];
            if a.last >= b.first {
                return Err(MathError::WindowsOutOfOrder {
                    earlier,
                    later,
                    earlier_last: a.last,
                    later_first: b.first,
                });
            }
        }
        Ok(())
    }

    fn check_finite(&self) -> Result<(), MathError> {
        for (name, w) in self.windows {
            finite(name, w.mean_nt)?;
            if let Some(sd) = w.std_dev_nt {
                finite(name, sd)?;
            }
        }
        Ok(())
    }

    /// Window midpoints in seconds from the first window's midpoint.
    fn times_s(&self) -> [f64; 5] {
        let origin = window_midpoint(self.windows[0].1);
        self.windows
            .map(|(_, w)| (window_midpoint(w) - origin).as_seconds_f64())
    }
}

/// The drift-corrected B± of one K measurement. Refuses windows out of the order
/// `before < B+ < between < B− < after` and non-finite values, naming the window.
pub fn k2_drift_correction(
    drift: &K2DriftWindows,
    b_plus: &WindowStats,
    b_minus: &WindowStats,
) -> Result<K2DriftCorrection, MathError> {
    let sequence = Sequence::new(drift, b_plus, b_minus);
    sequence.check_order()?;
    sequence.check_finite()?;
    let [t_before, t_plus, t_between, t_minus, t_after] = sequence.times_s();
    let (m_before, m_between, m_after) = (
        drift.before.mean_nt,
        drift.between.mean_nt,
        drift.after.mean_nt,
    );
    // Fractions of the baseline step from `between` towards the outer window.
    let w_before = (t_between - t_plus) / (t_between - t_before);
    let w_after = (t_minus - t_between) / (t_after - t_between);
    let drift_plus = w_before * (m_before - m_between);
    let drift_minus = w_after * (m_after - m_between);
    let along = (t_between - t_before) / (t_after - t_before);
    let straight = m_before + along * (m_after - m_before);
    Ok(K2DriftCorrection {
        windows: drift.clone(),
        reference_nt: m_between,
        drift_plus_nt: drift_plus,
        drift_minus_nt: drift_minus,
        b_plus_nt: b_plus.mean_nt - drift_plus,
        b_minus_nt: b_minus.mean_nt - drift_minus,
        baseline_curvature_nt: m_between - straight,
        weights: drift_difference_weights(w_before, w_after),
    })
}

/// `drift+ − drift− = w_b·(B0_before − B0_between) − w_a·(B0_after − B0_between)`, regrouped
/// per mean.
fn drift_difference_weights(w_before: f64, w_after: f64) -> DriftWeights {
    DriftWeights {
        before: w_before,
        between: w_after - w_before,
        after: -w_after,
    }
}

impl K2DriftCorrection {
    /// Standard uncertainty of `drift+ − drift−` (nT) from the standard errors of the three
    /// baseline means, taken as independent: `√Σ (weight·se)²`. `None` when a baseline window
    /// has a single sample. The window times are taken as exact.
    pub fn drift_difference_uncertainty_nt(&self) -> Option<f64> {
        let w = &self.weights;
        let terms = [
            (w.before, &self.windows.before),
            (w.between, &self.windows.between),
            (w.after, &self.windows.after),
        ];
        let mut sum = 0.0;
        for (weight, window) in terms {
            let se = window.standard_error_nt()?;
            sum += (weight * se).powi(2);
        }
        Some(sum.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(seconds: i64) -> DateTime<Utc> {
        DateTime::from_timestamp(1_426_000_000 + seconds, 0).expect("valid time")
    }

    /// A window of `mean_nt` over `[start, start + 59]` s.
    fn window(mean_nt: f64, start: i64) -> WindowStats {
        WindowStats {
            count: 60,
            mean_nt,
            std_dev_nt: Some(0.06),
            min_nt: mean_nt,
            max_nt: mean_nt,
            first: t(start),
            last: t(start + 59),
        }
    }

    fn drift(before: f64, between: f64, after: f64) -> K2DriftWindows {
        K2DriftWindows {
            before: window(before, 0),
            between: window(between, 140),
            after: window(after, 280),
        }
    }

    #[test]
    fn linear_baseline_is_interpolated_at_the_step_windows() {
        // 0.001 nT/s: midpoints 29.5, 99.5, 169.5, 239.5, 309.5 s.
        let rate = 0.001;
        let c = k2_drift_correction(
            &drift(10.0, 10.0 + 140.0 * rate, 10.0 + 280.0 * rate),
            &window(3000.0, 70),
            &window(-3000.0, 210),
        )
        .expect("in order");
        assert!((c.drift_plus_nt + 70.0 * rate).abs() < 1e-12);
        assert!((c.drift_minus_nt - 70.0 * rate).abs() < 1e-12);
        assert!((c.b_plus_nt - (3000.0 + 0.07)).abs() < 1e-9);
        assert!((c.b_minus_nt - (-3000.0 - 0.07)).abs() < 1e-9);
        assert!(c.baseline_curvature_nt.abs() < 1e-12);
        assert_eq!(c.reference_nt, 10.0 + 140.0 * rate);
        let w = c.weights;
        assert_eq!((w.before, w.between, w.after), (0.5, 0.0, -0.5));
        // √(0.5² + 0.5²)·0.06/√60.
        let u = c.drift_difference_uncertainty_nt().expect("spreads");
        assert!((u - 0.5f64.sqrt() * 0.06 / 60f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn windows_out_of_order_are_refused_naming_them() {
        // B+ taken after the between window.
        let err = k2_drift_correction(
            &drift(0.0, 0.0, 0.0),
            &window(3000.0, 150),
            &window(-3000.0, 210),
        )
        .expect_err("out of order");
        assert_eq!(
            err,
            MathError::WindowsOutOfOrder {
                earlier: "B+ window",
                later: "DAC0 window between",
                earlier_last: t(209),
                later_first: t(140),
            }
        );
        let message = err.to_string();
        assert!(message.contains("B+ window") && message.contains("DAC0 window between"));
        // Overlapping by one sample is refused too.
        let err = k2_drift_correction(
            &drift(0.0, 0.0, 0.0),
            &window(3000.0, 70),
            &window(-3000.0, 221),
        )
        .expect_err("B− overlaps after");
        assert!(matches!(
            err,
            MathError::WindowsOutOfOrder {
                earlier: "B− window",
                later: "DAC0 window after",
                ..
            }
        ));
    }

    #[test]
    fn non_finite_baseline_is_refused() {
        let err = k2_drift_correction(
            &drift(0.0, f64::NAN, 0.0),
            &window(3000.0, 70),
            &window(-3000.0, 210),
        )
        .expect_err("NaN");
        assert!(matches!(
            err,
            MathError::NotFinite {
                name: "DAC0 window between",
                ..
            }
        ));
    }
}
