//! The statistics of one component measured by both instruments at the same times.

use serde::{Deserialize, Serialize};

use super::ComparisonError;
use super::blocks::{block_count, block_range, block_variance};
use super::drift::DriftBasis;
use super::level_order::level_order;
use super::time_shift::{Grid, NoShift, aligned, estimate_on_grid};

/// Fewer pairs than this give a line through every point and a meaningless spread.
pub const MIN_PAIRS: usize = 3;

/// Fewer pairs than this fit no drift: its terms need more than a handful of points.
const MIN_DRIFT_PAIRS: usize = 20;

/// A drift is not fitted when the reference's variance left after its own drift-like curve is
/// below this share of its variance: a reference that only ramps cannot tell a scale from a
/// drift.
const DRIFT_COLLINEARITY: f64 = 1e-6;

/// The tolerance on the scale ratio a calibration aims at by default: |K − 1| ≤ 5·10⁻⁴
/// (500 ppm).
pub const DEFAULT_TOLERANCE: f64 = 5e-4;

/// The decimal grids a resolution is looked for on, coarsest first: a series whose values all
/// sit on 0.01 was rounded to 0.01 (IAGA-2002 writes two decimals).
const RESOLUTION_GRIDS: [f64; 5] = [1.0, 0.1, 0.01, 0.001, 0.0001];

/// What the statistics need to know beyond the numbers: the resolution each series was
/// rounded to, and the tolerance on the scale ratio the user cares about.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Precision {
    /// The quantum the reference values were rounded to (0.01 nT for IAGA-2002); `None`:
    /// found from the values ([`detect_resolution`]).
    pub reference_resolution: Option<f64>,
    /// The same for the candidate.
    pub candidate_resolution: Option<f64>,
    /// A scale ratio whose standard error exceeds this (as |K − 1|) is not resolvable.
    pub tolerance: f64,
    /// Compare files whose headers name different stations (a neighbouring observatory's
    /// reference); by default that is refused as the likely wrong file.
    #[serde(default)]
    pub any_station: bool,
    /// Fit a linear drift in time beside the scale and the offset (where the times are
    /// known): two sensors drift apart by tenths of a nT a month from their temperature
    /// coefficients, and a drift the fit leaves out goes into the scale wherever the field
    /// trends.
    #[serde(default = "yes")]
    pub drift: bool,
    /// Move the candidate by the time shift found from the data before the fit (only when
    /// that shift is resolvable).
    #[serde(default)]
    pub align_time: bool,
}

fn yes() -> bool {
    true
}

impl Default for Precision {
    fn default() -> Self {
        Precision {
            reference_resolution: None,
            candidate_resolution: None,
            tolerance: DEFAULT_TOLERANCE,
            any_station: false,
            drift: true,
            align_time: false,
        }
    }
}

/// How one component of the candidate agrees with the reference.
///
/// Values are in the unit of the element (nT for field components, minutes of arc for an
/// IAGA `D` column).
///
/// Every standard error here is an honest one: it includes the data's resolution (a value
/// rounded to `q` carries at least `q/√12` of noise, on both series) and the correlation of
/// the scatter (neighbouring residuals that move together count as fewer independent points).
/// Fields after `correlation` were added later; records stored before them read back with
/// zeros, `None` and an empty verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComponentComparison {
    /// Samples present in both series at the same time.
    pub pairs: usize,
    /// Mean of `candidate − reference`.
    pub mean_difference: f64,
    /// Sample standard deviation of `candidate − reference` (n − 1).
    pub std_difference: f64,
    /// Least-squares slope of `candidate = ratio · reference + offset`.
    pub scale_ratio: f64,
    /// Standard uncertainty of the scale ratio as an estimate of the true one: how well these
    /// data pin the ratio down (a quiet day with small variations pins it down poorly).
    ///
    /// `√(σ² / Sxx / f + dilution²)` where, per point, `σ²` is the larger of the residual
    /// variance inflated for correlated residuals and the rounding floor
    /// `(q_c² + K²·q_r²) / 12` ([`rounding_noise`](Self::rounding_noise)); `Sxx` the spread of
    /// the reference about its mean; `dilution` the slope's expected shortfall from the
    /// reference's own rounding ([`scale_ratio_dilution`](Self::scale_ratio_dilution)).
    /// Residuals correlated in time (drift, a timing offset) or in level (errors in step with
    /// the level: the rounding of a scaled copy, a non-linearity) are counted as
    /// [`effective_pairs`](Self::effective_pairs) independent points, from their lag-1
    /// autocorrelation in time order and in reference-level order, whichever is larger.
    pub scale_ratio_std_error: f64,
    /// Intercept of that line.
    pub offset: f64,
    /// Root mean square of the residuals about the line.
    pub fit_rms: f64,
    /// Pearson correlation of the two series (1 when the traces overlay up to scale); `None`
    /// when the candidate does not vary.
    pub correlation: Option<f64>,
    /// The quantum the reference values were rounded to (given, or found from the values;
    /// 0 when they are exact).
    #[serde(default)]
    pub reference_resolution: f64,
    /// The quantum the candidate values were rounded to.
    #[serde(default)]
    pub candidate_resolution: f64,
    /// The least noise per point rounding leaves on `candidate − ratio · reference`:
    /// `√((q_c² + K²·q_r²) / 12)`.
    #[serde(default)]
    pub rounding_noise: f64,
    /// The pairs counted as independent after the correlation of the residuals (≤ `pairs`);
    /// all of them when the rounding floor, taken as independent, sets the error.
    #[serde(default)]
    pub effective_pairs: f64,
    /// The standard error of the old formula, from the scatter about the line alone, assuming
    /// it independent and the values exact: what the ratio's error would be were the data
    /// not rounded. Kept to show what the resolution and the correlation add.
    #[serde(default)]
    pub scale_ratio_std_error_scatter: f64,
    /// The expected bias of the least-squares slope from the reference's rounding noise
    /// (errors in the variable dilute the slope): `−K · n · q_r²/12 / Sxx`, negative; it is
    /// part of [`scale_ratio_std_error`](Self::scale_ratio_std_error), not subtracted from
    /// the ratio.
    #[serde(default)]
    pub scale_ratio_dilution: f64,
    /// Standard error of the mean difference, with the same floor `(q_c² + q_r²)/12` and
    /// correlation.
    #[serde(default)]
    pub mean_difference_std_error: f64,
    /// Range (max − min) of the paired reference values.
    #[serde(default)]
    pub reference_span: f64,
    /// The tolerance on |K − 1| the verdict is made against.
    #[serde(default)]
    pub tolerance: f64,
    /// Whether the scale ratio's standard error is within the tolerance: only then do these
    /// data say whether the ratio departs from 1 by more than the tolerance.
    #[serde(default)]
    pub resolvable: bool,
    /// The reference span at which the standard error would equal the tolerance, with the
    /// same noise, number of points and shape of the variation.
    #[serde(default)]
    pub span_to_resolve: Option<f64>,
    /// The verdict in words: `resolved: …` or `not resolvable from these data: …`.
    #[serde(default)]
    pub verdict: String,
    /// The scale ratio's standard error from the lag-1 model and the rounding floor alone
    /// (what it was before the block estimate): the stated error is never below it, and the
    /// two differ where the residuals vary slowly (a drift).
    #[serde(default)]
    pub scale_ratio_std_error_local: f64,
    /// The contiguous blocks the block estimate of the errors cut the pairs into (0: too few
    /// pairs for one; docs/comparison.md).
    #[serde(default)]
    pub error_blocks: usize,
    /// The fitted drift of `candidate − ratio · reference` (unit per day); `None` when no
    /// drift was fitted (no times, or asked not to).
    #[serde(default)]
    pub drift_per_day: Option<f64>,
    /// Its standard error.
    #[serde(default)]
    pub drift_per_day_std_error: Option<f64>,
    /// The clock offset found from the data (s): positive when the candidate shows an event
    /// later than the reference. `None` when it could not be estimated (see the verdict).
    #[serde(default)]
    pub time_shift_s: Option<f64>,
    /// Its standard error (s).
    #[serde(default)]
    pub time_shift_std_error_s: Option<f64>,
    /// Whether the shift's error is within a tenth of the cadence.
    #[serde(default)]
    pub time_shift_resolvable: bool,
    /// Whether the candidate was moved by the time shift before the fit.
    #[serde(default)]
    pub time_aligned: bool,
}

impl ComponentComparison {
    /// The scale ratio's departure from 1 in ppm (what a calibration removes).
    pub fn scale_error_ppm(&self) -> f64 {
        (self.scale_ratio - 1.0) * 1e6
    }
}

/// Compares paired values: `reference[i]` and `candidate[i]` are the same instant, in time
/// order. The resolutions are found from the values; the tolerance is the default.
pub fn compare_pairs(
    element: &str,
    reference: &[f64],
    candidate: &[f64],
) -> Result<ComponentComparison, ComparisonError> {
    compare_pairs_with(element, reference, candidate, &Precision::default())
}

/// The coarsest decimal grid (1, 0.1, 0.01, 0.001, 0.0001) every value sits on: the
/// resolution the values were rounded to. 0 when they sit on none (exact values).
pub fn detect_resolution(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    RESOLUTION_GRIDS
        .into_iter()
        .find(|&q| {
            values.iter().all(|&v| {
                let steps = v / q;
                (steps - steps.round()).abs() <= 1e-6
            })
        })
        .unwrap_or(0.0)
}

/// Compares paired values with the given resolutions and tolerance, without their times: no
/// drift, no time shift, blocks by position.
pub fn compare_pairs_with(
    element: &str,
    reference: &[f64],
    candidate: &[f64],
    precision: &Precision,
) -> Result<ComponentComparison, ComparisonError> {
    compare_timed(element, None, reference, candidate, precision)
}

/// Compares paired values `reference[i]`, `candidate[i]` taken at `times_s[i]` (seconds from
/// any origin, ascending): the line `candidate = ratio · reference + offset (+ drift · t)`,
/// its errors, and the time shift between the two.
///
/// Sums are taken about the means (two passes) so that a day of observatory data, with a
/// baseline of tens of thousands of nT and variations of a few nT, keeps its digits.
pub fn compare_timed(
    element: &str,
    times_s: Option<&[f64]>,
    reference: &[f64],
    candidate: &[f64],
    precision: &Precision,
) -> Result<ComponentComparison, ComparisonError> {
    if let Some(times) = times_s {
        if times.len() != reference.len() {
            return Err(ComparisonError::TimesMismatch {
                element: element.to_string(),
                times: times.len(),
                pairs: reference.len(),
            });
        }
        if let Some(index) = times
            .windows(2)
            .position(|w| !(w[0].is_finite() && w[1].is_finite() && w[0] < w[1]))
        {
            return Err(ComparisonError::TimesOutOfOrder {
                element: element.to_string(),
                index: index + 1,
            });
        }
    }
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
    for (what, value) in [
        ("reference resolution", precision.reference_resolution),
        ("candidate resolution", precision.candidate_resolution),
        ("tolerance", Some(precision.tolerance)),
    ] {
        if let Some(value) = value {
            let bad = !value.is_finite() || value < 0.0 || (what == "tolerance" && value == 0.0);
            if bad {
                return Err(ComparisonError::BadPrecision { what, value });
            }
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
    let q_r = precision
        .reference_resolution
        .unwrap_or_else(|| detect_resolution(reference));
    let q_c = precision
        .candidate_resolution
        .unwrap_or_else(|| detect_resolution(candidate));

    // The clock offset first: asked to, the candidate is moved by it and compared again.
    // The pairs laid on their grid once: the shift is found on it, and the alignment reads it.
    let grid = times_s.map(|times| Grid::of(times, reference, candidate));
    let shift = grid.as_ref().map(|grid| match grid {
        Some(grid) => estimate_on_grid(grid, precision.drift),
        None => Err(NoShift::Irregular),
    });
    if let (true, Some(Ok(found)), Some(times), Some(Some(grid))) =
        (precision.align_time, &shift, times_s, &grid)
        && found.resolvable
    {
        let (times, reference, candidate) = aligned(grid, times[0], found.shift_s);
        let unaligned = Precision {
            reference_resolution: Some(q_r),
            candidate_resolution: Some(q_c),
            align_time: false,
            ..*precision
        };
        let mut stats = compare_timed(element, Some(&times), &reference, &candidate, &unaligned)?;
        stats.time_shift_s = Some(found.shift_s);
        stats.time_shift_std_error_s = Some(found.std_error_s);
        stats.time_shift_resolvable = true;
        stats.time_aligned = true;
        stats.verdict = verdict(&stats, unit_of(element), None);
        return Ok(stats);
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

    // The drift: a smooth curve in time fitted beside the scale (`super::drift`). By
    // Frisch–Waugh the scale is the slope of the candidate on the reference, both taken about
    // their own fitted curves.
    let basis = match times_s {
        Some(times) if precision.drift && n >= MIN_DRIFT_PAIRS => {
            DriftBasis::new(times).map(|basis| (basis, times))
        }
        _ => None,
    };
    let curves = basis.as_ref().map(|(basis, times)| {
        basis.coefficients_of_two(times, |i| reference[i] - mean_x, |i| candidate[i] - mean_y)
    });
    // The two curves at every time, once: every error below passes over them again.
    let (reference_curve, candidate_curve): (Vec<f64>, Vec<f64>) = match (&basis, &curves) {
        (Some((basis, times)), Some((on_reference, on_candidate))) => {
            basis.values_of_two(times, on_reference, on_candidate)
        }
        _ => (Vec::new(), Vec::new()),
    };
    let reference_curve = |i: usize| reference_curve.get(i).copied().unwrap_or(0.0);
    let candidate_curve = |i: usize| candidate_curve.get(i).copied().unwrap_or(0.0);
    // The reference's part not explained by the drift: what the scale is measured on.
    let lever = |i: usize| (reference[i] - mean_x) - reference_curve(i);
    let candidate_part = |i: usize| (candidate[i] - mean_y) - candidate_curve(i);
    let (mut sxx_partial, mut sxy_partial) = (0.0, 0.0);
    for i in 0..n {
        let l = lever(i);
        sxx_partial += l * l;
        sxy_partial += l * candidate_part(i);
    }
    // A reference that only moves as smoothly as a drift leaves nothing for a scale beside
    // it: then no drift is fitted.
    if basis.is_some() && sxx_partial <= DRIFT_COLLINEARITY * sxx {
        let no_drift = Precision {
            drift: false,
            reference_resolution: Some(q_r),
            candidate_resolution: Some(q_c),
            ..*precision
        };
        return compare_timed(element, times_s, reference, candidate, &no_drift);
    }
    let scale_ratio = sxy_partial / sxx_partial;
    // The intercept: the mean of candidate − ratio · reference over the record.
    let offset = mean_y - scale_ratio * mean_x;
    // Differences about their mean: mean_y − mean_x, computed from the centred values.
    let mean_difference = mean_y - mean_x;
    // The errors about the means, recomputed where needed rather than stored: a day's
    // comparison then holds no more than its two series.
    let difference = |i: usize| (candidate[i] - mean_y) - (reference[i] - mean_x);
    let residual = |i: usize| candidate_part(i) - scale_ratio * lever(i);
    let sdd: f64 = (0..n).map(|i| difference(i) * difference(i)).sum();
    let residual_squares: f64 = (0..n).map(|i| residual(i) * residual(i)).sum();
    // A flat candidate has no correlation to speak of (not 0, which would read as "unrelated").
    let correlation = if is_flat(candidate, syy) {
        None
    } else {
        Some(sxy / (sxx.sqrt() * syy.sqrt()))
    };

    let reference_order = level_order(reference, q_r);

    // The slope: scatter (inflated for correlation), the block estimate or the rounding
    // floor, whichever is most.
    let parameters = 1.0 + basis.as_ref().map_or(1.0, |(b, _)| b.columns() as f64);
    let residual_variance = residual_squares / (count - parameters);
    let inflation = correlation_inflation(n, residual, &reference_order);
    let rounding_variance = (q_c * q_c + scale_ratio * scale_ratio * q_r * q_r) / 12.0;
    // Equal rounded values share one rounding error (a sensor standing still reads the same
    // value many times): the floor counts each group of equal values once, with its weight.
    let candidate_order = level_order(candidate, q_c);
    let candidate_groups = RoundingGroups::of(candidate, &candidate_order, q_c, &lever);
    let reference_groups = RoundingGroups::of(reference, &reference_order, q_r, &lever);
    let slope_floor = (q_c * q_c * candidate_groups.leverage
        + scale_ratio * scale_ratio * q_r * q_r * reference_groups.leverage)
        / 12.0
        / (sxx_partial * sxx_partial);
    let slope_scatter = residual_variance * inflation / sxx_partial;
    let slope_blocks = block_variance(n, |i| lever(i) * residual(i))
        .map_or(0.0, |v| v / (sxx_partial * sxx_partial));
    let slope_correlated = slope_scatter.max(slope_blocks);
    let scale_ratio_dilution = -scale_ratio * count * (q_r * q_r / 12.0) / sxx_partial;
    let statistical = slope_correlated.max(slope_floor).sqrt();
    let scale_ratio_std_error = statistical.hypot(scale_ratio_dilution);
    let scale_ratio_std_error_local = slope_scatter
        .max(slope_floor)
        .sqrt()
        .hypot(scale_ratio_dilution);

    // The drift's linear part and its error, from the full regression on the curve and the
    // reference (the same two estimates as the scale's).
    let drift_fit = match (&basis, &curves) {
        (Some((basis, times)), Some((on_reference, on_candidate))) => {
            let drift = on_candidate - on_reference * scale_ratio;
            let error = drift_slope_error(
                basis,
                times,
                (on_reference, sxx),
                |i| reference[i] - mean_x,
                residual,
                residual_variance * inflation,
            );
            Some((basis.slope_per_day(&drift), error))
        }
        _ => None,
    };
    // The mean difference: the same, about the mean.
    let difference_variance = sdd / (count - 1.0);
    let difference_inflation = correlation_inflation(n, difference, &reference_order);
    let mean_floor = (q_c * q_c * candidate_groups.multiplicity
        + q_r * q_r * reference_groups.multiplicity)
        / 12.0
        / (count * count);
    let mean_blocks = block_variance(n, difference).map_or(0.0, |v| v / (count * count));
    let mean_difference_std_error = (difference_variance * difference_inflation / count)
        .max(mean_blocks)
        .max(mean_floor)
        .sqrt();

    let (low, high) = reference
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    let reference_span = high - low;
    let tolerance = precision.tolerance;
    let resolvable = scale_ratio_std_error <= tolerance;
    let span_to_resolve = span_for_error(
        reference_span,
        statistical,
        scale_ratio_dilution.abs(),
        tolerance,
    );
    let found_shift = shift.as_ref().and_then(|s| s.as_ref().ok());
    let no_shift = shift.as_ref().and_then(|s| s.as_ref().err());
    let mut stats = ComponentComparison {
        pairs: n,
        mean_difference,
        std_difference: difference_variance.sqrt(),
        scale_ratio,
        scale_ratio_std_error,
        offset,
        fit_rms: (residual_squares / count).sqrt(),
        correlation,
        reference_resolution: q_r,
        candidate_resolution: q_c,
        rounding_noise: rounding_variance.sqrt(),
        effective_pairs: if slope_correlated > slope_floor {
            // As many independent points as would give the stated error from the scatter.
            (count * (residual_variance / sxx_partial) / slope_correlated).min(count)
        } else if slope_floor > 0.0 {
            // As many independent points as would give the floor's error.
            (count * rounding_variance / sxx_partial / slope_floor).min(count)
        } else {
            count
        },
        scale_ratio_std_error_scatter: (residual_variance / sxx_partial).sqrt(),
        scale_ratio_dilution,
        mean_difference_std_error,
        reference_span,
        tolerance,
        resolvable,
        span_to_resolve,
        verdict: String::new(),
        scale_ratio_std_error_local,
        error_blocks: block_count(n).unwrap_or(0),
        drift_per_day: drift_fit.map(|(slope, _)| slope),
        drift_per_day_std_error: drift_fit.and_then(|(_, error)| error),
        time_shift_s: found_shift.map(|s| s.shift_s),
        time_shift_std_error_s: found_shift.map(|s| s.std_error_s),
        time_shift_resolvable: found_shift.is_some_and(|s| s.resolvable),
        time_aligned: false,
    };
    stats.verdict = verdict(&stats, unit_of(element), no_shift);
    Ok(stats)
}

/// The unit of an element's values in words: minutes of arc for the angles D and I, nT for
/// the rest. `element` is a code or a pair `H=X` (the reference's code counts).
fn unit_of(element: &str) -> &'static str {
    let code = element.split('=').next().unwrap_or(element).trim();
    if code.eq_ignore_ascii_case("D") || code.eq_ignore_ascii_case("I") {
        "′"
    } else {
        " nT"
    }
}

/// The verdict: the scale's words, then the drift's and the time shift's (`no_shift`: why
/// none was estimated, when times were given).
fn verdict(stats: &ComponentComparison, unit: &str, no_shift: Option<&NoShift>) -> String {
    let mut words = scale_verdict(stats, unit);
    if let (Some(drift), Some(error)) = (stats.drift_per_day, stats.drift_per_day_std_error) {
        words.push_str(&format!(
            "; a drift of {}{unit} ± {}{unit} a day was fitted beside it",
            signed(drift),
            significant(error)
        ));
    }
    match (stats.time_shift_s, stats.time_shift_std_error_s) {
        (Some(shift), Some(error)) => {
            let later = if shift >= 0.0 { "later" } else { "earlier" };
            let measured = format!("{:.2} s ± {:.2} s", shift.abs(), error);
            words.push_str(&if stats.time_aligned {
                format!(
                    "; the candidate shows events {measured} {later} than the reference (time \
                     shift, standard error) and was moved by it before the fit"
                )
            } else if stats.time_shift_resolvable {
                format!(
                    "; the candidate shows events {measured} {later} than the reference (time \
                     shift, standard error)"
                )
            } else {
                format!(
                    "; a time shift is not resolvable from these data: {} s ± {:.2} s, an \
                     error above a tenth of the cadence",
                    signed(shift),
                    error
                )
            });
        }
        _ => {
            if let Some(reason) = no_shift {
                words.push_str(&format!("; no time shift could be estimated: {reason}"));
            }
        }
    }
    words
}

/// A number to three significant digits with its sign (− as the minus sign).
fn signed(value: f64) -> String {
    let sign = if value < 0.0 { "−" } else { "+" };
    format!("{sign}{}", significant(value.abs()))
}

fn scale_verdict(stats: &ComponentComparison, unit: &str) -> String {
    let ppm = |ratio: f64| format!("{:.0} ppm", ratio * 1e6);
    let error = stats.scale_ratio_std_error;
    let tolerance = ppm(stats.tolerance);
    if stats.resolvable {
        let departure = (stats.scale_ratio - 1.0).abs();
        let decision = if departure > stats.tolerance + 2.0 * error {
            "beyond the tolerance"
        } else if departure + 2.0 * error <= stats.tolerance {
            "within the tolerance"
        } else {
            "at the tolerance, not decided at two standard errors"
        };
        format!(
            "resolved: the scale ratio is 1 {} {:.1} ppm ± {:.1} ppm (standard error), a \
             standard error within the ±{tolerance} tolerance; the scale error is {decision}; \
             the reference spans {}{unit}",
            if stats.scale_ratio < 1.0 { '−' } else { '+' },
            stats.scale_error_ppm().abs(),
            error * 1e6,
            significant(stats.reference_span),
        )
    } else {
        let needed = match stats.span_to_resolve {
            Some(span) => format!(
                "; a span of about {}{unit} with the same noise and number of points would \
                 resolve it",
                significant(span)
            ),
            None => String::new(),
        };
        format!(
            "not resolvable from these data: the scale ratio's standard error, {}, exceeds \
             the ±{tolerance} tolerance, so a scale error up to that size can be neither seen \
             nor excluded; the reference spans only {}{unit} here{needed}",
            ppm(error),
            significant(stats.reference_span),
        )
    }
}

/// A positive number to three significant digits, as text.
fn significant(value: f64) -> String {
    if !value.is_finite() || value == 0.0 {
        return format!("{value}");
    }
    let digits = (2 - value.abs().log10().floor() as i32).max(0) as usize;
    format!("{value:.digits$}")
}

/// The span at which `√((a/R)² + (b/R²)²)` — the statistical part scales as 1/span, the
/// dilution as 1/span² — equals `tolerance`, given both at `span`. `None` when there is
/// nothing to scale (no error at all, or no span).
fn span_for_error(span: f64, statistical: f64, dilution: f64, tolerance: f64) -> Option<f64> {
    let a = statistical * span;
    let b = dilution * span * span;
    let nothing = |v: f64| v.is_nan() || v <= 0.0;
    if nothing(span) || (nothing(a) && nothing(b)) {
        return None;
    }
    // With z = 1/R²: b²·z² + a²·z − tol² = 0, the positive root (the stable form).
    let (a2, b2, t2) = (a * a, b * b, tolerance * tolerance);
    let z = 2.0 * t2 / (a2 + (a2 * a2 + 4.0 * b2 * t2).sqrt());
    Some(1.0 / z.sqrt())
}

/// The standard error of the drift's slope (unit per day, the least-squares slope of the
/// fitted curve over the record): from the regression of the candidate on the drift's basis
/// and the reference (`centred_reference`), the larger of the lag-1 model's
/// `scatter_variance · (XᵀX)⁻¹` and the block sandwich `(XᵀX)⁻¹ · Σ_b s_b s_bᵀ · (XᵀX)⁻¹`
/// (`s_b` the block sums of `X_i·e_i`), carried to the slope by its weights.
fn drift_slope_error(
    basis: &DriftBasis,
    times_s: &[f64],
    (reference_on_basis, sxx): (&nalgebra::DVector<f64>, f64),
    centred_reference: impl Fn(usize) -> f64,
    residual: impl Fn(usize) -> f64,
    scatter_variance: f64,
) -> Option<f64> {
    use nalgebra::{DMatrix, DVector};
    let drift_columns = basis.columns();
    let columns = drift_columns + 1;
    let n = times_s.len();
    let regressors = |i: usize, x: &mut [f64]| {
        let row = basis.row(times_s[i]);
        x[..drift_columns].copy_from_slice(&row[..drift_columns]);
        x[drift_columns] = centred_reference(i);
    };
    let mut x = vec![0.0; columns];
    // XᵀX from what the fit already has: ZᵀZ, Zᵀx = ZᵀZ·(the reference's curve), xᵀx.
    let gram = basis.gram();
    let basis_on_reference = gram * reference_on_basis;
    let mut normal = DMatrix::<f64>::zeros(columns, columns);
    normal
        .view_mut((0, 0), (drift_columns, drift_columns))
        .copy_from(gram);
    for a in 0..drift_columns {
        normal[(a, drift_columns)] = basis_on_reference[a];
        normal[(drift_columns, a)] = basis_on_reference[a];
    }
    normal[(drift_columns, drift_columns)] = sxx;
    let inverse = normal.try_inverse()?;
    let mut weights = DVector::<f64>::zeros(columns);
    weights
        .rows_mut(0, drift_columns)
        .copy_from(&basis.slope_weights_per_day());
    let through = &inverse * &weights;
    let local = scatter_variance * weights.dot(&through);
    let blocks = block_count(n).map_or(0.0, |blocks| {
        let mut spread = 0.0;
        for b in 0..blocks {
            let mut sum = DVector::<f64>::zeros(columns);
            for i in block_range(n, blocks, b) {
                regressors(i, &mut x);
                let e = residual(i);
                for (s, v) in sum.iter_mut().zip(&x) {
                    *s += v * e;
                }
            }
            spread += through.dot(&sum).powi(2);
        }
        spread * blocks as f64 / (blocks as f64 - 1.0)
    });
    Some(local.max(blocks).sqrt())
}

/// The points that share a rounding error: those whose values are equal after rounding to
/// `q`. For the slope, a group weighs `(Σ_g (x_i − x̄))²`, the square of its summed leverage
/// on the reference; for the mean, `n_g²`. With every value distinct these are `Sxx` and `n`,
/// the textbook independent floor; with a sensor at a few fixed positions, few groups and a
/// floor that no number of repeated readings lowers.
struct RoundingGroups {
    /// `Σ_g (Σ_{i∈g} (x_i − x̄))²`.
    leverage: f64,
    /// `Σ_g n_g²`.
    multiplicity: f64,
}

impl RoundingGroups {
    /// The groups of `values` rounded to `q`; `order` lists the indices of `values` in
    /// increasing value (so that equal values are neighbours), `lever` gives each point's
    /// leverage on the scale (its reference value about the mean, less the drift's part).
    fn of(values: &[f64], order: &[usize], q: f64, lever: &dyn Fn(usize) -> f64) -> RoundingGroups {
        let mut sum = RoundingGroups {
            leverage: 0.0,
            multiplicity: 0.0,
        };
        if q <= 0.0 {
            return sum;
        }
        let mut current: Option<(i64, f64, f64)> = None;
        for &i in order {
            // Values are finite and the grid is one they sit on: the step count fits an i64.
            let step = (values[i] / q).round() as i64;
            let dx = lever(i);
            current = match current {
                Some((s, leverage, n)) if s == step => Some((s, leverage + dx, n + 1.0)),
                Some((_, leverage, n)) => {
                    sum.leverage += leverage * leverage;
                    sum.multiplicity += n * n;
                    Some((step, dx, 1.0))
                }
                None => Some((step, dx, 1.0)),
            };
        }
        if let Some((_, leverage, n)) = current {
            sum.leverage += leverage * leverage;
            sum.multiplicity += n * n;
        }
        sum
    }
}

/// How many points count as one independent point, from the lag-1 autocorrelation ρ of the
/// centred errors `error(i)` of the `n` points in time order and in `level_order`, whichever is larger: `(1 + ρ)/(1 − ρ)`
/// (the variance of a mean of an AR(1) series), at least 1 and at most n/3 (never fewer than
/// three independent points).
fn correlation_inflation(n: usize, error: impl Fn(usize) -> f64, level_order: &[usize]) -> f64 {
    let in_time = lag1_autocorrelation((0..n).map(&error));
    let in_level = lag1_autocorrelation(level_order.iter().map(|&i| error(i)));
    let rho = in_time.max(in_level).clamp(0.0, 1.0);
    let most = (n as f64 / MIN_PAIRS as f64).max(1.0);
    if rho >= 1.0 {
        return most;
    }
    ((1.0 + rho) / (1.0 - rho)).clamp(1.0, most)
}

/// `Σ e_i·e_{i+1} / Σ e_i²` of values about zero; 0 when they are all zero.
fn lag1_autocorrelation(values: impl Iterator<Item = f64>) -> f64 {
    let mut previous: Option<f64> = None;
    let (mut lagged, mut squares) = (0.0, 0.0);
    for value in values {
        squares += value * value;
        if let Some(previous) = previous {
            lagged += previous * value;
        }
        previous = Some(value);
    }
    if squares > 0.0 { lagged / squares } else { 0.0 }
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
        assert!((c.scale_ratio_std_error_scatter - (3.2f64 / 1000.0).sqrt()).abs() < 1e-12);
        // Whole numbers: found rounded to 1, so the reference's rounding dilutes the slope by
        // K·n·(1/12)/Sxx, added in quadrature; the residuals alternate (no correlation) and
        // exceed the rounding floor (1 + K²)/12.
        assert_eq!((c.reference_resolution, c.candidate_resolution), (1.0, 1.0));
        assert_eq!(c.effective_pairs, 4.0);
        let dilution = 0.96 * 4.0 / 12.0 / 500.0;
        assert!((c.scale_ratio_dilution + dilution).abs() < 1e-15);
        assert!(
            (c.scale_ratio_std_error - (3.2f64 / 1000.0 + dilution * dilution).sqrt()).abs()
                < 1e-12
        );
        // Differences ±1 alternate too: √((4/3)/4).
        assert!((c.mean_difference_std_error - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    fn round_to(value: f64, q: f64) -> f64 {
        (value / q).round() * q
    }

    /// A quiet quarter of an hour of 1-second H: a 0.6 nT wobble, written at 0.01 nT.
    fn quiet(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64;
                round_to(
                    20_826.5 + 0.3 * (t / 140.0).sin() + 0.02 * (t * 0.77).cos(),
                    0.01,
                )
            })
            .collect()
    }

    #[test]
    fn a_scaled_rounded_copy_of_a_quiet_day_is_not_resolvable() {
        let reference = quiet(901);
        let candidate: Vec<f64> = reference
            .iter()
            .map(|x| round_to(1.0005 * x + 3.0, 0.01))
            .collect();
        let c = compare_pairs("H", &reference, &candidate).expect("comparison");
        assert_eq!(
            (c.reference_resolution, c.candidate_resolution),
            (0.01, 0.01)
        );
        // The residuals are (nearly) nil: the old formula would claim certainty.
        assert!(c.scale_ratio_std_error_scatter < 1e-4, "{c:?}");
        // The rounding floor alone: √((q_c² + K²q_r²)/12 / Sxx).
        let n = reference.len() as f64;
        let mean = reference.iter().sum::<f64>() / n;
        let sxx: f64 = reference.iter().map(|x| (x - mean).powi(2)).sum();
        let floor = ((1e-4 + c.scale_ratio.powi(2) * 1e-4) / 12.0 / sxx).sqrt();
        assert!(c.scale_ratio_std_error >= floor, "{c:?}");
        assert!((c.rounding_noise - (2e-4f64 / 12.0).sqrt()).abs() < 1e-6);
        assert!(c.scale_ratio_std_error > DEFAULT_TOLERANCE, "{c:?}");
        assert!(!c.resolvable);
        assert!(
            c.verdict.starts_with("not resolvable from these data"),
            "{}",
            c.verdict
        );
        // The true 500 ppm lies within its standard error of what was found.
        assert!((c.scale_ratio - 1.0005).abs() < 2.0 * c.scale_ratio_std_error);
        let needed = c.span_to_resolve.expect("a span that resolves");
        assert!(
            needed > c.reference_span,
            "{needed} vs {}",
            c.reference_span
        );
        assert!(c.verdict.contains(&significant(needed)), "{}", c.verdict);

        // The same shape stretched to that span: the standard error is then the tolerance
        // (only the rounding floor, unchanged by stretching, sets it here).
        let stretch = needed / c.reference_span;
        let wide: Vec<f64> = reference
            .iter()
            .map(|x| mean + (x - mean) * stretch)
            .collect();
        let found = (c.scale_ratio_std_error.powi(2) - c.scale_ratio_dilution.powi(2)).sqrt();
        let statistical = found / stretch;
        let dilution = c.scale_ratio_dilution.abs() / (stretch * stretch);
        assert!(
            (statistical.hypot(dilution) - DEFAULT_TOLERANCE).abs() < 1e-6 * DEFAULT_TOLERANCE,
            "{}",
            statistical.hypot(dilution)
        );
        // A little wider still, and the same data resolve it.
        let wider: Vec<f64> = wide.iter().map(|x| mean + (x - mean) * 1.01).collect();
        let exact = compare_pairs_with(
            "H",
            &wider,
            &wider.iter().map(|x| 1.0005 * x + 3.0).collect::<Vec<_>>(),
            &Precision {
                reference_resolution: Some(0.01),
                candidate_resolution: Some(0.01),
                tolerance: DEFAULT_TOLERANCE,
                ..Precision::default()
            },
        )
        .expect("comparison");
        assert!(
            exact.scale_ratio_std_error < DEFAULT_TOLERANCE
                && exact.scale_ratio_std_error > 0.97 * DEFAULT_TOLERANCE,
            "{exact:?}"
        );
        assert!(exact.resolvable, "{}", exact.verdict);
        assert!(exact.verdict.starts_with("resolved: "), "{}", exact.verdict);
    }

    #[test]
    fn span_for_error_inverts_both_terms() {
        for (span, a, b, tol) in [
            (0.64, 8.8e-4, 3.5e-4, 5e-4),
            (10.0, 1e-6, 0.0, 5e-4),
            (10.0, 0.0, 1e-3, 5e-4),
            (134.0, 4e-5, 1e-8, 1e-5),
        ] {
            let r = span_for_error(span, a, b, tol).expect("a span");
            let stretch = r / span;
            let at = (a / stretch).hypot(b / (stretch * stretch));
            assert!(
                (at - tol).abs() < 1e-9 * tol,
                "{span} {a} {b}: {r} gives {at}"
            );
        }
        assert_eq!(span_for_error(1.0, 0.0, 0.0, 5e-4), None);
        assert_eq!(span_for_error(0.0, 1.0, 0.0, 5e-4), None);
    }

    #[test]
    fn resolution_is_the_coarsest_grid_of_the_values() {
        assert_eq!(detect_resolution(&[20_826.85, -86.75, 0.0]), 0.01);
        assert_eq!(detect_resolution(&[20_826.8, -86.7]), 0.1);
        assert_eq!(detect_resolution(&[20_826.0, 5.0]), 1.0);
        assert_eq!(detect_resolution(&[1.2345]), 0.0001);
        assert_eq!(detect_resolution(&[1.0 / 3.0]), 0.0);
        assert_eq!(detect_resolution(&[]), 0.0);
    }

    #[test]
    fn precision_out_of_range_is_named() {
        let x = [1.0, 2.0, 4.0];
        let precision = |r: Option<f64>, t: f64| Precision {
            reference_resolution: r,
            candidate_resolution: None,
            tolerance: t,
            ..Precision::default()
        };
        assert_eq!(
            compare_pairs_with("H", &x, &x, &precision(None, 0.0)).map_err(|e| e.to_string()),
            Err(
                "the tolerance must be a finite number above zero (or zero for a resolution), \
                 not 0"
                    .to_string()
            )
        );
        assert!(matches!(
            compare_pairs_with("H", &x, &x, &precision(Some(-0.01), 5e-4)),
            Err(ComparisonError::BadPrecision {
                what: "reference resolution",
                ..
            })
        ));
        assert!(compare_pairs_with("H", &x, &x, &precision(Some(0.0), 5e-4)).is_ok());
    }

    #[test]
    fn records_stored_before_the_honest_error_still_read() {
        let old = r#"{"pairs":1440,"mean_difference":0.5,"std_difference":0.1,
            "scale_ratio":1.0001,"scale_ratio_std_error":1e-6,"offset":-2.0,"fit_rms":0.01,
            "correlation":0.999}"#;
        let c: ComponentComparison = serde_json::from_str(old).expect("an old record");
        assert_eq!(c.pairs, 1440);
        assert_eq!(c.verdict, "");
        assert_eq!(c.span_to_resolve, None);
    }

    /// splitmix64: a small deterministic generator, so the draws are the same on every run.
    struct Draws(u64);

    impl Draws {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn uniform(&mut self, low: f64, high: f64) -> f64 {
            low + (high - low) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
        }
        fn gauss(&mut self) -> f64 {
            let u = self.uniform(f64::MIN_POSITIVE, 1.0);
            let v = self.uniform(0.0, 1.0);
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
    }

    /// The standard error is calibrated, not just small: over many synthetic pairs with a
    /// known ratio, offset and noise, rounded to 0.01 nT, the true ratio falls within ±2
    /// standard errors about 95 % of the time.
    /// How often |z| ≤ 2 over `trials` draws, each giving z = (found − truth)/stated error.
    struct Coverage {
        within: usize,
        trials: usize,
        worst: f64,
    }

    impl Coverage {
        fn of(trials: usize, mut z_of_draw: impl FnMut() -> f64) -> Coverage {
            let mut coverage = Coverage {
                within: 0,
                trials,
                worst: 0.0,
            };
            for _ in 0..trials {
                let z = z_of_draw().abs();
                coverage.worst = coverage.worst.max(z);
                coverage.within += usize::from(z <= 2.0);
            }
            eprintln!("{coverage}");
            coverage
        }

        fn share(&self) -> f64 {
            self.within as f64 / self.trials as f64
        }
    }

    impl std::fmt::Display for Coverage {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(
                f,
                "{} of {} draws within ±2 standard errors (worst |z| {:.2})",
                self.within, self.trials, self.worst
            )
        }
    }

    #[test]
    fn the_standard_error_is_calibrated_over_many_draws() {
        let mut draws = Draws(0x7A7A_7A7A);
        let coverage = Coverage::of(500, || {
            let n = draws.uniform(200.0, 3000.0) as usize;
            let ratio = draws.uniform(0.999, 1.001);
            let offset = draws.uniform(-50.0, 50.0);
            let amplitude = draws.uniform(0.5, 50.0);
            let period = draws.uniform(100.0, 3000.0);
            let phase = draws.uniform(0.0, std::f64::consts::TAU);
            // From no noise (rounding only) to three times the resolution, on both.
            let noise = [0.0, 0.002, 0.01, 0.03][(draws.next_u64() % 4) as usize];
            let step = draws.uniform(0.01, 0.1);
            let mut walk = 0.0;
            let mut reference = Vec::with_capacity(n);
            let mut candidate = Vec::with_capacity(n);
            for i in 0..n {
                walk += step * draws.gauss();
                let field = 20_000.0
                    + amplitude * (std::f64::consts::TAU * i as f64 / period + phase).sin()
                    + walk;
                reference.push(round_to(field + noise * draws.gauss(), 0.01));
                candidate.push(round_to(
                    ratio * field + offset + noise * draws.gauss(),
                    0.01,
                ));
            }
            let c = compare_pairs("H", &reference, &candidate).expect("comparison");
            (c.scale_ratio - ratio) / c.scale_ratio_std_error
        });
        assert!((0.92..=0.98).contains(&coverage.share()), "{coverage}");
    }

    /// A calibration's rotations: the sensor stands still at a few positions tens of µT apart,
    /// each read many times with noise below the resolution, so that the readings of one
    /// position repeat the same rounded value. Their rounding errors are one error, however
    /// many times it is read: the stated error must say so.
    #[test]
    fn the_standard_error_is_calibrated_for_a_sensor_at_fixed_positions() {
        let mut draws = Draws(0x5EED_0003);
        let coverage = Coverage::of(500, || {
            let positions = 2 + (draws.next_u64() % 5) as usize;
            let readings = 10 + (draws.next_u64() % 60) as usize;
            let ratio = draws.uniform(0.999, 1.001);
            let offset = draws.uniform(-50.0, 50.0);
            let noise = [0.0, 0.0005, 0.001, 0.003][(draws.next_u64() % 4) as usize];
            let mut reference = Vec::new();
            let mut candidate = Vec::new();
            for _ in 0..positions {
                let field = draws.uniform(-50_000.0, 50_000.0);
                for _ in 0..readings {
                    reference.push(round_to(field + noise * draws.gauss(), 0.01));
                    candidate.push(round_to(
                        ratio * field + offset + noise * draws.gauss(),
                        0.01,
                    ));
                }
            }
            let c = compare_pairs("X", &reference, &candidate).expect("comparison");
            (c.scale_ratio - ratio) / c.scale_ratio_std_error
        });
        assert!((0.92..=0.99).contains(&coverage.share()), "{coverage}");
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

#[cfg(test)]
mod drift_tests {
    use super::*;

    #[test]
    fn a_reference_that_only_ramps_fits_no_drift() {
        // A day in which the reference rises steadily: a scale and a drift line cannot be told
        // apart, so none is fitted and the plain line's ratio is reported.
        let times: Vec<f64> = (0..1440).map(|i| i as f64 * 60.0).collect();
        let reference: Vec<f64> = times.iter().map(|t| 20_000.0 + t / 600.0).collect();
        let candidate: Vec<f64> = reference.iter().map(|x| 1.0003 * x + 2.0).collect();
        let c = compare_timed(
            "H",
            Some(&times),
            &reference,
            &candidate,
            &Precision::default(),
        )
        .expect("comparison");
        assert_eq!(c.drift_per_day, None, "{c:?}");
        assert!((c.scale_ratio - 1.0003).abs() < 1e-9, "{}", c.scale_ratio);
    }

    #[test]
    fn a_smooth_drift_leaves_the_scale_exact() {
        // Thirty days of minutes: a daily wave, a storm and a slow trend in the reference; the
        // candidate adds a curved drift of half a nT.
        let times: Vec<f64> = (0..43_200).map(|i| i as f64 * 60.0).collect();
        let reference: Vec<f64> = times
            .iter()
            .map(|&t| {
                let d = t / 86_400.0;
                20_000.0 + 20.0 * (std::f64::consts::TAU * d).sin()
                    - 80.0 * (-(d - 12.0).powi(2) / 2.0).exp()
                    + 0.1 * d
            })
            .collect();
        let candidate: Vec<f64> = times
            .iter()
            .zip(&reference)
            .map(|(&t, &x)| {
                let d = t / 86_400.0;
                1.0004 * x - 3.0 + 0.5 * (d / 30.0) - 0.4 * (d / 30.0).powi(2)
            })
            .collect();
        let c = compare_timed(
            "H",
            Some(&times),
            &reference,
            &candidate,
            &Precision::default(),
        )
        .expect("comparison");
        // The curve is not the drift's polynomial, but close enough for a tenth of a ppm.
        assert!((c.scale_ratio - 1.0004).abs() < 1e-7, "{}", c.scale_ratio);
        let plain = compare_pairs_with("H", &reference, &candidate, &Precision::default())
            .expect("comparison");
        assert!(
            (plain.scale_ratio - 1.0004).abs() > 1e-6,
            "{}",
            plain.scale_ratio
        );
    }
}
