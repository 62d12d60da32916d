//! Lines of the reference scalar magnetometers that stand on the pillar beside the LEMI-025:
//! the GEM GSM-90 Overhauser and the GEM GSM-19, both sending ASCII lines at 115200 baud.
//!
//! Layouts read (whitespace between fields may be any run of spaces or tabs):
//! - GSM-90, older firmware: `MM-DD-YYYY hhmmss  FFFFF.FF QQ` (a full UT date and time);
//! - GSM-90 v7: `hhmmss.s F qq` (time of day only);
//! - GSM-19 real-time output: `hhmmss.s F [qq | gradient]` (time of day only).
//!
//! The layout is recognised per line: a first field with `-` is a date. After the field F, a
//! field of digits only is a quality figure and a signed or decimal number is a gradient.
//! Time-of-day lines carry no date: the caller puts them on a day, normally with
//! [`ReferenceTime::resolve`] against the UTC clock of the receiving computer, which handles
//! the midnight wrap.
//!
//! Pure: no I/O, no clock.

mod error;
mod format;
mod line;
mod parse;

#[cfg(test)]
mod tests;

pub use error::ReferenceLineError;
pub use line::{
    F_MAX_NT, F_MIN_NT, LineLayout, ReferenceInstrument, ReferenceLine, ReferenceTime,
    resolve_time_of_day,
};
pub use parse::{parse_reference_line, parse_reference_line_from};
