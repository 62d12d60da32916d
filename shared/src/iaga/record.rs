//! What an IAGA-2002 file holds: header records, comments, element codes and data records.

use chrono::{Datelike, NaiveDateTime};
use serde::{Deserialize, Serialize};

/// The labels of the 12 header records of the format, in the order of the specification.
pub const STANDARD_LABELS: [&str; 12] = [
    "Format",
    "Source of Data",
    "Station Name",
    "IAGA CODE",
    "Geodetic Latitude",
    "Geodetic Longitude",
    "Elevation",
    "Reported",
    "Sensor Orientation",
    "Digital Sampling",
    "Data Interval Type",
    "Data Type",
];

/// One element value of a data record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum IagaValue {
    /// A measured value (nT, or minutes of arc for D and I).
    Value(f64),
    /// `99999.00`: the value is missing (gap, rejected data).
    Missing,
    /// `88888.00`: the element is not recorded by this station.
    NotRecorded,
}

impl IagaValue {
    /// The number that marks a missing value.
    pub const MISSING_MARKER: f64 = 99_999.0;
    /// The number that marks an element not recorded.
    pub const NOT_RECORDED_MARKER: f64 = 88_888.0;

    /// Classifies a number read from a data record: the markers in any decimal form
    /// (`99999`, `99999.0`, `99999.00`) become [`Missing`](Self::Missing) /
    /// [`NotRecorded`](Self::NotRecorded).
    pub fn from_number(number: f64) -> IagaValue {
        if number == Self::MISSING_MARKER {
            IagaValue::Missing
        } else if number == Self::NOT_RECORDED_MARKER {
            IagaValue::NotRecorded
        } else {
            IagaValue::Value(number)
        }
    }

    /// The measured value, `None` for either marker.
    pub fn value(self) -> Option<f64> {
        match self {
            IagaValue::Value(value) => Some(value),
            IagaValue::Missing | IagaValue::NotRecorded => None,
        }
    }
}

/// One data record: a UT time stamp, its day of year and the four element values in column
/// order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DataRecord {
    pub time: NaiveDateTime,
    /// Day of year, 1–366, as written in the record (the reader checks it against the date).
    pub doy: u16,
    pub values: [IagaValue; 4],
}

impl DataRecord {
    /// A record at `time` with the day of year computed from its date.
    pub fn new(time: NaiveDateTime, values: [IagaValue; 4]) -> DataRecord {
        DataRecord {
            time,
            doy: day_of_year(time),
            values,
        }
    }
}

pub(crate) fn day_of_year(time: NaiveDateTime) -> u16 {
    // ordinal() is 1..=366.
    time.date().ordinal() as u16
}

/// A header record: label (`Station Name`) and value (`Boulder`), both without padding.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct HeaderRecord {
    pub label: String,
    pub value: String,
}

/// Everything before the data records.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct IagaHeader {
    /// Header records in file order.
    pub records: Vec<HeaderRecord>,
    /// Comment texts in file order, without the leading `# ` and the trailing padding and `|`
    /// (leading spaces inside the text are kept: they are part of its layout).
    pub comments: Vec<String>,
    /// The element code of each data column (`H`, `D`, `Z`, `F`), from the column-header line.
    pub elements: [String; 4],
}

impl IagaHeader {
    /// A header from its parts.
    pub fn new(records: Vec<HeaderRecord>, comments: Vec<String>, elements: [String; 4]) -> Self {
        IagaHeader {
            records,
            comments,
            elements,
        }
    }

    /// The value of the header record with this label; labels compare ignoring letter case
    /// and runs of spaces (`IAGA Code` finds `IAGA CODE`).
    pub fn get(&self, label: &str) -> Option<&str> {
        self.records
            .iter()
            .find(|record| same_label(&record.label, label))
            .map(|record| record.value.as_str())
    }

    /// The station's IAGA code (`BOU`), from the `IAGA CODE` record.
    pub fn station(&self) -> Option<&str> {
        self.get("IAGA CODE").filter(|code| !code.is_empty())
    }
}

pub(crate) fn same_label(a: &str, b: &str) -> bool {
    let mut a = a.split_whitespace();
    let mut b = b.split_whitespace();
    loop {
        match (a.next(), b.next()) {
            (None, None) => return true,
            (Some(x), Some(y)) if x.eq_ignore_ascii_case(y) => {}
            _ => return false,
        }
    }
}

#[cfg(test)]
mod tests {
    use chrono::NaiveDate;

    use super::*;

    #[test]
    fn markers_in_any_decimal_form() {
        for text in ["99999", "99999.0", "99999.00"] {
            let number: f64 = text.parse().expect("number");
            assert_eq!(IagaValue::from_number(number), IagaValue::Missing, "{text}");
        }
        for text in ["88888", "88888.00"] {
            let number: f64 = text.parse().expect("number");
            assert_eq!(
                IagaValue::from_number(number),
                IagaValue::NotRecorded,
                "{text}"
            );
        }
        assert_eq!(
            IagaValue::from_number(99_999.01),
            IagaValue::Value(99_999.01)
        );
        assert_eq!(IagaValue::Missing.value(), None);
        assert_eq!(IagaValue::Value(-9.99).value(), Some(-9.99));
    }

    #[test]
    fn day_of_year_of_a_leap_year() {
        let time = NaiveDate::from_ymd_opt(2024, 12, 31)
            .and_then(|d| d.and_hms_opt(23, 59, 0))
            .expect("valid");
        assert_eq!(DataRecord::new(time, [IagaValue::Missing; 4]).doy, 366);
    }

    #[test]
    fn header_lookup_ignores_case_and_spacing() {
        let header = IagaHeader::new(
            vec![HeaderRecord {
                label: "IAGA CODE".into(),
                value: "BOU".into(),
            }],
            vec![],
            ["H", "D", "Z", "F"].map(String::from),
        );
        assert_eq!(header.get("iaga  code"), Some("BOU"));
        assert_eq!(header.station(), Some("BOU"));
        assert_eq!(header.get("IAGA"), None);
    }
}
