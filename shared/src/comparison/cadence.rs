//! Bringing two files to one cadence before they are paired: a 1-second series compared with
//! a 1-minute reference is filtered to minutes first, with the INTERMAGNET Gaussian
//! ([`crate::filter::second_to_minute`]), as the observatory made its minute values. Paired at
//! the whole minutes as it is, a 1-second value would carry the field's variation within the
//! minute that the reference's minute value has filtered out.

use std::borrow::Cow;

use chrono::{NaiveDateTime, TimeDelta, Timelike};

use crate::convert::Cadence;
use crate::filter::{RegularSeries, decimate, second_to_minute};
use crate::iaga::{DataRecord, IagaFile, IagaValue};

/// The interval between a file's first two records in seconds (60 for minute files); `None`
/// with fewer than two records.
pub fn record_interval_s(file: &IagaFile) -> Option<i64> {
    match (file.records.first(), file.records.get(1)) {
        (Some(a), Some(b)) => Some((b.time - a.time).num_seconds()),
        _ => None,
    }
}

/// The cadence 10 Hz data are converted to so that they pair with a reference whose records
/// are `reference_s` apart: minutes for a reference of 60 s or coarser, seconds otherwise, and
/// minutes (the report's comparison) while there is no reference.
pub fn cadence_for_reference(reference_s: Option<i64>) -> Cadence {
    match reference_s {
        Some(s) if s < 60 => Cadence::Second,
        _ => Cadence::Minute,
    }
}

/// The two files at a common cadence: unchanged, unless one is at 1 s and the other at 1 min,
/// when the 1-second one is filtered to minutes. The second value says which was filtered,
/// in words, for the report.
pub fn at_common_cadence<'a>(
    reference: &'a IagaFile,
    candidate: &'a IagaFile,
) -> (Cow<'a, IagaFile>, Cow<'a, IagaFile>, Option<String>) {
    let (r, c) = (record_interval_s(reference), record_interval_s(candidate));
    let note = |which: &str| {
        format!(
            "the {which}'s 1-second values were filtered to 1 minute ({}) before pairing",
            second_to_minute().name
        )
    };
    match (r, c) {
        (Some(1), Some(60)) => (
            Cow::Owned(seconds_to_minutes(reference)),
            Cow::Borrowed(candidate),
            Some(note("reference")),
        ),
        (Some(60), Some(1)) => (
            Cow::Borrowed(reference),
            Cow::Owned(seconds_to_minutes(candidate)),
            Some(note("candidate")),
        ),
        _ => (Cow::Borrowed(reference), Cow::Borrowed(candidate), None),
    }
}

/// A 1-second file as 1-minute values, each centred on its whole minute, with the INTERMAGNET
/// filter; a minute whose window holds less than 90 % of the filter's weight is missing
/// (99999), never filled. The header is kept; the values are rounded to IAGA-2002's two
/// decimals, as the minute file would be written.
pub fn seconds_to_minutes(file: &IagaFile) -> IagaFile {
    let filter = second_to_minute();
    let (Some(first), Some(last)) = (file.records.first(), file.records.last()) else {
        return file.clone();
    };
    let start = first.time;
    let seconds = (last.time - start).num_seconds();
    let Ok(length) = usize::try_from(seconds + 1) else {
        return file.clone();
    };
    // The records on a regular 1-second grid from the first; off-grid records are left out.
    let mut columns: [Vec<Option<f64>>; 4] = std::array::from_fn(|_| vec![None; length]);
    for record in &file.records {
        let offset = record.time - start;
        if offset.subsec_nanos() != 0 {
            continue;
        }
        let Ok(index) = usize::try_from(offset.num_seconds()) else {
            continue;
        };
        for (column, value) in columns.iter_mut().zip(record.values) {
            if let Some(slot) = column.get_mut(index) {
                *slot = value.value();
            }
        }
    }
    let first_minute = ceil_to_minute(start);
    let last_minute = last.time - TimeDelta::seconds(i64::from(last.time.second()));
    if last_minute < first_minute {
        return IagaFile {
            header: file.header.clone(),
            records: Vec::new(),
        };
    }
    let count = usize::try_from((last_minute - first_minute).num_minutes() + 1).unwrap_or(0);
    let output_start_ms = (first_minute - start).num_milliseconds();
    let filtered: Vec<RegularSeries> = columns
        .into_iter()
        .map(|values| {
            let input = RegularSeries {
                start_ms: 0,
                period_ms: 1000,
                values,
            };
            decimate(&filter, &input, output_start_ms, count)
        })
        .collect();
    let records = (0..count)
        .map(|k| {
            let values = std::array::from_fn(|column| match filtered[column].values[k] {
                // Two decimals, as a minute file is written (and counted so by the floor).
                Some(v) => IagaValue::from_number((v * 100.0).round() / 100.0),
                None => IagaValue::from_number(99_999.0),
            });
            DataRecord::new(first_minute + TimeDelta::minutes(k as i64), values)
        })
        .collect();
    IagaFile {
        header: file.header.clone(),
        records,
    }
}

fn ceil_to_minute(time: NaiveDateTime) -> NaiveDateTime {
    let floor = time
        .with_nanosecond(0)
        .and_then(|t| t.with_second(0))
        .unwrap_or(time);
    if floor == time {
        time
    } else {
        floor + TimeDelta::minutes(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::iaga::{HeaderRecord, IagaHeader, STANDARD_LABELS};

    fn header() -> IagaHeader {
        let records = STANDARD_LABELS
            .iter()
            .map(|&label| HeaderRecord {
                label: label.into(),
                value: if label == "Format" {
                    "IAGA-2002"
                } else {
                    "TST"
                }
                .into(),
            })
            .collect();
        IagaHeader::new(records, vec![], ["X", "Y", "Z", "F"].map(String::from))
    }

    fn seconds(n: i64, start_s: i64, value: impl Fn(i64) -> Option<f64>) -> IagaFile {
        let base = chrono::NaiveDate::from_ymd_opt(2026, 12, 1)
            .and_then(|d| d.and_hms_opt(0, 0, 0))
            .expect("date");
        IagaFile {
            header: header(),
            records: (start_s..start_s + n)
                .map(|s| {
                    let v = value(s).unwrap_or(99_999.0);
                    DataRecord::new(
                        base + TimeDelta::seconds(s),
                        [v, v, v, 88_888.0].map(IagaValue::from_number),
                    )
                })
                .collect(),
        }
    }

    #[test]
    fn a_constant_stays_and_minutes_sit_on_whole_minutes() {
        let file = seconds(600, 30, |_| Some(21_000.5));
        let minutes = seconds_to_minutes(&file);
        // 00:00:30 – 00:10:29: minutes 00:01 … 00:10, each with ≥ 90 % of its window's weight
        // (00:01 lacks −45 s … −31 s, 00:10 lacks +30 s … +45 s: about 3 % each).
        assert_eq!(minutes.records.len(), 10);
        assert_eq!(minutes.records[0].time.time().to_string(), "00:01:00");
        let values: Vec<Option<f64>> = minutes
            .records
            .iter()
            .map(|r| r.values[0].value())
            .collect();
        assert!(values.iter().all(|v| *v == Some(21_000.5)), "{values:?}");
        // Ending at 00:10:05, the minute 00:10 has about 62 % of its weight: missing.
        let short = seconds(576, 30, |_| Some(21_000.5));
        let minutes = seconds_to_minutes(&short);
        assert_eq!(minutes.records.len(), 10);
        assert_eq!(minutes.records[9].values[0].value(), None);
        assert_eq!(minutes.records[8].values[0].value(), Some(21_000.5));
        // F was not recorded: it stays missing.
        assert!(
            minutes
                .records
                .iter()
                .all(|r| r.values[3].value().is_none())
        );
    }

    #[test]
    fn a_gap_longer_than_the_filter_allows_is_not_filled() {
        let file = seconds(1200, 0, |s| (!(300..330).contains(&s)).then_some(20_000.0));
        let minutes = seconds_to_minutes(&file);
        let at = |m: usize| minutes.records[m].values[0].value();
        assert_eq!(at(2), Some(20_000.0));
        // 30 s missing around 00:05:15: the minutes whose windows lose ≥ 10 % of the weight.
        assert_eq!(at(5), None);
        assert_eq!(at(10), Some(20_000.0));
    }

    #[test]
    fn a_second_file_against_a_minute_reference_is_filtered_first() {
        // A 30-second oscillation of 5 nT: the minute filter keeps 0.3 % of it (response at
        // 1/30 Hz), the raw seconds at whole minutes would carry all of it.
        let wave =
            |s: i64| 20_000.0 + 5.0 * (std::f64::consts::TAU * (s as f64 + 7.5) / 30.0).sin();
        let candidate = seconds(3600, 0, |s| Some(wave(s)));
        let mut reference = seconds_to_minutes(&candidate);
        reference.records.retain(|r| r.values[0].value().is_some());
        let (r, c, note) = at_common_cadence(&reference, &candidate);
        assert!(matches!(r, Cow::Borrowed(_)));
        assert_eq!(record_interval_s(&c), Some(60));
        assert!(
            note.as_deref().unwrap_or_default().contains("candidate"),
            "{note:?}"
        );
        let response = second_to_minute().response(1.0 / 30.0).abs();
        assert!(response < 0.01, "{response}");
        assert_eq!(
            at_common_cadence(&candidate, &candidate).2,
            None,
            "same cadence: nothing filtered"
        );
    }

    #[test]
    fn the_cadence_rule() {
        assert_eq!(cadence_for_reference(Some(60)), Cadence::Minute);
        assert_eq!(cadence_for_reference(Some(3600)), Cadence::Minute);
        assert_eq!(cadence_for_reference(Some(1)), Cadence::Second);
        assert_eq!(cadence_for_reference(None), Cadence::Minute);
    }
}
