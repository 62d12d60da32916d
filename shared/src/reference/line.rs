//! What one reference-magnetometer line says, and putting a time of day on a date.

use std::fmt;

use chrono::{DateTime, NaiveDate, NaiveTime, Utc};
use serde::{Deserialize, Serialize};

use crate::api::ReferenceSource;

/// Smallest total field accepted (nT): below the weakest geomagnetic field (≈ 22 000 nT in the
/// South Atlantic Anomaly) with margin; a smaller F is a garbled line or a failed measurement.
pub const F_MIN_NT: f64 = 15_000.0;
/// Largest total field accepted (nT): above the strongest geomagnetic field (≈ 67 000 nT near
/// the magnetic poles) with margin for magnetic anomalies.
pub const F_MAX_NT: f64 = 120_000.0;

/// Which reference magnetometer sends the lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceInstrument {
    /// GEM GSM-90 Overhauser (older firmware with a date, or v7 with time of day and quality).
    Gsm90,
    /// GEM GSM-19 (real-time output: time of day, F, quality or gradient).
    Gsm19,
}

impl ReferenceInstrument {
    /// The source to record in a [`crate::api::ReferenceReading`].
    pub fn source(self) -> ReferenceSource {
        match self {
            ReferenceInstrument::Gsm90 => ReferenceSource::Gsm90,
            ReferenceInstrument::Gsm19 => ReferenceSource::Gsm19,
        }
    }
}

impl fmt::Display for ReferenceInstrument {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ReferenceInstrument::Gsm90 => "GSM-90",
            ReferenceInstrument::Gsm19 => "GSM-19",
        })
    }
}

/// When a line says it was measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReferenceTime {
    /// A full UT date and time (GSM-90 older firmware).
    Utc(DateTime<Utc>),
    /// Only the UT time of day (GSM-90 v7, GSM-19): the date comes from the receiver.
    TimeOfDay(NaiveTime),
}

impl ReferenceTime {
    /// The time on `date` (a full date and time is returned as it is).
    pub fn on_date(&self, date: NaiveDate) -> DateTime<Utc> {
        match *self {
            ReferenceTime::Utc(time) => time,
            ReferenceTime::TimeOfDay(time) => date.and_time(time).and_utc(),
        }
    }

    /// The time, with a time of day put on the day that brings it closest to `received_at`,
    /// the receiving computer's UTC clock when the line arrived (see [`resolve_time_of_day`]).
    pub fn resolve(&self, received_at: DateTime<Utc>) -> DateTime<Utc> {
        match *self {
            ReferenceTime::Utc(time) => time,
            ReferenceTime::TimeOfDay(time) => resolve_time_of_day(time, received_at),
        }
    }
}

/// Puts a UT time of day on the day before, of, or after `received_at`, whichever brings it
/// closest to `received_at`: a line stamped `235959.9` that arrives at 00:00:00.3 belongs to
/// the previous day, and a line stamped `000000.1` that arrives at 23:59:59.9 (a magnetometer
/// clock running slightly ahead) to the next. At exactly twelve hours either way the earlier
/// day wins, since a line is sent after it is measured.
pub fn resolve_time_of_day(time: NaiveTime, received_at: DateTime<Utc>) -> DateTime<Utc> {
    let day = received_at.date_naive();
    [day.pred_opt(), Some(day), day.succ_opt()]
        .into_iter()
        .flatten()
        .map(|date| date.and_time(time).and_utc())
        .min_by_key(|candidate| {
            let distance = (*candidate - received_at).abs();
            (distance, *candidate > received_at)
        })
        // The receiving day itself is always a candidate.
        .unwrap_or_else(|| day.and_time(time).and_utc())
}

/// The two line layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LineLayout {
    /// `MM-DD-YYYY hhmmss  F [QQ]`: GSM-90 older firmware.
    Dated,
    /// `hhmmss.s F [qq | gradient]`: GSM-90 v7 and GSM-19.
    TimeOfDay,
}

/// One parsed line of a reference magnetometer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceLine {
    /// When the reading was taken, as the line states it.
    pub time: ReferenceTime,
    /// Total field F (nT).
    pub f_nt: f64,
    /// The instrument's quality figure (GSM-90 `QQ`/`qq`, GSM-19 `qq`), when sent.
    pub quality: Option<u16>,
    /// The gradient (GSM-19 gradiometer, nT/m), when sent instead of a quality figure.
    pub gradient: Option<f64>,
}

impl ReferenceLine {
    /// Which layout the line has.
    pub fn layout(&self) -> LineLayout {
        match self.time {
            ReferenceTime::Utc(_) => LineLayout::Dated,
            ReferenceTime::TimeOfDay(_) => LineLayout::TimeOfDay,
        }
    }

    /// The instrument that most likely sent a line of this shape, when none is configured: a
    /// dated line or a time-of-day line with a quality figure is a GSM-90 (the observatory
    /// standard); a gradient, or F alone, is a GSM-19.
    pub fn likely_instrument(&self) -> ReferenceInstrument {
        match (self.layout(), self.quality) {
            (LineLayout::Dated, _) | (LineLayout::TimeOfDay, Some(_)) => ReferenceInstrument::Gsm90,
            (LineLayout::TimeOfDay, None) => ReferenceInstrument::Gsm19,
        }
    }

    /// Whether `instrument` can send this line: a GSM-90 sends no gradient and a GSM-19 no date.
    pub fn check_instrument(
        &self,
        instrument: ReferenceInstrument,
    ) -> Result<(), super::ReferenceLineError> {
        let what = match instrument {
            ReferenceInstrument::Gsm90 if self.gradient.is_some() => Some("a gradient"),
            ReferenceInstrument::Gsm19 if self.layout() == LineLayout::Dated => Some("a date"),
            _ => None,
        };
        match what {
            Some(what) => Err(super::ReferenceLineError::NotFromInstrument { instrument, what }),
            None => Ok(()),
        }
    }
}
