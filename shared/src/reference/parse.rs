//! Reading one line of a GSM-90 or GSM-19, recognising its layout.

use chrono::{NaiveDate, NaiveTime};

use super::error::ReferenceLineError;
use super::line::{F_MAX_NT, F_MIN_NT, ReferenceInstrument, ReferenceLine, ReferenceTime};

/// Reads a line of either instrument, recognising the layout from the line itself (see the
/// [module documentation](super)). Leading and trailing whitespace, including `\r`, is ignored.
pub fn parse_reference_line(line: &str) -> Result<ReferenceLine, ReferenceLineError> {
    let fields: Vec<&str> = line.split_ascii_whitespace().collect();
    let first = *fields.first().ok_or(ReferenceLineError::Empty)?;
    if first.contains('-') {
        parse_dated(&fields)
    } else {
        parse_time_of_day(&fields)
    }
}

/// [`parse_reference_line`] for a line known to come from `instrument`: also rejects what that
/// instrument never sends (a gradient from a GSM-90, a date from a GSM-19).
pub fn parse_reference_line_from(
    line: &str,
    instrument: ReferenceInstrument,
) -> Result<ReferenceLine, ReferenceLineError> {
    let parsed = parse_reference_line(line)?;
    parsed.check_instrument(instrument)?;
    Ok(parsed)
}

/// `MM-DD-YYYY hhmmss F [QQ]`.
fn parse_dated(fields: &[&str]) -> Result<ReferenceLine, ReferenceLineError> {
    let &[date, time, f, ref rest @ ..] = fields else {
        return Err(wrong_count("dated", fields.len(), "3 or 4"));
    };
    let quality = match rest {
        [] => None,
        [quality] => Some(parse_quality(quality)?),
        _ => return Err(wrong_count("dated", fields.len(), "3 or 4")),
    };
    let date = parse_date(date)?;
    let time = parse_time(time)?;
    Ok(ReferenceLine {
        time: ReferenceTime::Utc(date.and_time(time).and_utc()),
        f_nt: parse_field(f)?,
        quality,
        gradient: None,
    })
}

/// `hhmmss.s F [qq | gradient]`.
fn parse_time_of_day(fields: &[&str]) -> Result<ReferenceLine, ReferenceLineError> {
    let &[time, f, ref rest @ ..] = fields else {
        return Err(wrong_count("time-of-day", fields.len(), "2 or 3"));
    };
    let (quality, gradient) = match rest {
        [] => (None, None),
        [extra] if is_digits(extra) => (Some(parse_quality(extra)?), None),
        [extra] => (None, Some(parse_gradient(extra)?)),
        _ => return Err(wrong_count("time-of-day", fields.len(), "2 or 3")),
    };
    let time = parse_time(time)?;
    Ok(ReferenceLine {
        time: ReferenceTime::TimeOfDay(time),
        f_nt: parse_field(f)?,
        quality,
        gradient,
    })
}

fn wrong_count(layout: &'static str, found: usize, expected: &'static str) -> ReferenceLineError {
    ReferenceLineError::WrongFieldCount {
        layout,
        found,
        expected,
    }
}

fn is_digits(text: &str) -> bool {
    !text.is_empty() && text.bytes().all(|b| b.is_ascii_digit())
}

/// Two ASCII digits as a number.
fn two_digits(bytes: &[u8]) -> u32 {
    u32::from(bytes[0] - b'0') * 10 + u32::from(bytes[1] - b'0')
}

/// `MM-DD-YYYY`, a calendar date.
fn parse_date(text: &str) -> Result<NaiveDate, ReferenceLineError> {
    let bad = || ReferenceLineError::BadDate(text.into());
    let bytes = text.as_bytes();
    let shaped = bytes.len() == 10
        && bytes[2] == b'-'
        && bytes[5] == b'-'
        && [0, 1, 3, 4, 6, 7, 8, 9]
            .iter()
            .all(|&i| bytes[i].is_ascii_digit());
    if !shaped {
        return Err(bad());
    }
    let month = two_digits(&bytes[0..2]);
    let day = two_digits(&bytes[3..5]);
    let year = two_digits(&bytes[6..8]) * 100 + two_digits(&bytes[8..10]);
    // A four-digit year always fits an i32.
    NaiveDate::from_ymd_opt(year as i32, month, day).ok_or_else(bad)
}

/// `hhmmss` with an optional decimal fraction of 1 to 9 digits.
fn parse_time(text: &str) -> Result<NaiveTime, ReferenceLineError> {
    let bad = || ReferenceLineError::BadTime(text.into());
    let bytes = text.as_bytes();
    let (whole, fraction) = match text.split_once('.') {
        Some((whole, fraction)) => (whole.as_bytes(), Some(fraction)),
        None => (bytes, None),
    };
    if whole.len() != 6 || !whole.iter().all(u8::is_ascii_digit) {
        return Err(bad());
    }
    let nanos = match fraction {
        None => 0,
        Some(digits) if is_digits(digits) && digits.len() <= 9 => {
            // Right-pad to nanoseconds: "5" is 500 000 000 ns.
            let value: u32 = digits.parse().map_err(|_| bad())?;
            value * 10u32.pow(9 - digits.len() as u32)
        }
        Some(_) => return Err(bad()),
    };
    let (hour, minute, second) = (
        two_digits(&whole[0..2]),
        two_digits(&whole[2..4]),
        two_digits(&whole[4..6]),
    );
    if hour > 23 || minute > 59 || second > 59 {
        return Err(ReferenceLineError::TimeOutOfRange(text.into()));
    }
    NaiveTime::from_hms_nano_opt(hour, minute, second, nanos).ok_or_else(bad)
}

/// Digits with at most one decimal point and at least one digit: no sign, exponent, `inf`.
fn is_unsigned_decimal(text: &str) -> bool {
    let digits = text.bytes().filter(u8::is_ascii_digit).count();
    let points = text.bytes().filter(|&b| b == b'.').count();
    digits > 0 && points <= 1 && digits + points == text.len()
}

/// The total field F, checked against the plausible range.
fn parse_field(text: &str) -> Result<f64, ReferenceLineError> {
    let bad = || ReferenceLineError::BadField(text.into());
    if !is_unsigned_decimal(text) {
        return Err(bad());
    }
    let value: f64 = text.parse().map_err(|_| bad())?;
    if !(F_MIN_NT..=F_MAX_NT).contains(&value) {
        return Err(ReferenceLineError::FieldOutOfRange(value));
    }
    Ok(value)
}

fn parse_quality(text: &str) -> Result<u16, ReferenceLineError> {
    let bad = || ReferenceLineError::BadQuality(text.into());
    if !is_digits(text) {
        return Err(bad());
    }
    text.parse().map_err(|_| bad())
}

/// A gradient: an optionally signed decimal number.
fn parse_gradient(text: &str) -> Result<f64, ReferenceLineError> {
    let unsigned = text.strip_prefix(['-', '+']).unwrap_or(text);
    if !is_unsigned_decimal(unsigned) {
        return Err(ReferenceLineError::BadQualityOrGradient(text.into()));
    }
    text.parse()
        .map_err(|_| ReferenceLineError::BadQualityOrGradient(text.into()))
}
