//! A reading typed in by the operator (read off a magnetometer's display).

use chrono::{DateTime, Utc};
use taratura_shared::api::{ReferenceReading, ReferenceSource};
use taratura_shared::reference::{F_MAX_NT, F_MIN_NT};
use thiserror::Error;

/// Why a typed-in reading is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ManualReadingError {
    #[error("time {0:?} is not an ISO 8601 date and time with offset, e.g. 2026-12-12T10:30:00Z")]
    BadTime(String),
    #[error(
        "f_nt {0} nT is outside the plausible range {min}-{max} nT",
        min = F_MIN_NT,
        max = F_MAX_NT
    )]
    Implausible(f64),
}

/// Parses an ISO 8601 / RFC 3339 time with offset (`Z` or `±hh:mm`; a space instead of `T`
/// is accepted, as is a space where a `+` was, since `+` becomes a space in a URL query).
pub fn parse_iso_time(text: &str) -> Option<DateTime<Utc>> {
    let text = text.trim();
    let parse = |t: &str| DateTime::parse_from_rfc3339(t).ok().map(|t| t.to_utc());
    parse(text).or_else(|| {
        // `2026-12-12T10:30:00 01:00` from an unescaped `+01:00`.
        let (head, tail) = text.rsplit_once(' ')?;
        let offset_like = tail.len() == 5 && tail.as_bytes()[2] == b':';
        offset_like.then(|| parse(&format!("{head}+{tail}")))?
    })
}

/// The reading for a typed-in time and total field, source [`ReferenceSource::Manual`].
pub fn manual_reading(time: &str, f_nt: f64) -> Result<ReferenceReading, ManualReadingError> {
    let time = parse_iso_time(time).ok_or_else(|| ManualReadingError::BadTime(time.into()))?;
    // NaN fails the range check too.
    if !(F_MIN_NT..=F_MAX_NT).contains(&f_nt) {
        return Err(ManualReadingError::Implausible(f_nt));
    }
    Ok(ReferenceReading {
        time,
        f_nt,
        quality: None,
        source: ReferenceSource::Manual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typed_reading() {
        let reading = manual_reading("2026-12-12T10:30:00+01:00", 47_513.2).expect("valid");
        assert_eq!(reading.time.to_rfc3339(), "2026-12-12T09:30:00+00:00");
        assert_eq!(reading.f_nt, 47_513.2);
        assert_eq!(reading.source, ReferenceSource::Manual);
    }

    #[test]
    fn iso_times_in_the_forms_people_type() {
        let expected = DateTime::parse_from_rfc3339("2026-12-12T09:30:00.5Z")
            .expect("valid")
            .to_utc();
        for text in [
            "2026-12-12T09:30:00.5Z",
            "2026-12-12 09:30:00.5Z",
            " 2026-12-12T10:30:00.5+01:00 ",
            "2026-12-12T10:30:00.5 01:00",
        ] {
            assert_eq!(parse_iso_time(text), Some(expected), "{text:?}");
        }
        for text in [
            "2026-12-12",
            "2026-12-12T09:30:00",
            "yesterday",
            "",
            "1 01:00",
        ] {
            assert_eq!(parse_iso_time(text), None, "{text:?}");
        }
    }

    #[test]
    fn refusals_name_the_problem() {
        assert_eq!(
            manual_reading("10:30", 47_000.0),
            Err(ManualReadingError::BadTime("10:30".into()))
        );
        let err = manual_reading("2026-12-12T10:30:00Z", 4_700.0).expect_err("implausible");
        assert_eq!(
            err.to_string(),
            "f_nt 4700 nT is outside the plausible range 15000-120000 nT"
        );
        assert!(manual_reading("2026-12-12T10:30:00Z", f64::NAN).is_err());
    }
}
