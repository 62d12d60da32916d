//! Why a line of a reference magnetometer cannot be read.

use thiserror::Error;

use super::line::{F_MAX_NT, F_MIN_NT, ReferenceInstrument};

/// What is wrong with a reference-magnetometer line. Texts are the offending field as received.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ReferenceLineError {
    #[error("empty line")]
    Empty,
    #[error(
        "{found} field(s) in a {layout} line, expected {expected} \
         (`MM-DD-YYYY hhmmss F [QQ]` or `hhmmss.s F [qq | gradient]`)"
    )]
    WrongFieldCount {
        /// `dated` or `time-of-day`.
        layout: &'static str,
        found: usize,
        expected: &'static str,
    },
    #[error("bad date {0:?}: expected MM-DD-YYYY, a calendar date")]
    BadDate(String),
    #[error("bad time {0:?}: expected hhmmss or hhmmss.s (up to 9 decimals)")]
    BadTime(String),
    #[error("time {0:?} is out of range: hours 00-23, minutes and seconds 00-59")]
    TimeOutOfRange(String),
    #[error("total field {0:?} is not a number: expected digits with an optional decimal point")]
    BadField(String),
    #[error(
        "total field {0} nT is outside the plausible range {min}-{max} nT",
        min = F_MIN_NT,
        max = F_MAX_NT
    )]
    FieldOutOfRange(f64),
    #[error("quality {0:?} is not a number from 0 to 65535")]
    BadQuality(String),
    #[error(
        "field after F {0:?} is neither a quality figure (digits) nor a gradient (signed or \
         decimal number)"
    )]
    BadQualityOrGradient(String),
    #[error("a {instrument} does not send {what}")]
    NotFromInstrument {
        instrument: ReferenceInstrument,
        /// What the line holds that the instrument never sends.
        what: &'static str,
    },
}
