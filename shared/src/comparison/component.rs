//! The statistics of one component measured by both instruments at the same times.

use serde::{Deserialize, Serialize};

use super::ComparisonError;

/// Fewer pairs than this give a line through every point and a meaningless spread.
pub const MIN_PAIRS: usize = 3;

/// How one component of the candidate agrees with the reference.
///
/// Values are in the unit of the element (nT for field components, minutes of arc for an
/// IAGA `D` column).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComponentComparison {
    /// Samples present in both series at the same time.
    pub pairs: usize,
    /// Mean of `candidate − reference`.
    pub mean_difference: f64,
    /// Sample standard deviation of `candidate − reference` (n − 1).
    pub std_difference: f64,
    /// Least-squares slope of `candidate = ratio · reference + offset`.
    pub scale_ratio: f64,
    /// Standard error of the scale ratio from the scatter about the line: how well a day of
    /// data pins the ratio down (a quiet day with small variations pins it down poorly).
    /// It assumes the scatter is independent of the level; errors in step with it (the
    /// rounding of a pure scaling to 0.01 nT, a drift that follows the diurnal wave) bias the
    /// ratio beyond it.
    pub scale_ratio_std_error: f64,
    /// Intercept of that line.
    pub offset: f64,
    /// Root mean square of the residuals about the line.
    pub fit_rms: f64,
    /// Pearson correlation of the two series (1 when the traces overlay up to scale); `None`
    /// when the candidate does not vary.
    pub correlation: Option<f64>,
}

impl ComponentComparison {
    /// The scale ratio's departure from 1 in ppm (what a calibration removes).
    pub fn scale_error_ppm(&self) -> f64 {
        (self.scale_ratio - 1.0) * 1e6
    }
}

/// Compares paired values: `reference[i]` and `candidate[i]` are the same instant.
///
/// Sums are taken about the means (two passes) so that a day of observatory data, with a
/// baseline of tens of thousands of nT and variations of a few nT, keeps its digits.
pub fn compare_pairs(
    element: &str,
    reference: &[f64],
    candidate: &[f64],
) -> Result<ComponentComparison, ComparisonError> {
    if reference.len() != candidate.len() {
        return Err(ComparisonError::LengthMismatch {
            element: element.to_string(),
            reference: reference.len(),
            candidate: candidate.len(),
        });
    }
    for (series, values) in [("reference", reference), ("candidate", candidate)] {
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ComparisonError::NotFinite {
                element: element.to_string(),
                series,
                index,
                value,
            });
        }
    }
    let n = reference.len();
    if n < MIN_PAIRS {
        return Err(ComparisonError::TooFewPairs {
            element: element.to_string(),
            pairs: n,
            required: MIN_PAIRS,
        });
    }
    let count = n as f64;
    let mean_x = reference.iter().sum::<f64>() / count;
    let mean_y = candidate.iter().sum::<f64>() / count;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (&x, &y) in reference.iter().zip(candidate) {
        let (dx, dy) = (x - mean_x, y - mean_y);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    if is_flat(reference, sxx) {
        return Err(ComparisonError::ConstantReference {
            element: element.to_string(),
            pairs: n,
        });
    }
    let scale_ratio = sxy / sxx;
    let offset = mean_y - scale_ratio * mean_x;
    // Differences about their mean: mean_y − mean_x, computed from the centred values.
    let mean_difference = mean_y - mean_x;
    let mut sdd = 0.0;
    let mut residual_squares = 0.0;
    for (&x, &y) in reference.iter().zip(candidate) {
        let (dx, dy) = (x - mean_x, y - mean_y);
        let d = dy - dx;
        sdd += d * d;
        let residual = dy - scale_ratio * dx;
        residual_squares += residual * residual;
    }
    // A flat candidate has no correlation to speak of (not 0, which would read as "unrelated").
    let correlation = if is_flat(candidate, syy) {
        None
    } else {
        Some(sxy / (sxx.sqrt() * syy.sqrt()))
    };
    Ok(ComponentComparison {
        pairs: n,
        mean_difference,
        std_difference: (sdd / (count - 1.0)).sqrt(),
        scale_ratio,
        scale_ratio_std_error: (residual_squares / (count - 2.0) / sxx).sqrt(),
        offset,
        fit_rms: (residual_squares / count).sqrt(),
        correlation,
    })
}

/// Whether `values` (with centred sum of squares `ss`) do not vary: all equal, or a spread
/// no larger than the rounding of their mean — 1440 copies of 20873.1 leave `ss` ≈ 4e-16, not
/// 0, and a ratio fitted to that is noise.
fn is_flat(values: &[f64], ss: f64) -> bool {
    let Some(&first) = values.first() else {
        return true;
    };
    if values.iter().all(|&v| v == first) {
        return true;
    }
    let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let rounding = 4.0 * f64::EPSILON * largest;
    ss <= values.len() as f64 * rounding * rounding
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A day of H-like data: a baseline and a diurnal wave.
    fn day(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                20_873.0 + 25.0 * (std::f64::consts::TAU * t).sin() + 3.0 * (17.0 * t).cos()
            })
            .collect()
    }

    #[test]
    fn a_known_scale_and_offset_are_recovered() {
        let reference = day(1440);
        let candidate: Vec<f64> = reference.iter().map(|x| 1.000_35 * x - 12.5).collect();
        let c = compare_pairs("H", &reference, &candidate).expect("comparison");
        assert_eq!(c.pairs, 1440);
        assert!(
            (c.scale_ratio - 1.000_35).abs() < 1e-12,
            "{}",
            c.scale_ratio
        );
        assert!((c.offset + 12.5).abs() < 1e-6, "{}", c.offset);
        assert!((c.scale_error_ppm() - 350.0).abs() < 1e-6);
        assert!(c.fit_rms < 1e-9);
        assert!((c.correlation.expect("varies") - 1.0).abs() < 1e-12);
        // The mean difference is the offset plus the scale error times the mean level.
        let mean: f64 = reference.iter().sum::<f64>() / 1440.0;
        assert!((c.mean_difference - (0.000_35 * mean - 12.5)).abs() < 1e-9);
    }

    #[test]
    fn identical_series_agree_exactly() {
        let reference = day(100);
        let c = compare_pairs("Z", &reference, &reference).expect("comparison");
        assert_eq!(c.mean_difference, 0.0);
        assert_eq!(c.std_difference, 0.0);
        assert_eq!(c.scale_ratio, 1.0);
        assert_eq!(c.fit_rms, 0.0);
    }

    #[test]
    fn spread_of_the_difference_is_the_sample_standard_deviation() {
        let reference = [10.0, 20.0, 30.0, 40.0];
        let candidate = [11.0, 19.0, 31.0, 39.0];
        let c = compare_pairs("X", &reference, &candidate).expect("comparison");
        // Differences 1, −1, 1, −1: mean 0, sample variance 4/3.
        assert_eq!(c.mean_difference, 0.0);
        assert!((c.std_difference - (4.0f64 / 3.0).sqrt()).abs() < 1e-12);
        // Fitted line y = 0.96x + 1: residuals 0.4, −1.2, 1.2, −0.4 → Σ² 3.2 over
        // (n − 2)·Sxx = 2·500.
        assert!((c.scale_ratio - 0.96).abs() < 1e-12);
        assert!((c.offset - 1.0).abs() < 1e-12);
        assert!((c.scale_ratio_std_error - (3.2f64 / 1000.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn bad_inputs_are_named() {
        assert_eq!(
            compare_pairs("H", &[1.0, 2.0], &[1.0, 2.0]),
            Err(ComparisonError::TooFewPairs {
                element: "H".into(),
                pairs: 2,
                required: 3
            })
        );
        assert_eq!(
            compare_pairs("H", &[5.0; 4], &[1.0, 2.0, 3.0, 4.0]),
            Err(ComparisonError::ConstantReference {
                element: "H".into(),
                pairs: 4
            })
        );
        assert_eq!(
            compare_pairs("Z", &[1.0, 2.0, 3.0], &[1.0, f64::NAN, 3.0]).map_err(|e| e.to_string()),
            Err("Z: value 1 of the candidate is not a finite number (NaN)".to_string())
        );
        // Flat but not exactly so after rounding: still refused, not a ratio of noise.
        let flat = vec![20_873.1; 1440];
        let ramp: Vec<f64> = (0..1440).map(|i| 20_000.0 + i as f64).collect();
        assert!(matches!(
            compare_pairs("H", &flat, &ramp),
            Err(ComparisonError::ConstantReference { pairs: 1440, .. })
        ));
        let c = compare_pairs("H", &ramp, &flat).expect("a flat candidate still compares");
        assert_eq!(c.correlation, None);
        assert!(c.scale_ratio.abs() < 1e-12, "{}", c.scale_ratio);
        assert!(matches!(
            compare_pairs("Z", &[1.0, 2.0, 3.0], &[1.0, 3.0]),
            Err(ComparisonError::LengthMismatch { .. })
        ));
    }

    proptest! {
        #[test]
        fn any_linear_relation_is_recovered(
            ratio in 0.9f64..1.1,
            offset in -500.0f64..500.0,
            baseline in -60_000.0f64..60_000.0,
            n in 3usize..2000,
        ) {
            let reference: Vec<f64> = (0..n)
                .map(|i| baseline + 40.0 * ((i as f64) * 0.37).sin() + i as f64 * 0.01)
                .collect();
            let candidate: Vec<f64> = reference.iter().map(|x| ratio * x + offset).collect();
            let c = compare_pairs("H", &reference, &candidate).expect("comparison");
            prop_assert!((c.scale_ratio - ratio).abs() < 1e-9, "{} vs {}", c.scale_ratio, ratio);
            // The intercept sits |baseline| away from the data: its error scales with it.
            prop_assert!((c.offset - offset).abs() < 1e-9 * (1.0 + baseline.abs()) * 10.0);
            prop_assert!(c.fit_rms < 1e-6);
        }
    }
}
