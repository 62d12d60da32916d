//! Reading windows: the averages every calibration number is made of.
//!
//! A reading window is the set of samples (UT time, value in nT) between a start and an end
//! time, minus the samples that follow a DAC change too closely: the instrument's feedback loop
//! and FIR filter need time to settle after a step (the report: the filter is only valid for
//! changes under 150 nT in 0.5 s). The reference-field window is the same statistics over the
//! scalar magnetometer's total field F, with no settling. The storm check is the range of F over
//! the whole procedure.

use chrono::{DateTime, TimeDelta, Utc};
use serde::{Deserialize, Serialize};

use super::{MathError, non_negative};

/// One sample of a time series: a reading of the instrument or of the reference magnetometer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// UT time of the sample.
    pub time: DateTime<Utc>,
    /// Value in nT.
    pub value_nt: f64,
}

impl Sample {
    /// A sample at `time` with value `value_nt`.
    pub fn new(time: DateTime<Utc>, value_nt: f64) -> Self {
        Sample { time, value_nt }
    }
}

/// Statistics of the samples of one window: what gets recorded for every average.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowStats {
    /// Number of samples averaged.
    pub count: usize,
    /// Arithmetic mean (nT).
    pub mean_nt: f64,
    /// Sample standard deviation (n − 1 denominator, nT); `None` for a single sample.
    pub std_dev_nt: Option<f64>,
    /// Smallest sample (nT).
    pub min_nt: f64,
    /// Largest sample (nT).
    pub max_nt: f64,
    /// Time of the first sample averaged.
    pub first: DateTime<Utc>,
    /// Time of the last sample averaged.
    pub last: DateTime<Utc>,
}

/// The spread of a window mean: what its standard error is made of.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSpread {
    /// Sample standard deviation (nT).
    pub std_dev_nt: f64,
    /// Number of samples averaged.
    pub count: usize,
}

impl MeanSpread {
    /// Standard error of the mean, `s / √n` (nT); the samples are taken as independent.
    pub fn standard_error_nt(&self) -> f64 {
        if self.count == 0 {
            f64::INFINITY
        } else {
            self.std_dev_nt / (self.count as f64).sqrt()
        }
    }
}

impl WindowStats {
    /// Statistics of all of `samples` (`name` says which series, for errors).
    pub fn from_samples(name: &'static str, samples: &[Sample]) -> Result<WindowStats, MathError> {
        let (first, rest) = samples.split_first().ok_or(MathError::NoSamples { name })?;
        let mut sum = 0.0;
        let mut min_nt = f64::INFINITY;
        let mut max_nt = f64::NEG_INFINITY;
        let mut first_time = first.time;
        let mut last_time = first.time;
        for (index, s) in samples.iter().enumerate() {
            if !s.value_nt.is_finite() {
                return Err(MathError::NonFiniteSample {
                    name,
                    index,
                    value: s.value_nt,
                });
            }
            sum += s.value_nt;
            min_nt = min_nt.min(s.value_nt);
            max_nt = max_nt.max(s.value_nt);
            first_time = first_time.min(s.time);
            last_time = last_time.max(s.time);
        }
        let count = rest.len() + 1;
        let mean_nt = sum / count as f64;
        // Two-pass variance: the values are ~47 000 nT with sub-nT spread, so summing squares
        // of raw values would lose the spread to cancellation.
        let std_dev_nt = (count > 1).then(|| {
            let ss: f64 = samples.iter().map(|s| (s.value_nt - mean_nt).powi(2)).sum();
            (ss / (count as f64 - 1.0)).sqrt()
        });
        Ok(WindowStats {
            count,
            mean_nt,
            std_dev_nt,
            min_nt,
            max_nt,
            first: first_time,
            last: last_time,
        })
    }

    /// Standard deviation and count, if the window has at least two samples.
    pub fn spread(&self) -> Option<MeanSpread> {
        self.std_dev_nt.map(|std_dev_nt| MeanSpread {
            std_dev_nt,
            count: self.count,
        })
    }

    /// Standard error of the mean (nT), if the window has at least two samples.
    pub fn standard_error_nt(&self) -> Option<f64> {
        self.spread().map(|s| s.standard_error_nt())
    }

    /// `max − min` (nT).
    pub fn range_nt(&self) -> f64 {
        self.max_nt - self.min_nt
    }
}

/// `seconds` as a time delta, rounded to the microsecond.
pub(crate) fn seconds_delta(name: &'static str, seconds: f64) -> Result<TimeDelta, MathError> {
    let s = non_negative(name, seconds)?;
    let micros = (s * 1e6).round();
    if micros > i64::MAX as f64 / 2.0 {
        return Err(MathError::TimeOutOfRange { name, seconds: s });
    }
    Ok(TimeDelta::microseconds(micros as i64))
}

/// The interval of `length_s` seconds centred on `time`: the reference window of a record.
pub fn centred_interval(
    time: DateTime<Utc>,
    length_s: f64,
) -> Result<(DateTime<Utc>, DateTime<Utc>), MathError> {
    let half = seconds_delta("reference window length", length_s / 2.0)?;
    let out_of_range = MathError::TimeOutOfRange {
        name: "reference window length",
        seconds: length_s,
    };
    let start = time.checked_sub_signed(half).ok_or(out_of_range.clone())?;
    let end = time.checked_add_signed(half).ok_or(out_of_range)?;
    Ok((start, end))
}

/// Statistics of the samples in `[start, end]` that are at least `settling_s` seconds after
/// the latest DAC change at or before them; at least `min_count` of them are required.
///
/// `dac_changes` are the UT times at which a DAC code was sent (any order). A sample exactly
/// `settling_s` after a change is kept.
pub fn reading_window(
    name: &'static str,
    samples: &[Sample],
    dac_changes: &[DateTime<Utc>],
    start: DateTime<Utc>,
    end: DateTime<Utc>,
    settling_s: f64,
    min_count: usize,
) -> Result<WindowStats, MathError> {
    if end < start {
        return Err(MathError::ReversedInterval { start, end });
    }
    let settling = seconds_delta("settling time", settling_s)?;
    let mut in_interval = 0;
    let mut dropped = 0;
    let kept: Vec<Sample> = samples
        .iter()
        .filter(|s| s.time >= start && s.time <= end)
        .filter(|s| {
            in_interval += 1;
            let last_change = dac_changes.iter().filter(|c| **c <= s.time).max();
            let settled = match last_change {
                None => true,
                Some(change) => s.time - *change >= settling,
            };
            if !settled {
                dropped += 1;
            }
            settled
        })
        .copied()
        .collect();
    if kept.len() < min_count.max(1) {
        return Err(MathError::TooFewSamples {
            name,
            count: kept.len(),
            in_interval,
            settling: dropped,
            required: min_count.max(1),
        });
    }
    WindowStats::from_samples(name, &kept)
}

/// The reference total field over `[start, end]`: statistics of the scalar magnetometer's
/// samples in that interval (no settling: the reference is not stepped). At least `min_count`
/// samples are required.
pub fn reference_window(
    samples: &[Sample],
    start: DateTime<Utc>,
    end: DateTime<Utc>,
    min_count: usize,
) -> Result<WindowStats, MathError> {
    reading_window(
        "reference F window",
        samples,
        &[],
        start,
        end,
        0.0,
        min_count,
    )
}

/// Whether the field was quiet enough for a calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldVerdict {
    /// The range is within the limit.
    Quiet,
    /// The range exceeds the limit: a magnetic storm or a disturbance; do not calibrate.
    Disturbed,
}

/// The storm check: the range of the reference total field over the samples seen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldRangeCheck {
    /// Smallest F (nT).
    pub min_nt: f64,
    /// Largest F (nT).
    pub max_nt: f64,
    /// `max − min` (nT).
    pub range_nt: f64,
    /// The limit it is compared with (nT).
    pub limit_nt: f64,
    /// Number of samples the range is taken over.
    pub count: usize,
    /// First and last sample time.
    pub first: DateTime<Utc>,
    pub last: DateTime<Utc>,
    /// `Quiet` when `range_nt ≤ limit_nt`.
    pub verdict: FieldVerdict,
}

impl FieldRangeCheck {
    /// True when the field was quiet.
    pub fn is_quiet(&self) -> bool {
        self.verdict == FieldVerdict::Quiet
    }
}

/// Running extremes of the reference field over a procedure: the storm check accumulates them
/// as reference data arrive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldExtremes {
    pub min_nt: f64,
    pub max_nt: f64,
    pub count: usize,
    pub first: DateTime<Utc>,
    pub last: DateTime<Utc>,
}

impl FieldExtremes {
    /// Extremes of `samples`.
    pub fn from_samples(samples: &[Sample]) -> Result<FieldExtremes, MathError> {
        let stats = WindowStats::from_samples("reference F", samples)?;
        Ok(FieldExtremes {
            min_nt: stats.min_nt,
            max_nt: stats.max_nt,
            count: stats.count,
            first: stats.first,
            last: stats.last,
        })
    }

    /// These extremes and those of `other` together.
    pub fn merged(&self, other: &FieldExtremes) -> FieldExtremes {
        FieldExtremes {
            min_nt: self.min_nt.min(other.min_nt),
            max_nt: self.max_nt.max(other.max_nt),
            count: self.count + other.count,
            first: self.first.min(other.first),
            last: self.last.max(other.last),
        }
    }

    /// The storm check against `limit_nt`.
    pub fn check(&self, limit_nt: f64) -> FieldRangeCheck {
        let range_nt = self.max_nt - self.min_nt;
        FieldRangeCheck {
            min_nt: self.min_nt,
            max_nt: self.max_nt,
            range_nt,
            limit_nt,
            count: self.count,
            first: self.first,
            last: self.last,
            verdict: if range_nt <= limit_nt {
                FieldVerdict::Quiet
            } else {
                FieldVerdict::Disturbed
            },
        }
    }
}

/// The storm check over `samples`: range of F against `limit_nt` (the report: 2000 nT).
pub fn field_range_check(samples: &[Sample], limit_nt: f64) -> Result<FieldRangeCheck, MathError> {
    let limit = non_negative("field range limit", limit_nt)?;
    Ok(FieldExtremes::from_samples(samples)?.check(limit))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(seconds: i64) -> DateTime<Utc> {
        DateTime::from_timestamp(1_426_000_000 + seconds, 0).expect("valid time")
    }

    fn series(values: &[(i64, f64)]) -> Vec<Sample> {
        values.iter().map(|&(s, v)| Sample::new(t(s), v)).collect()
    }

    #[test]
    fn statistics_of_a_small_window() {
        // Values 1, 2, 3, 4: mean 2.5, sample variance (2.25+0.25+0.25+2.25)/3 = 5/3.
        let s = series(&[(0, 1.0), (1, 2.0), (2, 3.0), (3, 4.0)]);
        let w = WindowStats::from_samples("test", &s).expect("samples");
        assert_eq!(w.count, 4);
        assert_eq!(w.mean_nt, 2.5);
        let sd = w.std_dev_nt.expect("four samples");
        assert!((sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!((w.min_nt, w.max_nt), (1.0, 4.0));
        assert_eq!((w.first, w.last), (t(0), t(3)));
        let se = w.standard_error_nt().expect("four samples");
        assert!((se - sd / 2.0).abs() < 1e-15);
    }

    #[test]
    fn std_dev_keeps_sub_nt_spread_on_a_large_field() {
        let s = series(&[(0, 47_000.001), (1, 47_000.003)]);
        let w = WindowStats::from_samples("F", &s).expect("samples");
        // Two values 0.002 apart: s = 0.002/√2.
        let sd = w.std_dev_nt.expect("two samples");
        assert!((sd - 0.002 / 2f64.sqrt()).abs() < 1e-9, "sd {sd}");
    }

    #[test]
    fn single_sample_has_no_std_dev() {
        let w = WindowStats::from_samples("x", &series(&[(0, 5.0)])).expect("one sample");
        assert_eq!(w.std_dev_nt, None);
        assert_eq!(w.standard_error_nt(), None);
    }

    #[test]
    fn empty_and_non_finite_inputs_are_named() {
        assert_eq!(
            WindowStats::from_samples("B+", &[]),
            Err(MathError::NoSamples { name: "B+" })
        );
        let err =
            WindowStats::from_samples("B+", &series(&[(0, 1.0), (1, f64::NAN)])).expect_err("NaN");
        assert!(matches!(
            err,
            MathError::NonFiniteSample {
                name: "B+",
                index: 1,
                ..
            }
        ));
    }

    #[test]
    fn settling_after_the_last_dac_change_is_excluded() {
        // 1 Hz samples 0..=30 s; the value is 100 before the step at 10 s and 200 after, with a
        // transient of 150 in the two seconds after the step.
        let s: Vec<Sample> = (0..=30)
            .map(|i| {
                let v = match i {
                    0..=9 => 100.0,
                    10..=11 => 150.0,
                    _ => 200.0,
                };
                Sample::new(t(i), v)
            })
            .collect();
        let w = reading_window("B+", &s, &[t(10)], t(0), t(30), 5.0, 1).expect("samples");
        // Kept: 0..=9 (no change before them) and 15..=30.
        assert_eq!(w.count, 10 + 16);
        assert_eq!(w.first, t(0));
        let expected_mean = (10.0 * 100.0 + 16.0 * 200.0) / 26.0;
        assert!((w.mean_nt - expected_mean).abs() < 1e-12);
        // Restricting to after the step gives the settled level only.
        let w = reading_window("B+", &s, &[t(10)], t(10), t(30), 5.0, 1).expect("samples");
        assert_eq!(w.count, 16);
        assert_eq!(w.mean_nt, 200.0);
        assert_eq!(w.first, t(15));
    }

    #[test]
    fn a_sample_exactly_at_the_settling_time_is_kept_and_older_changes_do_not_matter() {
        let s = series(&[(20, 1.0), (24, 2.0), (25, 3.0)]);
        // Changes at 0 (long ago) and 15: settled from 25 on.
        let w = reading_window("x", &s, &[t(15), t(0)], t(0), t(40), 10.0, 1).expect("sample");
        assert_eq!(w.count, 1);
        assert_eq!(w.mean_nt, 3.0);
    }

    #[test]
    fn too_few_settled_samples_is_an_error_with_counts() {
        let s = series(&[(0, 1.0), (1, 1.0), (2, 1.0), (3, 1.0)]);
        let err = reading_window("B-", &s, &[t(1)], t(1), t(3), 10.0, 2).expect_err("settling");
        assert_eq!(
            err,
            MathError::TooFewSamples {
                name: "B-",
                count: 0,
                in_interval: 3,
                settling: 3,
                required: 2
            }
        );
    }

    #[test]
    fn reversed_interval_is_an_error() {
        let err = reading_window("x", &[], &[], t(5), t(1), 0.0, 1).expect_err("reversed");
        assert_eq!(
            err,
            MathError::ReversedInterval {
                start: t(5),
                end: t(1)
            }
        );
    }

    #[test]
    fn reference_window_is_the_mean_of_f_in_the_interval() {
        let s = series(&[
            (0, 46_990.0),
            (60, 47_000.0),
            (120, 47_002.0),
            (180, 47_100.0),
        ]);
        let w = reference_window(&s, t(30), t(150), 2).expect("two samples");
        assert_eq!(w.count, 2);
        assert_eq!(w.mean_nt, 47_001.0);
        let (a, b) = centred_interval(t(120), 300.0).expect("interval");
        assert_eq!((a, b), (t(-30), t(270)));
        let w = reference_window(&s, a, b, 2).expect("samples");
        // 0, 60, 120 and 180 s fall in [−30, 270].
        assert_eq!(w.count, 4);
        assert_eq!(w.mean_nt, (46_990.0 + 47_000.0 + 47_002.0 + 47_100.0) / 4.0);
    }

    #[test]
    fn storm_check_compares_the_range_with_the_limit() {
        let quiet = series(&[(0, 47_000.0), (60, 48_999.5), (120, 47_500.0)]);
        let check = field_range_check(&quiet, 2000.0).expect("samples");
        assert_eq!(check.range_nt, 1999.5);
        assert_eq!(check.verdict, FieldVerdict::Quiet);
        let storm = series(&[(0, 47_000.0), (60, 49_000.5)]);
        let check = field_range_check(&storm, 2000.0).expect("samples");
        assert_eq!(check.range_nt, 2000.5);
        assert_eq!(check.verdict, FieldVerdict::Disturbed);
        assert!(!check.is_quiet());
    }

    #[test]
    fn extremes_merge_over_the_procedure() {
        let a = FieldExtremes::from_samples(&series(&[(0, 47_000.0), (10, 47_010.0)]))
            .expect("samples");
        let b = FieldExtremes::from_samples(&series(&[(100, 46_990.0)])).expect("sample");
        let m = a.merged(&b);
        assert_eq!((m.min_nt, m.max_nt, m.count), (46_990.0, 47_010.0, 3));
        assert_eq!((m.first, m.last), (t(0), t(100)));
        assert_eq!(m.check(15.0).verdict, FieldVerdict::Disturbed);
        assert_eq!(m.check(20.0).verdict, FieldVerdict::Quiet);
    }
}
