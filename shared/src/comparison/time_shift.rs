//! The clock offset between the two instruments, found from the data: the lag that best
//! aligns the candidate's variations with the reference's.
//!
//! Sign: positive when the candidate's file shows an event later than the reference's — a
//! candidate that writes the field of time `t` at `t + 2.3 s` has a shift of `+2.3 s`. In
//! samples, `c[k] = K·r(k − f) + a + b·t + e`.
//!
//! How. The series are laid on their common grid (one cadence). A coarse search takes the
//! whole-sample lag, within ±[`MAX_LAG`] samples, whose first differences correlate best. The
//! fraction is then the root of `γ(f)`: the coefficient of the reference's derivative
//! `d = (r(k−f+1) − r(k−f−1))/2` in the least-squares fit of `c[k]` on `1, t, r(k−f), d`, the
//! reference read between samples by a windowed sinc ([`interpolate`]). Where `f` is the true shift the
//! residual holds no derivative left and `γ = 0`; elsewhere `γ ≈ K·λ·(f − f_true)`, with
//! `λ ≤ 1` the share of the derivative's variance that is signal rather than rounding. The
//! root does not depend on `λ`; its error does, so the error is found from the measured slope
//! `g = dγ/df` at the root: `σ_f = σ_γ / |g|`, where `σ_γ` is the block estimate
//! ([`super::blocks`]) widened for its twenty blocks by Student's t (±2 of it covers 95 %), or the
//! lag-1 model's on a record too short for blocks.
//!
//! Both series are first passed twice through the same binomial filter `[1, 4, 6, 4, 1]/16`. A
//! filter applied to both keeps the delay between them; it takes away the content near the
//! Nyquist frequency, where a delay between samples is not defined by the samples: on
//! one-second data, interpolators that all pass for good disagree there by a hundredth of a
//! second, twice the shift's statistical error.
//!
//! A shift whose error exceeds a tenth of the cadence is not resolvable from these data (a
//! quiet day): it is reported with its error and the words, and never used to align.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::blocks::{block_count, block_range};

/// The whole-sample lags searched either side of zero.
pub const MAX_LAG: i64 = 10;
/// A shift is resolvable when its standard error is at most this share of the cadence.
pub const RESOLVABLE_SHARE: f64 = 0.1;

/// What the data say about the clock offset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimeShift {
    /// The shift (s), positive when the candidate shows events later.
    pub shift_s: f64,
    /// Its standard error (s).
    pub std_error_s: f64,
    /// The common cadence of the two series (s).
    pub cadence_s: f64,
    /// `std_error_s ≤ cadence_s / 10`.
    pub resolvable: bool,
}

/// Two series on one grid of `cadence_s`: `None` where a series has no value.
pub(crate) struct Grid {
    pub(crate) cadence_s: f64,
    pub(crate) reference: Vec<Option<f64>>,
    pub(crate) candidate: Vec<Option<f64>>,
}

/// The longest grid laid out (a year of seconds): beyond, no estimate.
const MAX_GRID: usize = 40_000_000;

impl Grid {
    /// The pairs at `times_s` (ascending) on their grid: the cadence is the smallest step
    /// between successive times; every time must sit on it, or there is no grid.
    pub(crate) fn of(times_s: &[f64], reference: &[f64], candidate: &[f64]) -> Option<Grid> {
        let cadence_s = times_s
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|&d| d > 0.0)
            .fold(f64::INFINITY, f64::min);
        if !cadence_s.is_finite() {
            return None;
        }
        let start = *times_s.first()?;
        let steps = |t: f64| -> Option<usize> {
            let k = (t - start) / cadence_s;
            let whole = k.round();
            ((k - whole).abs() <= 1e-6 * whole.abs().max(1.0)).then_some(whole as usize)
        };
        let len = steps(*times_s.last()?)? + 1;
        if len > MAX_GRID {
            return None;
        }
        let mut grid = Grid {
            cadence_s,
            reference: vec![None; len],
            candidate: vec![None; len],
        };
        for (i, &t) in times_s.iter().enumerate() {
            let k = steps(t)?;
            grid.reference[k] = Some(reference[i]);
            grid.candidate[k] = Some(candidate[i]);
        }
        Some(grid)
    }
}

/// Samples either side of a point the search for the shift reads: four suffice on the
/// smoothed series (below a quarter of the sampling rate, a gain within 0.7 % that is the same
/// at every point of a fit and so scales the derivative's coefficient without moving its root);
/// eight gave the same shifts on the tests' data to a thousandth of a second, at twice the cost.
pub const SEARCH_HALF_WIDTH: usize = 4;
/// Samples either side of a point the aligned candidate is read with: its values enter the
/// scale ratio, so the gain must be flat (within 0.1 % to a fifth of the sampling rate).
pub const ALIGN_HALF_WIDTH: usize = 16;

/// The value of `series` at the fractional index `u`, by a Hann-windowed sinc over
/// `half_width` samples either side (weights normalised to sum to one; exact at whole
/// indices); `None` without all of them. A delay of a band-limited signal is a sinc
/// interpolation; a cubic through four samples, tried first, lags by a percent of the shift on
/// one-second data filtered at 0.3 Hz, more than the shift's statistical error.
#[cfg(test)]
pub(crate) fn interpolate(series: &[Option<f64>], u: f64, half_width: usize) -> Option<f64> {
    Fraction::of(u, half_width).read(series, u.floor() as i64)
}

/// The interpolation's weights for one fractional part: every point of a fit at one shift
/// reads the series at the same fraction, so the weights are computed once per fit.
pub(crate) struct Fraction {
    /// Empty: a whole index, read as it is.
    weights: Vec<f64>,
}

impl Fraction {
    /// The weights for reading at `i + (u − ⌊u⌋)` over `half_width` samples either side.
    pub(crate) fn of(u: f64, half_width: usize) -> Fraction {
        let s = u - u.floor();
        if s == 0.0 {
            return Fraction {
                weights: Vec::new(),
            };
        }
        let half = half_width as f64;
        let mut weights: Vec<f64> = (0..2 * half_width)
            .map(|n| {
                // Tap n is the sample at offset n − half + 1 from the floor.
                let x = s - (n as f64 - half + 1.0);
                let p = std::f64::consts::PI * x;
                let window = 0.5 * (1.0 + (std::f64::consts::PI * x / half).cos());
                p.sin() / p * window
            })
            .collect();
        let sum: f64 = weights.iter().sum();
        for w in &mut weights {
            *w /= sum;
        }
        Fraction { weights }
    }

    /// The series read at `floor + fraction`; `None` without every sample the taps need.
    pub(crate) fn read(&self, series: &[Option<f64>], floor: i64) -> Option<f64> {
        let at = |j: i64| -> Option<f64> {
            usize::try_from(j)
                .ok()
                .and_then(|j| series.get(j).copied().flatten())
        };
        if self.weights.is_empty() {
            return at(floor);
        }
        let first = floor - (self.weights.len() / 2) as i64 + 1;
        let mut sum = 0.0;
        for (n, w) in self.weights.iter().enumerate() {
            sum += w * at(first + n as i64)?;
        }
        Some(sum)
    }
}

/// The regressors of one point of the fit at shift `f`: `1, t (days), r(k−f) − r̄, d`.
struct Point {
    k: usize,
    regressors: SVector<f64, 4>,
    value: f64,
}

/// The fit of `c[k]` on `1, t, r(k − f), d` over the points where all are known.
struct Fit {
    points: Vec<Point>,
    inverse: SMatrix<f64, 4, 4>,
    coefficients: SVector<f64, 4>,
}

impl Fit {
    /// The fit at shift `f`; `keep_points` keeps every point's regressors for the error
    /// (the search for the root needs only the coefficients).
    fn at(
        grid: &Grid,
        f: f64,
        (level, drift): ((f64, f64), bool),
        keep_points: bool,
        shifted: &mut Vec<Option<f64>>,
    ) -> Option<Fit> {
        let n = grid.candidate.len();
        let days = grid.cadence_s / 86_400.0;
        let middle = n as f64 / 2.0;
        // The reference read at k − f for every k, once: the point's value and its two
        // neighbours for the derivative.
        let fraction = Fraction::of(-f, SEARCH_HALF_WIDTH);
        let whole = (-f).floor() as i64;
        shifted.clear();
        shifted.extend((0..n).map(|k| fraction.read(&grid.reference, k as i64 + whole)));
        let mut points = Vec::with_capacity(if keep_points { n } else { 0 });
        let mut normal = SMatrix::<f64, 4, 4>::zeros();
        let mut right = SVector::<f64, 4>::zeros();
        let mut count = 0usize;
        for (k, c) in grid.candidate.iter().enumerate() {
            let Some(c) = c else { continue };
            let (Some(x), Some(before), Some(after)) = (
                shifted[k],
                k.checked_sub(1).and_then(|j| shifted[j]),
                shifted.get(k + 1).copied().flatten(),
            ) else {
                continue;
            };
            let t = if drift {
                (k as f64 - middle) * days
            } else {
                0.0
            };
            let regressors = SVector::<f64, 4>::new(1.0, t, x - level.0, (after - before) / 2.0);
            let value = c - level.1;
            normal += regressors * regressors.transpose();
            right += regressors * value;
            count += 1;
            if keep_points {
                points.push(Point {
                    k,
                    regressors,
                    value,
                });
            }
        }
        if count <= 8 {
            return None;
        }
        if !drift {
            // The time column is all zero: keep the system regular without it.
            normal[(1, 1)] = 1.0;
        }
        let inverse = normal.try_inverse()?;
        let coefficients = inverse * right;
        coefficients.iter().all(|c| c.is_finite()).then_some(Fit {
            points,
            inverse,
            coefficients,
        })
    }

    /// The derivative's coefficient.
    fn gamma(&self) -> f64 {
        self.coefficients[3]
    }

    fn scale(&self) -> f64 {
        self.coefficients[2]
    }

    /// The standard error of γ: the larger of the lag-1 model's and the blocks'.
    fn gamma_std_error(&self) -> f64 {
        let residual = |p: &Point| p.value - p.regressors.dot(&self.coefficients);
        let n = self.points.len();
        let squares: f64 = self.points.iter().map(|p| residual(p).powi(2)).sum();
        let variance = squares / (n as f64 - 4.0).max(1.0);
        let mut lagged = 0.0;
        for w in self.points.windows(2) {
            if w[1].k == w[0].k + 1 {
                lagged += residual(&w[0]) * residual(&w[1]);
            }
        }
        let rho = if squares > 0.0 {
            (lagged / squares).clamp(0.0, 0.99)
        } else {
            0.0
        };
        let local = variance * (1.0 + rho) / (1.0 - rho) * self.inverse[(3, 3)];
        let blocks = block_count(n).map(|blocks| {
            let mut meat = SMatrix::<f64, 4, 4>::zeros();
            for b in 0..blocks {
                let sum: SVector<f64, 4> = self.points[block_range(n, blocks, b)]
                    .iter()
                    .map(|p| p.regressors * residual(p))
                    .sum();
                meat += sum * sum.transpose();
            }
            let sandwich = self.inverse * meat * self.inverse;
            sandwich[(3, 3)] * blocks as f64 / (blocks as f64 - 1.0)
        });
        // The smoothing correlates neighbouring residuals in a way the lag-1 model overstates;
        // the blocks see it as it is. Where there are too few for blocks, the lag-1 model.
        match blocks {
            Some(variance) => variance.sqrt() * student_factor(block_count(n).unwrap_or(0)),
            None => local.sqrt(),
        }
    }
}

/// The whole-sample lag, within ±[`MAX_LAG`], whose first differences correlate best, with
/// that correlation.
fn coarse_lag(grid: &Grid) -> Option<(i64, f64)> {
    // First differences once, NaN where either sample is missing.
    let differences = |series: &[Option<f64>]| -> Vec<f64> {
        std::iter::once(f64::NAN)
            .chain(series.windows(2).map(|w| match (w[0], w[1]) {
                (Some(a), Some(b)) => b - a,
                _ => f64::NAN,
            }))
            .collect()
    };
    let (dc, dr) = (differences(&grid.candidate), differences(&grid.reference));
    let n = dc.len() as i64;
    let most = MAX_LAG.min(n / 10);
    let mut best: Option<(i64, f64)> = None;
    for lag in -most..=most {
        let (mut cc, mut c2, mut r2) = (0.0, 0.0, 0.0);
        // Candidate k against reference k − lag, over the k both have.
        let from = lag.max(0) as usize;
        let to = (n + lag.min(0)) as usize;
        for (c, r) in dc[from..to].iter().zip(&dr[(from as i64 - lag) as usize..]) {
            if c.is_finite() && r.is_finite() {
                cc += c * r;
                c2 += c * c;
                r2 += r * r;
            }
        }
        let correlation = cc / (c2 * r2).sqrt();
        if correlation.is_finite() && best.is_none_or(|(_, b)| correlation > b) {
            best = Some((lag, correlation));
        }
    }
    best
}

/// How much wider than a normal one a standard error from `blocks` block sums must be for ±2 of
/// it to cover 95 %: Student's t at 97.5 % with `blocks − 1` degrees of freedom over 1.96.
fn student_factor(blocks: usize) -> f64 {
    const T_975: [f64; 16] = [
        2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
        2.110, 2.101, 2.093,
    ];
    let dof = blocks.saturating_sub(1).clamp(4, 19);
    T_975[dof - 4] / 1.96
}

/// Why no shift could be estimated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NoShift {
    /// The times do not sit on one grid.
    Irregular,
    /// The variations of the two series do not correlate (or one does not vary).
    Uncorrelated,
    /// The fit failed (too few points with neighbours).
    TooFew,
}

impl std::fmt::Display for NoShift {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            NoShift::Irregular => "the times are not on one cadence",
            NoShift::Uncorrelated => "the two series' variations do not correlate",
            NoShift::TooFew => "too few consecutive samples",
        })
    }
}

/// The shift between `candidate` and `reference` paired at `times_s` (s, ascending), with a
/// linear drift in the fit when `drift`.
pub fn estimate_time_shift(
    times_s: &[f64],
    reference: &[f64],
    candidate: &[f64],
    drift: bool,
) -> Result<TimeShift, NoShift> {
    let grid = Grid::of(times_s, reference, candidate).ok_or(NoShift::Irregular)?;
    estimate_on_grid(&grid, drift)
}

/// `series` through the binomial filter `[1, 4, 6, 4, 1]/16` twice — the nine binomial
/// weights of order 8 in one pass (`None` where a neighbour is missing): the same symmetric
/// filter on both series keeps the delay between them and takes away the content near the
/// Nyquist frequency, where a delay between samples is not defined by the samples
/// (interpolators disagree there by hundredths of a sample). The response falls to 6 % at a
/// quarter of the sampling rate.
fn smoothed(series: &[Option<f64>]) -> Vec<Option<f64>> {
    const WEIGHTS: [f64; 9] = [1.0, 8.0, 28.0, 56.0, 70.0, 56.0, 28.0, 8.0, 1.0];
    (0..series.len())
        .map(|k| {
            let mut sum = 0.0;
            for (j, w) in WEIGHTS.iter().enumerate() {
                let index = (k + j).checked_sub(4)?;
                sum += w * (*series.get(index)?)?;
            }
            Some(sum / 256.0)
        })
        .collect()
}

pub(crate) fn estimate_on_grid(grid: &Grid, drift: bool) -> Result<TimeShift, NoShift> {
    let grid = &Grid {
        cadence_s: grid.cadence_s,
        reference: smoothed(&grid.reference),
        candidate: smoothed(&grid.candidate),
    };
    let (lag, correlation) = coarse_lag(grid).ok_or(NoShift::Uncorrelated)?;
    if correlation <= 0.1 {
        return Err(NoShift::Uncorrelated);
    }
    let mean = |s: &[Option<f64>]| {
        let (sum, count) = s
            .iter()
            .flatten()
            .fold((0.0, 0usize), |(a, n), v| (a + v, n + 1));
        sum / count.max(1) as f64
    };
    let level = (mean(&grid.reference), mean(&grid.candidate));
    // One buffer for the shifted reference of every fit.
    let mut scratch = Vec::with_capacity(grid.reference.len());
    let mut fit = |f: f64| Fit::at(grid, f, (level, drift), false, &mut scratch);
    // Newton steps with the measured slope of γ (the secant), within a sample of the lag. γ
    // is nearly linear in f over a sample, so two or three steps reach the root.
    let (low, high) = (lag as f64 - 1.5, lag as f64 + 1.5);
    let mut f = lag as f64;
    let mut current = fit(f).ok_or(NoShift::TooFew)?;
    let mut slope = current.scale();
    let mut measured_slope = None;
    for _ in 0..40 {
        if slope == 0.0 || !slope.is_finite() {
            break;
        }
        let next = (f - current.gamma() / slope).clamp(low, high);
        // A ten-thousandth of a sample: far below any error the data give.
        if (next - f).abs() < 1e-4 {
            break;
        }
        let moved = fit(next).ok_or(NoShift::TooFew)?;
        let measured = (moved.gamma() - current.gamma()) / (next - f);
        if measured.is_finite() && measured != 0.0 {
            slope = measured;
            measured_slope = Some(measured);
        }
        f = next;
        current = moved;
    }
    // The slope at the root: the last secant, which spans the root's neighbourhood; measured
    // across a twentieth of a sample when the first guess was already the root.
    let g = match measured_slope {
        Some(g) => g,
        None => {
            let h = 0.05;
            let after = fit(f + h).ok_or(NoShift::TooFew)?;
            (after.gamma() - current.gamma()) / h
        }
    };
    let at_root = Fit::at(grid, f, (level, drift), true, &mut Vec::new()).ok_or(NoShift::TooFew)?;
    let std_error = at_root.gamma_std_error() / g.abs();
    let cadence_s = grid.cadence_s;
    let std_error_s = if std_error.is_finite() {
        std_error * cadence_s
    } else {
        f64::INFINITY
    };
    Ok(TimeShift {
        shift_s: f * cadence_s,
        std_error_s,
        cadence_s,
        resolvable: std_error_s <= RESOLVABLE_SHARE * cadence_s && g > 0.0,
    })
}

/// `candidate` moved earlier by `shift_s` and read at the reference's times: the pairs
/// `(time, reference, aligned candidate)` where the candidate has the neighbours the
/// interpolation needs.
pub(crate) fn aligned(grid: &Grid, start_s: f64, shift_s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let f = shift_s / grid.cadence_s;
    let fraction = Fraction::of(f, ALIGN_HALF_WIDTH);
    let whole = f.floor() as i64;
    let (mut times, mut reference, mut candidate) = (Vec::new(), Vec::new(), Vec::new());
    for (k, r) in grid.reference.iter().enumerate() {
        if let (Some(r), Some(c)) = (r, fraction.read(&grid.candidate, k as i64 + whole)) {
            times.push(start_s + k as f64 * grid.cadence_s);
            reference.push(*r);
            candidate.push(c);
        }
    }
    (times, reference, candidate)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A field with variations on many scales, sampled at whole seconds.
    fn field(t: f64) -> f64 {
        20_000.0 + 5.0 * (t / 700.0).sin() + 2.0 * (t / 97.0).cos() + 0.7 * (t / 13.0).sin()
    }

    #[test]
    fn interpolation_delays_a_sine_and_is_exact_at_samples() {
        let sine = |frequency: f64| move |x: f64| (std::f64::consts::TAU * frequency * x).sin();
        let samples = |wave: &dyn Fn(f64) -> f64| -> Vec<Option<f64>> {
            (0..64).map(|i| Some(wave(i as f64))).collect()
        };
        // The aligning width at a fifth of the sampling rate; the search's at a tenth (what
        // the smoothing leaves), within the gains their constants state.
        for (half_width, frequency, tolerance) in [
            (ALIGN_HALF_WIDTH, 0.2, 1e-3),
            (SEARCH_HALF_WIDTH, 0.1, 7e-3),
        ] {
            let wave = sine(frequency);
            let series = samples(&wave);
            for u in [20.0, 20.33, 31.5, 40.9] {
                let value = interpolate(&series, u, half_width).expect("inside");
                assert!(
                    (value - wave(u)).abs() < tolerance,
                    "{half_width}, {u}: {value} vs {}",
                    wave(u)
                );
            }
        }
        let series = samples(&sine(0.1));
        assert_eq!(
            interpolate(&series, 2.5, 4),
            None,
            "needs four samples before"
        );
        assert_eq!(interpolate(&series, 63.0, 4), series[63]);
        let mut gap = series.clone();
        gap[25] = None;
        assert_eq!(interpolate(&gap, 22.5, 4), None, "a gap inside the window");
    }

    #[test]
    fn a_known_shift_is_recovered_with_its_sign() {
        for shift in [-2.3, 0.3, 2.3, 7.6] {
            let times: Vec<f64> = (0..3600).map(f64::from).collect();
            let reference: Vec<f64> = times.iter().map(|&t| field(t)).collect();
            // The candidate writes at t the field of t − shift: events appear later.
            let candidate: Vec<f64> = times
                .iter()
                .map(|&t| 1.0003 * field(t - shift) + 4.0)
                .collect();
            let found = estimate_time_shift(&times, &reference, &candidate, true).expect("shift");
            assert!((found.shift_s - shift).abs() < 0.01, "{shift}: {found:?}");
            assert!(found.resolvable, "{found:?}");
            assert_eq!(found.cadence_s, 1.0);
        }
    }

    #[test]
    fn unrelated_series_have_no_shift() {
        let times: Vec<f64> = (0..600).map(f64::from).collect();
        let reference: Vec<f64> = times.iter().map(|&t| field(t)).collect();
        let flat = vec![21_000.0; 600];
        assert_eq!(
            estimate_time_shift(&times, &reference, &flat, true),
            Err(NoShift::Uncorrelated)
        );
        let uneven = [0.0, 1.0, 1.7, 3.0];
        assert_eq!(
            estimate_time_shift(&uneven, &[1.0; 4], &[1.0; 4], true),
            Err(NoShift::Irregular)
        );
    }
}
