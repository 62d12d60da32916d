//! The ten samples of a frame, stamped in time.
//!
//! Reading *i* (0‥=9) belongs to `GPS mark − shift + i·0.1 s`: the instrument assigns a frame to
//! the nearest GPS second mark, and the PC software must take the shift (0.3 s per the vendor)
//! off. The shift is a parameter so that it can be confirmed on an instrument.

use chrono::{DateTime, TimeDelta, Utc};

use super::frame::{DataFrame, READINGS_PER_FRAME};
use super::time::TimeError;

/// The vendor's shift between a frame's GPS mark and its first reading: 0.3 s.
pub const DEFAULT_TIME_SHIFT: TimeDelta = TimeDelta::milliseconds(300);

/// Time between two readings (10 Hz).
pub const SAMPLE_INTERVAL: TimeDelta = TimeDelta::milliseconds(100);

/// One 10 Hz reading of a frame in physical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Position in the frame, 0‥=9.
    pub index: usize,
    /// When it was measured (UTC).
    pub time: DateTime<Utc>,
    /// Variation X, Y, Z in nT: what the instrument reads after compensation.
    pub variation_nt: [f64; 3],
    /// Compensation (bias) field X, Y, Z in nT, the same for the whole frame.
    pub bias_nt: [f64; 3],
    /// Full field X, Y, Z in nT: variation − bias (MagPy's convention: the bias opposes the
    /// ambient field).
    pub field_nt: [f64; 3],
}

impl DataFrame {
    /// Time of reading `index` given the shift (see the module documentation).
    pub fn sample_time(&self, index: usize, shift: TimeDelta) -> Result<DateTime<Utc>, TimeError> {
        let mark = self.time_mark.to_utc()?;
        let index = i32::try_from(index).map_err(|_| TimeError::OutOfRange)?;
        let offset = SAMPLE_INTERVAL
            .checked_mul(index)
            .and_then(|step| step.checked_sub(&shift))
            .ok_or(TimeError::OutOfRange)?;
        mark.checked_add_signed(offset).ok_or(TimeError::OutOfRange)
    }

    /// The ten readings with their times and physical values, oldest first.
    pub fn samples(&self, shift: TimeDelta) -> Result<[Sample; READINGS_PER_FRAME], TimeError> {
        let first = self.sample_time(0, shift)?;
        let bias_nt = self.bias_nt();
        let variations = self.variations_nt();
        let mut samples = [Sample {
            index: 0,
            time: first,
            variation_nt: [0.0; 3],
            bias_nt,
            field_nt: [0.0; 3],
        }; READINGS_PER_FRAME];
        let mut time = first;
        for (index, (sample, variation_nt)) in samples.iter_mut().zip(variations).enumerate() {
            sample.index = index;
            sample.time = time;
            sample.variation_nt = variation_nt;
            sample.field_nt = [
                variation_nt[0] - bias_nt[0],
                variation_nt[1] - bias_nt[1],
                variation_nt[2] - bias_nt[2],
            ];
            time = time
                .checked_add_signed(SAMPLE_INTERVAL)
                .ok_or(TimeError::OutOfRange)?;
        }
        Ok(samples)
    }
}
