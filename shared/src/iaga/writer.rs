//! The strict IAGA-2002 writer.
//!
//! Output layout (the format's fixed columns, as in INTERMAGNET/USGS files), every line 70
//! characters and ended by CRLF:
//! - the 12 header records in the order of [`STANDARD_LABELS`]: a space, the label padded to
//!   23 characters, the value padded to 45, `|`;
//! - comment records: ` # `, the text padded to 66, `|`;
//! - the column header `DATE       TIME         DOY     BOUH      BOUD      BOUZ      BOUF   |`;
//! - data records `YYYY-MM-DD hh:mm:ss.sss DDD` and four values right-aligned in 10
//!   characters with two decimals; `99999.00` for missing, `88888.00` for not recorded.
//!
//! Values are rounded to two decimals; values that already have at most two decimals read
//! back identical.

use std::fmt::Write as _;

use chrono::{Datelike, Timelike};

use super::error::IagaWriteError;
use super::record::{DataRecord, IagaHeader, IagaValue, STANDARD_LABELS, day_of_year, same_label};

const LINE_END: &str = "\r\n";
const HEADER_VALUE_WIDTH: usize = 45;
const COMMENT_WIDTH: usize = 66;
/// Widest value text (`-99999.99`); the 10-character column keeps one separating space.
const VALUE_WIDTH: usize = 9;

/// Writes a strict IAGA-2002 text: the header must hold exactly the 12 records of the format
/// (any order; written in the standard order), `Format` must be `IAGA-2002`, the IAGA code 3
/// upper-case letters or digits, each element code one upper-case letter or digit.
pub fn write_iaga(header: &IagaHeader, records: &[DataRecord]) -> Result<String, IagaWriteError> {
    let values = standard_values(header)?;
    let station = values[3];
    if station.len() != 3 || !station.bytes().all(is_code_char) {
        return Err(IagaWriteError::BadStationCode(station.to_string()));
    }
    for element in &header.elements {
        if element.len() != 1 || !element.bytes().all(is_code_char) {
            return Err(IagaWriteError::BadElement(element.clone()));
        }
    }
    let mut out = String::with_capacity(72 * (13 + header.comments.len() + records.len()));
    for (label, value) in STANDARD_LABELS.into_iter().zip(values) {
        check_text(label, value, HEADER_VALUE_WIDTH)?;
        let _ = write!(out, " {label:<23}{value:<45}|{LINE_END}");
    }
    for comment in &header.comments {
        check_text("comment", comment, COMMENT_WIDTH)?;
        let _ = write!(out, " # {comment:<66}|{LINE_END}");
    }
    let [a, b, c, d] = &header.elements;
    let _ = write!(
        out,
        "DATE       TIME         DOY     {:<10}{:<10}{:<10}{:<7}|{LINE_END}",
        format!("{station}{a}"),
        format!("{station}{b}"),
        format!("{station}{c}"),
        format!("{station}{d}"),
    );
    for (index, record) in records.iter().enumerate() {
        write_record(&mut out, index, record, &header.elements)?;
    }
    Ok(out)
}

fn is_code_char(byte: u8) -> bool {
    byte.is_ascii_uppercase() || byte.is_ascii_digit()
}

/// The values of the 12 standard records, in standard order.
fn standard_values(header: &IagaHeader) -> Result<[&str; 12], IagaWriteError> {
    let mut values: [Option<&str>; 12] = [None; 12];
    for record in &header.records {
        let index = STANDARD_LABELS
            .iter()
            .position(|label| same_label(label, &record.label))
            .ok_or_else(|| IagaWriteError::UnexpectedHeaderRecord(record.label.clone()))?;
        if values[index].is_some() {
            return Err(IagaWriteError::DuplicateHeaderRecord {
                label: STANDARD_LABELS[index],
            });
        }
        values[index] = Some(record.value.as_str());
    }
    let mut found = [""; 12];
    for ((slot, value), label) in found.iter_mut().zip(values).zip(STANDARD_LABELS) {
        *slot = value.ok_or(IagaWriteError::MissingHeaderRecord(label))?;
    }
    if found[0] != "IAGA-2002" {
        return Err(IagaWriteError::WrongFormat(found[0].to_string()));
    }
    Ok(found)
}

fn check_text(what: &str, text: &str, max: usize) -> Result<(), IagaWriteError> {
    if !text
        .bytes()
        .all(|byte| (b' '..=b'~').contains(&byte) && byte != b'|')
    {
        return Err(IagaWriteError::NotPrintableAscii {
            what: what.to_string(),
            text: text.to_string(),
        });
    }
    if text.len() > max {
        return Err(IagaWriteError::TooLong {
            what: what.to_string(),
            text: text.to_string(),
            max,
        });
    }
    Ok(())
}

fn write_record(
    out: &mut String,
    index: usize,
    record: &DataRecord,
    elements: &[String; 4],
) -> Result<(), IagaWriteError> {
    let time = record.time;
    let year = time.year();
    if !(0..=9999).contains(&year) {
        return Err(IagaWriteError::YearOutOfRange {
            record: index,
            year,
        });
    }
    let nanosecond = time.nanosecond();
    if nanosecond >= 1_000_000_000 || !nanosecond.is_multiple_of(1_000_000) {
        return Err(IagaWriteError::UnwritableTime {
            record: index,
            time: time.to_string(),
        });
    }
    let expected = day_of_year(time);
    if record.doy != expected {
        return Err(IagaWriteError::DoyMismatch {
            record: index,
            found: record.doy,
            expected,
        });
    }
    let mut texts: [String; 4] = Default::default();
    for ((text, value), element) in texts.iter_mut().zip(record.values).zip(elements) {
        *text = value_text(value).map_err(|reason| reason.into_error(index, element, value))?;
    }
    let _ = write!(
        out,
        "{year:04}-{:02}-{:02} {:02}:{:02}:{:02}.{:03} {:03}   {:>10}{:>10}{:>10}{:>10}{LINE_END}",
        time.month(),
        time.day(),
        time.hour(),
        time.minute(),
        time.second(),
        nanosecond / 1_000_000,
        record.doy,
        texts[0],
        texts[1],
        texts[2],
        texts[3],
    );
    Ok(())
}

enum ValueProblem {
    OutOfRange,
    LooksLikeMarker,
}

impl ValueProblem {
    fn into_error(self, record: usize, element: &str, value: IagaValue) -> IagaWriteError {
        let value = value.value().unwrap_or(f64::NAN);
        let element = element.to_string();
        match self {
            ValueProblem::OutOfRange => IagaWriteError::ValueOutOfRange {
                record,
                element,
                value,
            },
            ValueProblem::LooksLikeMarker => IagaWriteError::ValueIsMarker {
                record,
                element,
                value,
            },
        }
    }
}

const MISSING_TEXT: &str = "99999.00";
const NOT_RECORDED_TEXT: &str = "88888.00";

fn value_text(value: IagaValue) -> Result<String, ValueProblem> {
    match value {
        IagaValue::Missing => Ok(MISSING_TEXT.to_string()),
        IagaValue::NotRecorded => Ok(NOT_RECORDED_TEXT.to_string()),
        IagaValue::Value(number) => {
            if !number.is_finite() {
                return Err(ValueProblem::OutOfRange);
            }
            let text = format!("{number:.2}");
            if text.len() > VALUE_WIDTH {
                return Err(ValueProblem::OutOfRange);
            }
            if text == MISSING_TEXT || text == NOT_RECORDED_TEXT {
                return Err(ValueProblem::LooksLikeMarker);
            }
            Ok(text)
        }
    }
}

#[cfg(test)]
mod tests {
    use chrono::{NaiveDate, NaiveDateTime};
    use proptest::prelude::*;

    use super::*;
    use crate::iaga::{HeaderRecord, parse_iaga};

    fn standard_header(values: [&str; 12], comments: &[&str], elements: [&str; 4]) -> IagaHeader {
        IagaHeader::new(
            STANDARD_LABELS
                .into_iter()
                .zip(values)
                .map(|(label, value)| HeaderRecord {
                    label: label.to_string(),
                    value: value.to_string(),
                })
                .collect(),
            comments.iter().map(|c| c.to_string()).collect(),
            elements.map(String::from),
        )
    }

    fn bou_header() -> IagaHeader {
        standard_header(
            [
                "IAGA-2002",
                "United States Geological Survey (USGS)",
                "Boulder",
                "BOU",
                "40.137",
                "254.764",
                "1682",
                "HDZF",
                "HDZF",
                "0.01 second",
                "filtered 1-minute (00:15-01:45)",
                "variation",
            ],
            &["DECBAS               5527    (Baseline declination value in"],
            ["H", "D", "Z", "F"],
        )
    }

    fn at(y: i32, m: u32, d: u32, h: u32, min: u32, s: u32, ms: u32) -> NaiveDateTime {
        NaiveDate::from_ymd_opt(y, m, d)
            .and_then(|date| date.and_hms_milli_opt(h, min, s, ms))
            .expect("valid time")
    }

    #[test]
    fn writes_the_fixed_layout() {
        let records = [DataRecord::new(
            at(2014, 11, 1, 0, 0, 0, 0),
            [
                IagaValue::Value(20873.75),
                IagaValue::Value(-9.99),
                IagaValue::Missing,
                IagaValue::NotRecorded,
            ],
        )];
        let text = write_iaga(&bou_header(), &records).expect("valid");
        let lines: Vec<&str> = text.split_terminator("\r\n").collect();
        assert_eq!(lines.len(), 15);
        assert!(lines.iter().all(|line| line.len() == 70), "{lines:#?}");
        assert_eq!(
            lines[3],
            " IAGA CODE              BOU                                          |"
        );
        assert_eq!(
            lines[12],
            " # DECBAS               5527    (Baseline declination value in       |"
        );
        assert_eq!(
            lines[13],
            "DATE       TIME         DOY     BOUH      BOUD      BOUZ      BOUF   |"
        );
        assert_eq!(
            lines[14],
            "2014-11-01 00:00:00.000 305     20873.75     -9.99  99999.00  88888.00"
        );
        assert!(text.ends_with("88888.00\r\n"));
    }

    #[test]
    fn header_must_hold_the_12_records() {
        let mut header = bou_header();
        header.records.remove(6);
        assert_eq!(
            write_iaga(&header, &[]),
            Err(IagaWriteError::MissingHeaderRecord("Elevation"))
        );
        let mut header = bou_header();
        header.records.push(HeaderRecord {
            label: "Publication Date".into(),
            value: "2015-01-01".into(),
        });
        assert_eq!(
            write_iaga(&header, &[]),
            Err(IagaWriteError::UnexpectedHeaderRecord(
                "Publication Date".into()
            ))
        );
        let mut header = bou_header();
        header.records[0].value = "IAGA-2000".into();
        assert_eq!(
            write_iaga(&header, &[]),
            Err(IagaWriteError::WrongFormat("IAGA-2000".into()))
        );
    }

    #[test]
    fn header_records_in_any_order_are_written_in_standard_order() {
        let mut header = bou_header();
        header.records.reverse();
        let text = write_iaga(&header, &[]).expect("valid");
        assert_eq!(text, write_iaga(&bou_header(), &[]).expect("valid"));
    }

    #[test]
    fn rejects_what_the_fixed_columns_cannot_hold() {
        let mut header = bou_header();
        header.records[2].value = "x".repeat(46);
        assert!(matches!(
            write_iaga(&header, &[]),
            Err(IagaWriteError::TooLong { max: 45, .. })
        ));
        let mut header = bou_header();
        header.comments.push("é".into());
        assert!(matches!(
            write_iaga(&header, &[]),
            Err(IagaWriteError::NotPrintableAscii { .. })
        ));
        let mut header = bou_header();
        header.records[3].value = "BOUL".into();
        assert_eq!(
            write_iaga(&header, &[]),
            Err(IagaWriteError::BadStationCode("BOUL".into()))
        );
        let mut header = bou_header();
        header.elements[3] = "f".into();
        assert_eq!(
            write_iaga(&header, &[]),
            Err(IagaWriteError::BadElement("f".into()))
        );
    }

    #[test]
    fn rejects_records_that_would_not_read_back() {
        let time = at(2014, 11, 1, 0, 0, 0, 0);
        let value = |v: f64| {
            DataRecord::new(
                time,
                [
                    IagaValue::Value(v),
                    IagaValue::Missing,
                    IagaValue::Missing,
                    IagaValue::Missing,
                ],
            )
        };
        let header = bou_header();
        assert!(matches!(
            write_iaga(&header, &[value(99_999.0)]),
            Err(IagaWriteError::ValueIsMarker { record: 0, .. })
        ));
        assert!(matches!(
            write_iaga(&header, &[value(88_887.999)]),
            Err(IagaWriteError::ValueIsMarker { .. })
        ));
        assert!(matches!(
            write_iaga(&header, &[value(-100_000.0)]),
            Err(IagaWriteError::ValueOutOfRange { .. })
        ));
        assert!(matches!(
            write_iaga(&header, &[value(f64::NAN)]),
            Err(IagaWriteError::ValueOutOfRange { .. })
        ));
        // -99999.99 and 999999.99 still fit.
        assert!(write_iaga(&header, &[value(-99_999.99), value(999_999.99)]).is_ok());

        let mut wrong_doy = value(1.0);
        wrong_doy.doy = 1;
        assert_eq!(
            write_iaga(&header, &[value(1.0), wrong_doy]),
            Err(IagaWriteError::DoyMismatch {
                record: 1,
                found: 1,
                expected: 305
            })
        );
        let fine = DataRecord::new(
            NaiveDate::from_ymd_opt(2014, 11, 1)
                .and_then(|d| d.and_hms_micro_opt(0, 0, 0, 1))
                .expect("valid"),
            [IagaValue::Missing; 4],
        );
        assert!(matches!(
            write_iaga(&header, &[fine]),
            Err(IagaWriteError::UnwritableTime { record: 0, .. })
        ));
    }

    fn header_text() -> impl Strategy<Value = String> {
        "[ -{}~]{0,45}".prop_map(|s| s.trim().to_string())
    }

    fn value_strategy() -> impl Strategy<Value = IagaValue> {
        prop_oneof![
            8 => (-9_999_999i64..=99_999_999).prop_filter_map("marker", |hundredths| {
                let value = hundredths as f64 / 100.0;
                (value != IagaValue::MISSING_MARKER && value != IagaValue::NOT_RECORDED_MARKER)
                    .then_some(IagaValue::Value(value))
            }),
            1 => Just(IagaValue::Missing),
            1 => Just(IagaValue::NotRecorded),
        ]
    }

    fn record_strategy() -> impl Strategy<Value = DataRecord> {
        (
            0i64..(9999 * 366 * 86_400_000),
            proptest::array::uniform4(value_strategy()),
        )
            .prop_map(|(ms, values)| {
                let time = at(1, 1, 1, 0, 0, 0, 0) + chrono::Duration::milliseconds(ms);
                DataRecord::new(time, values)
            })
            .prop_filter("year beyond 9999", |r| r.time.year() <= 9999)
    }

    proptest! {
        /// write → read gives the same header and records.
        #[test]
        fn write_then_read_is_identical(
            texts in proptest::array::uniform11(header_text()),
            comments in proptest::collection::vec("[ -{}~]{0,66}".prop_map(|s| s.trim_end().to_string()), 0..4),
            station in "[A-Z0-9]{3}",
            elements in proptest::array::uniform4("[A-Z0-9]"),
            records in proptest::collection::vec(record_strategy(), 0..40),
        ) {
            let mut values: Vec<&str> = texts.iter().map(String::as_str).collect();
            values.insert(0, "IAGA-2002");
            values[3] = &station;
            let values: [&str; 12] = values.try_into().expect("12 values");
            let comments: Vec<&str> = comments.iter().map(String::as_str).collect();
            let elements = [&elements[0], &elements[1], &elements[2], &elements[3]].map(String::as_str);
            let header = standard_header(values, &comments, elements);
            let text = write_iaga(&header, &records).expect("writable");
            for line in text.split_terminator("\r\n") {
                prop_assert_eq!(line.len(), 70, "{:?}", line);
            }
            let back = parse_iaga(text.as_bytes()).expect("readable");
            prop_assert_eq!(&back.records, &records);
            prop_assert_eq!(&back.header.elements, &header.elements);
            prop_assert_eq!(&back.header.comments, &header.comments);
            // Labels and values come back for every non-empty value (an empty one has
            // nothing to separate it from the label, and reads back empty too).
            prop_assert_eq!(back.header.records.len(), 12);
            for (read, written) in back.header.records.iter().zip(&header.records) {
                prop_assert_eq!(&read.label, &written.label);
                prop_assert_eq!(&read.value, &written.value);
            }
            prop_assert_eq!(write_iaga(&back.header, &back.records).expect("writable"), text);
        }
    }
}
