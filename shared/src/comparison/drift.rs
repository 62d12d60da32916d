//! The drift the comparison's fit carries beside the scale and the offset: a smooth curve in
//! time, a line and the half-cosines `cos(π·j·s)` (`s` the time scaled to `[0, 1]` over the
//! record) of every period `2·T/j` down to [`SHORTEST_PERIOD_DAYS`].
//!
//! Why a curve and not only a line: two fluxgates drift apart with their huts' temperatures,
//! which wander over days and weeks, not in straight lines. A drift the fit leaves out goes into
//! the scale wherever the field's own slow variation (a storm's recovery, the secular change)
//! resembles it — a wander of hundredths of a nT is tens of ppm on a month of minutes — and no
//! error estimate made from one record sees a wander as long as the record: it has to be in the
//! model. So the scale is measured on the field's variations faster than two days (the daily
//! variation, the storms), and everything slower is allowed to be drift. A record shorter than
//! two periods fits the line alone; wander faster than two days is left to the block estimate
//! of the errors (`super::blocks`). The curve's terms are capped at [`MAX_TERMS`] (a record of
//! more than about two months then holds its shortest period at `2·T/MAX_TERMS`).
//!
//! The daily cycle of a hut's temperature is not modelled: it has the field's own period, and
//! only the sensor's temperature could tell them apart (not in an IAGA-2002 file).

use nalgebra::{DMatrix, DVector};

/// The shortest period of the drift's curve.
pub const SHORTEST_PERIOD_DAYS: f64 = 2.0;
/// The most half-cosines fitted.
pub const MAX_TERMS: usize = 64;
/// The columns of the basis: the constant, the line and the half-cosines.
const MAX_COLUMNS: usize = MAX_TERMS + 2;

/// The drift's basis over one record's times.
pub(crate) struct DriftBasis {
    start_s: f64,
    span_s: f64,
    cosines: usize,
    /// `ZᵀZ` of the basis with the constant over the record's times, and its inverse.
    gram: DMatrix<f64>,
    gram_inverse: DMatrix<f64>,
    /// `Σ_i (t_i − t̄)·Z_i / Σ_i (t_i − t̄)²`: a curve's least-squares slope (per second) is
    /// this dotted with its coefficients.
    slope_weights: DVector<f64>,
}

impl DriftBasis {
    /// The basis for pairs at `times_s` (ascending); `None` for a record without length.
    pub(crate) fn new(times_s: &[f64]) -> Option<DriftBasis> {
        let (first, last) = (*times_s.first()?, *times_s.last()?);
        let span_s = last - first;
        if span_s <= 0.0 {
            return None;
        }
        let span_days = span_s / 86_400.0;
        let cosines = ((2.0 * span_days / SHORTEST_PERIOD_DAYS).floor() as usize).min(MAX_TERMS);
        let mut basis = DriftBasis {
            start_s: first,
            span_s,
            cosines,
            gram: DMatrix::zeros(0, 0),
            gram_inverse: DMatrix::zeros(0, 0),
            slope_weights: DVector::zeros(0),
        };
        let columns = basis.columns();
        let mean_t = times_s.iter().sum::<f64>() / times_s.len() as f64;
        // The upper triangle of ZᵀZ in a flat array: the inner loop over a row's tail is
        // the whole cost of a month's curve (thirty-two columns, forty thousand rows).
        let mut upper = vec![0.0; columns * columns];
        let mut on_time = DVector::<f64>::zeros(columns);
        let mut stt = 0.0;
        for &t in times_s {
            let row = basis.row(t);
            let row = &row[..columns];
            let dt = t - mean_t;
            for (a, &ra) in row.iter().enumerate() {
                on_time[a] += dt * ra;
                for (acc, &rb) in upper[a * columns + a..(a + 1) * columns]
                    .iter_mut()
                    .zip(&row[a..])
                {
                    *acc += ra * rb;
                }
            }
            stt += dt * dt;
        }
        let gram = DMatrix::<f64>::from_fn(columns, columns, |a, b| {
            let (low, high) = if a <= b { (a, b) } else { (b, a) };
            upper[low * columns + high]
        });
        basis.gram_inverse = gram.clone().try_inverse()?;
        basis.gram = gram;
        basis.slope_weights = on_time / stt;
        Some(basis)
    }

    /// `ZᵀZ` over the record's times.
    pub(crate) fn gram(&self) -> &DMatrix<f64> {
        &self.gram
    }

    /// The half-cosines fitted beside the line.
    #[cfg(test)]
    pub(crate) fn cosines(&self) -> usize {
        self.cosines
    }

    /// The number of columns: the constant, the line and the half-cosines.
    pub(crate) fn columns(&self) -> usize {
        self.cosines + 2
    }

    /// `1, u, cos(π·s), … cos(π·J·s)` at time `t` (`u = 2s − 1`); zeros beyond.
    pub(crate) fn row(&self, t: f64) -> [f64; MAX_COLUMNS] {
        let mut row = [0.0; MAX_COLUMNS];
        let s = (t - self.start_s) / self.span_s;
        row[0] = 1.0;
        row[1] = 2.0 * s - 1.0;
        // cos(j·θ) by the recurrence cos((j+1)θ) = 2·cos θ·cos(jθ) − cos((j−1)θ).
        let c1 = (std::f64::consts::PI * s).cos();
        let (mut previous, mut current) = (1.0, c1);
        for j in 1..=self.cosines {
            row[j + 1] = current;
            (previous, current) = (current, 2.0 * c1 * current - previous);
        }
        row
    }

    /// The least-squares coefficients of `a(i)` and of `b(i)` on the basis at `times_s`, in
    /// one pass.
    pub(crate) fn coefficients_of_two(
        &self,
        times_s: &[f64],
        a: impl Fn(usize) -> f64,
        b: impl Fn(usize) -> f64,
    ) -> (DVector<f64>, DVector<f64>) {
        let columns = self.columns();
        let (mut right_a, mut right_b) = (vec![0.0; columns], vec![0.0; columns]);
        for (i, &t) in times_s.iter().enumerate() {
            let row = self.row(t);
            let (va, vb) = (a(i), b(i));
            for ((ra, rb), z) in right_a
                .iter_mut()
                .zip(right_b.iter_mut())
                .zip(&row[..columns])
            {
                *ra += z * va;
                *rb += z * vb;
            }
        }
        (
            &self.gram_inverse * DVector::from_vec(right_a),
            &self.gram_inverse * DVector::from_vec(right_b),
        )
    }

    /// The least-squares coefficients of `value(i)` on the basis at `times_s`.
    #[cfg(test)]
    pub(crate) fn coefficients(
        &self,
        times_s: &[f64],
        value: impl Fn(usize) -> f64,
    ) -> DVector<f64> {
        self.coefficients_of_two(times_s, &value, |_| 0.0).0
    }

    /// The curve with `coefficients` at time `t`.
    #[cfg(test)]
    pub(crate) fn value(&self, t: f64, coefficients: &DVector<f64>) -> f64 {
        let row = self.row(t);
        row.iter()
            .zip(coefficients.iter())
            .map(|(z, c)| z * c)
            .sum()
    }

    /// The two curves at every time of `times_s`, in one pass.
    pub(crate) fn values_of_two(
        &self,
        times_s: &[f64],
        a: &DVector<f64>,
        b: &DVector<f64>,
    ) -> (Vec<f64>, Vec<f64>) {
        let columns = self.columns();
        times_s
            .iter()
            .map(|&t| {
                let row = self.row(t);
                let (mut va, mut vb) = (0.0, 0.0);
                for ((z, ca), cb) in row[..columns].iter().zip(a.iter()).zip(b.iter()) {
                    va += z * ca;
                    vb += z * cb;
                }
                (va, vb)
            })
            .unzip()
    }

    /// The least-squares slope per day of a curve with `coefficients` over the record.
    pub(crate) fn slope_per_day(&self, coefficients: &DVector<f64>) -> f64 {
        self.slope_weights.dot(coefficients) * 86_400.0
    }

    /// The weights of [`slope_per_day`](Self::slope_per_day), per day.
    pub(crate) fn slope_weights_per_day(&self) -> DVector<f64> {
        &self.slope_weights * 86_400.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn days(d: f64) -> Vec<f64> {
        (0..=2000)
            .map(|i| i as f64 * d * 86_400.0 / 2000.0)
            .collect()
    }

    #[test]
    fn the_curve_grows_with_the_record() {
        assert_eq!(DriftBasis::new(&days(1.0)).expect("basis").cosines(), 1);
        assert_eq!(DriftBasis::new(&days(0.1)).expect("basis").cosines(), 0);
        assert_eq!(DriftBasis::new(&days(30.0)).expect("basis").cosines(), 30);
        assert_eq!(
            DriftBasis::new(&days(365.0)).expect("basis").cosines(),
            MAX_TERMS
        );
        assert!(DriftBasis::new(&[5.0]).is_none());
    }

    #[test]
    fn a_slow_wander_is_fitted_and_a_line_keeps_its_slope() {
        let times = days(30.0);
        let basis = DriftBasis::new(&times).expect("basis");
        // A wander of periods 5 to 40 days: inside the curve's periods.
        let wander = |t: f64| {
            let d = t / 86_400.0;
            0.1 * (std::f64::consts::TAU * d / 5.3 + 1.0).sin()
                + 0.2 * (std::f64::consts::TAU * d / 40.0).cos()
        };
        let coefficients = basis.coefficients(&times, |i| wander(times[i]));
        let worst = times
            .iter()
            .map(|&t| (basis.value(t, &coefficients) - wander(t)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.02, "{worst}");
        let line = basis.coefficients(&times, |i| 0.5 - 0.03 * times[i] / 86_400.0);
        assert!((basis.slope_per_day(&line) + 0.03).abs() < 1e-9);
        let exact = times
            .iter()
            .map(|&t| (basis.value(t, &line) - (0.5 - 0.03 * t / 86_400.0)).abs())
            .fold(0.0, f64::max);
        assert!(exact < 1e-9, "{exact}");
    }
}
