//! Times as text in the strftime patterns Taratura uses, written directly: chrono's `format`
//! interprets its pattern at run time and brought its whole formatter (≈ 8 KB) into the
//! browser's `.wasm` for these few patterns. The text is chrono's, character for character.

use std::fmt::Write;

use chrono::{DateTime, Datelike, NaiveDateTime, Timelike, Utc};

/// [`format`] of a UTC time.
pub fn format_utc(time: &DateTime<Utc>, pattern: &str) -> String {
    format(time.naive_utc(), pattern)
}

/// `time` written after `pattern`: `%Y` (the year, at least four digits, with a sign outside
/// 0…9999, as chrono writes it), `%m`, `%d`, `%H`, `%M`, `%S` (two digits; 60 in a leap
/// second), `%.3f` (a point and milliseconds) and `%%`; every other character as it is.
///
/// Only these: a pattern with another `%` directive is a programming error (it panics in debug
/// builds and is written as it is otherwise).
pub fn format(time: NaiveDateTime, pattern: &str) -> String {
    let mut out = String::with_capacity(pattern.len() + 8);
    let mut chars = pattern.chars();
    while let Some(c) = chars.next() {
        if c != '%' {
            out.push(c);
            continue;
        }
        let (year, nanosecond) = (time.year(), time.nanosecond());
        // Writing to a String cannot fail.
        let _ = match chars.next() {
            Some('Y') if (0..=9999).contains(&year) => write!(out, "{year:04}"),
            Some('Y') => write!(out, "{year:+05}"),
            Some('m') => write!(out, "{:02}", time.month()),
            Some('d') => write!(out, "{:02}", time.day()),
            Some('H') => write!(out, "{:02}", time.hour()),
            Some('M') => write!(out, "{:02}", time.minute()),
            // chrono keeps a leap second in the nanoseconds (≥ 10⁹).
            Some('S') => write!(out, "{:02}", time.second() + nanosecond / 1_000_000_000),
            Some('.') if chars.as_str().starts_with("3f") => {
                chars.nth(1);
                write!(out, ".{:03}", nanosecond % 1_000_000_000 / 1_000_000)
            }
            Some('%') => write!(out, "%"),
            other => {
                debug_assert!(
                    false,
                    "time_text::format: {pattern:?} has an unsupported directive"
                );
                out.push('%');
                out.extend(other);
                Ok(())
            }
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use chrono::NaiveDate;
    use proptest::prelude::*;

    use super::*;

    /// Every pattern the server and the browser write times in.
    const PATTERNS: &[&str] = &[
        "%H:%M",
        "%H:%M:%S",
        "%Y%m%dT%H%M%S",
        "%Y-%m-%d %H:%M",
        "%Y-%m-%d %H:%M:%S",
        "%Y-%m-%d %H:%M:%S%.3f UT",
        "%Y-%m-%d %H:%M:%S%.3f",
        "%Y-%m-%d",
        "%d %H:%M",
        "%m-%d %H:%M",
        "100%% at %H:%M — ok",
    ];

    fn same_as_chrono(time: NaiveDateTime) {
        for pattern in PATTERNS {
            assert_eq!(
                format(time, pattern),
                time.format(pattern).to_string(),
                "{time:?} in {pattern:?}"
            );
        }
    }

    #[test]
    fn edges() {
        let day = |y, m, d| NaiveDate::from_ymd_opt(y, m, d).expect("a day");
        for time in [
            DateTime::UNIX_EPOCH.naive_utc(),
            day(2015, 3, 10)
                .and_hms_milli_opt(15, 6, 41, 250)
                .expect("a time"),
            day(2016, 12, 31)
                .and_hms_milli_opt(23, 59, 59, 1999)
                .expect("a leap second"),
            day(0, 1, 1).and_hms_opt(0, 0, 0).expect("year 0"),
            day(9999, 12, 31)
                .and_hms_nano_opt(23, 59, 59, 999_999_999)
                .expect("9999"),
            day(-44, 3, 15).and_hms_opt(12, 0, 0).expect("before 1 BCE"),
            day(12_345, 6, 7).and_hms_opt(8, 9, 10).expect("after 9999"),
        ] {
            same_as_chrono(time);
        }
    }

    proptest! {
        #[test]
        fn any_time_reads_as_chrono_writes_it(
            seconds in -62_000_000_000_i64..260_000_000_000,
            nanos in 0_u32..2_000_000_000,
        ) {
            let time = DateTime::from_timestamp(seconds, nanos % 1_000_000_000)
                .expect("in range")
                .naive_utc();
            same_as_chrono(time);
            // A leap second, where chrono allows one (the last second of a minute).
            if let Some(leap) = time.with_second(59).and_then(|t| t.with_nanosecond(nanos.max(1_000_000_000))) {
                same_as_chrono(leap);
            }
        }
    }
}
