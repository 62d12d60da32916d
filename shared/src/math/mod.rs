//! Calibration math: K1 (DAC slope), K2 (ADC slope), nulling and reading windows.
//!
//! One file per idea: [`k1`] the parallel/antiparallel DAC slope and its uncertainty, [`null`]
//! the one-step null, [`window`] reading and reference-field windows, [`k2`] the ADC slope
//! transferred from K1, [`drift`] the drift correction of a K measurement.

pub mod coverage;
pub mod drift;
pub mod k1;
pub mod k2;
pub mod null;
pub mod window;

pub use drift::{K2DriftCorrection, K2DriftWindows};

use chrono::{DateTime, Utc};
use thiserror::Error;

/// Why a calibration formula cannot give a number.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MathError {
    #[error("DAC1 and DAC2 are equal ({0}): the two positions must have different DAC codes")]
    EqualDacCodes(i32),
    #[error("{name} is not a finite number ({value})")]
    NotFinite { name: &'static str, value: f64 },
    #[error("{name} must not be negative ({value})")]
    Negative { name: &'static str, value: f64 },
    #[error("{name} must be positive ({value} nT)")]
    NotPositive { name: &'static str, value: f64 },
    #[error("{name} is zero: it divides the formula")]
    Zero { name: &'static str },
    #[error(
        "DAC code {code} for {name} is outside the 16-bit range {min}..={max}",
        min = i16::MIN,
        max = i16::MAX
    )]
    DacOutOfRange { name: &'static str, code: i64 },
    #[error("{name} reading {reading_nt} nT is outside the ±{range_nt} nT measuring range")]
    ReadingOutOfRange {
        name: &'static str,
        reading_nt: f64,
        range_nt: f64,
    },
    #[error(
        "the transverse readings ({transverse_nt} nT in quadrature) exceed the total field \
         {field_nt} nT in the {position} position"
    )]
    TransverseExceedsField {
        position: &'static str,
        field_nt: f64,
        transverse_nt: f64,
    },
    #[error("window end {end} is before its start {start}")]
    ReversedInterval {
        start: DateTime<Utc>,
        end: DateTime<Utc>,
    },
    #[error(
        "{name}: {count} sample(s) left in the window ({in_interval} in the interval, \
         {settling} dropped for settling); at least {required} needed"
    )]
    TooFewSamples {
        name: &'static str,
        count: usize,
        in_interval: usize,
        settling: usize,
        required: usize,
    },
    #[error("{name} has no samples")]
    NoSamples { name: &'static str },
    #[error("{name}: sample {index} is not a finite number ({value})")]
    NonFiniteSample {
        name: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{name} ({seconds} s) moves a time outside the representable range")]
    TimeOutOfRange { name: &'static str, seconds: f64 },
    #[error("the least-squares line through the three K2 points is singular (all x equal)")]
    SingularFit,
    #[error(
        "the K measurement windows are out of order: the {earlier} (last sample {earlier_last}) \
         must end before the {later} starts (first sample {later_first}); the sequence is \
         DAC0 before, DAC+, DAC0 between, DAC−, DAC0 after"
    )]
    WindowsOutOfOrder {
        earlier: &'static str,
        later: &'static str,
        earlier_last: DateTime<Utc>,
        later_first: DateTime<Utc>,
    },
}

pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, MathError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MathError::NotFinite { name, value })
    }
}

/// A finite value that is ≥ 0 (an uncertainty, a standard deviation, a tolerance).
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, MathError> {
    let v = finite(name, value)?;
    if v < 0.0 {
        Err(MathError::Negative { name, value: v })
    } else {
        Ok(v)
    }
}

/// A finite, non-zero divisor.
pub(crate) fn non_zero(name: &'static str, value: f64) -> Result<f64, MathError> {
    let v = finite(name, value)?;
    if v == 0.0 {
        Err(MathError::Zero { name })
    } else {
        Ok(v)
    }
}
