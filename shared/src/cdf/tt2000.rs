//! CDF_TIME_TT2000: signed nanoseconds of Terrestrial Time since J2000 (2000-01-01 12:00:00 TT),
//! the time type ImagCDF uses for every time stamp. TT runs 32.184 s ahead of TAI, and TAI runs
//! ahead of UTC by the leap seconds of the table below (IERS Bulletin C), so a UTC time stamp is
//! `UTC − 2000-01-01 12:00:00 UTC + (TAI − UTC) + 32.184 s`.
//!
//! The table ends with the leap second of 2016-12-31 (TAI − UTC = 37 s from 2017-01-01); the
//! file says so in its `LeapSecondLastUpdated` field, so that a reader knows which table
//! the writer used. Times before 1972 (when UTC was not yet stepped by whole seconds) are
//! refused: no LEMI-025 time mark is older than 2000.

use chrono::{DateTime, NaiveDate, Utc};
use thiserror::Error;

/// The day after the last leap second the table holds, as the GDR stores it (yyyymmdd).
pub const LEAP_SECOND_LAST_UPDATED: i32 = 20170101;

/// (year, month, TAI − UTC in s from the first of that month, 00:00 UTC).
const LEAP_SECONDS: [(i32, u32, i64); 28] = [
    (1972, 1, 10),
    (1972, 7, 11),
    (1973, 1, 12),
    (1974, 1, 13),
    (1975, 1, 14),
    (1976, 1, 15),
    (1977, 1, 16),
    (1978, 1, 17),
    (1979, 1, 18),
    (1980, 1, 19),
    (1981, 7, 20),
    (1982, 7, 21),
    (1983, 7, 22),
    (1985, 7, 23),
    (1988, 1, 24),
    (1990, 1, 25),
    (1991, 1, 26),
    (1992, 7, 27),
    (1993, 7, 28),
    (1994, 7, 29),
    (1996, 1, 30),
    (1997, 7, 31),
    (1999, 1, 32),
    (2006, 1, 33),
    (2009, 1, 34),
    (2012, 7, 35),
    (2015, 7, 36),
    (2017, 1, 37),
];

/// 2000-01-01 12:00:00 UTC in Unix seconds.
const J2000_UNIX_S: i64 = 946_728_000;
/// TT − TAI, ns.
const TT_MINUS_TAI_NS: i64 = 32_184_000_000;
const NS: i64 = 1_000_000_000;

/// Why a time has no TT2000 value here.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Tt2000Error {
    #[error("{0} is before 1972, where UTC had no whole leap seconds")]
    BeforeLeapSeconds(String),
    #[error("TT2000 value {0} is outside the times this table converts")]
    OutOfRange(i64),
}

fn unix_s(year: i32, month: u32) -> i64 {
    NaiveDate::from_ymd_opt(year, month, 1)
        .and_then(|d| d.and_hms_opt(0, 0, 0))
        .map_or(0, |t| t.and_utc().timestamp())
}

/// TAI − UTC (s) at a Unix time, or `None` before 1972.
fn tai_minus_utc(unix_seconds: i64) -> Option<i64> {
    LEAP_SECONDS
        .iter()
        .rev()
        .find(|(year, month, _)| unix_seconds >= unix_s(*year, *month))
        .map(|&(_, _, offset)| offset)
}

/// The TT2000 value of a UTC time (nanosecond resolution).
pub fn tt2000_from_utc(time: &DateTime<Utc>) -> Result<i64, Tt2000Error> {
    let seconds = time.timestamp();
    let offset =
        tai_minus_utc(seconds).ok_or_else(|| Tt2000Error::BeforeLeapSeconds(time.to_rfc3339()))?;
    let nanos = i64::from(time.timestamp_subsec_nanos());
    Ok((seconds - J2000_UNIX_S + offset) * NS + nanos + TT_MINUS_TAI_NS)
}

/// The UTC time of a TT2000 value: the inverse of [`tt2000_from_utc`]. A value inside a leap
/// second (23:59:60, which chrono's UTC cannot name) or before 1972 is an error.
pub fn utc_from_tt2000(tt2000: i64) -> Result<DateTime<Utc>, Tt2000Error> {
    let out = || Tt2000Error::OutOfRange(tt2000);
    let base = tt2000.checked_sub(TT_MINUS_TAI_NS).ok_or_else(out)?;
    // TAI seconds since J2000 minus TAI − UTC is UTC; the offset depends on the result, so try
    // each candidate offset from the newest and keep the one that agrees with itself.
    for &(_, _, offset) in LEAP_SECONDS.iter().rev() {
        let unix_seconds = base.div_euclid(NS) - offset + J2000_UNIX_S;
        if tai_minus_utc(unix_seconds) == Some(offset) {
            let nanos = base.rem_euclid(NS);
            return DateTime::from_timestamp(unix_seconds, nanos as u32).ok_or_else(out);
        }
    }
    Err(out())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn utc(text: &str) -> DateTime<Utc> {
        DateTime::parse_from_rfc3339(text).expect("valid").to_utc()
    }

    #[test]
    fn j2000_and_known_values() {
        // J2000 is 12:00 TT, which was 11:58:55.816 UTC (TAI − UTC 32 s).
        assert_eq!(tt2000_from_utc(&utc("2000-01-01T11:58:55.816Z")), Ok(0));
        assert_eq!(
            tt2000_from_utc(&utc("2000-01-01T12:00:00Z")),
            Ok(64_184_000_000)
        );
        // 2026 runs 37 + 32.184 s ahead: the day starts at (days since J2000 − ½)·86400 s + 69.184 s.
        let day = utc("2026-12-11T00:00:00Z");
        let days = (day.timestamp() - J2000_UNIX_S + 43_200) / 86_400;
        assert_eq!(
            tt2000_from_utc(&day),
            Ok((days * 86_400 - 43_200) * NS + 69_184_000_000)
        );
        assert!(matches!(
            tt2000_from_utc(&utc("1971-12-31T23:59:59Z")),
            Err(Tt2000Error::BeforeLeapSeconds(_))
        ));
    }

    #[test]
    fn a_leap_second_adds_one_second_of_tt() {
        let before = tt2000_from_utc(&utc("2016-12-31T23:59:59Z")).expect("in range");
        let after = tt2000_from_utc(&utc("2017-01-01T00:00:00Z")).expect("in range");
        assert_eq!(after - before, 2 * NS);
    }

    #[test]
    fn a_time_inside_a_leap_second_has_no_utc_name() {
        let before = tt2000_from_utc(&utc("2016-12-31T23:59:59Z")).expect("in range");
        assert_eq!(
            utc_from_tt2000(before + NS + 500_000_000),
            Err(Tt2000Error::OutOfRange(before + NS + 500_000_000))
        );
    }

    #[test]
    fn round_trips() {
        for text in [
            "1972-01-01T00:00:00Z",
            "1999-12-31T23:59:59.999999999Z",
            "2016-12-31T23:59:59.5Z",
            "2017-01-01T00:00:00Z",
            "2026-12-11T13:45:07.1Z",
        ] {
            let time = utc(text);
            let tt = tt2000_from_utc(&time).expect("in range");
            assert_eq!(utc_from_tt2000(tt), Ok(time), "{text}");
        }
    }
}
