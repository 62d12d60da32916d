//! Why an IAGA-2002 text cannot be read, or records cannot be written.

use thiserror::Error;

/// A reading error, with the 1-based line where it was found.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("line {line}: {kind}")]
pub struct IagaError {
    pub line: usize,
    pub kind: IagaErrorKind,
}

/// What is wrong with a line.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IagaErrorKind {
    #[error("bad date {0:?}: expected YYYY-MM-DD")]
    BadDate(String),
    #[error("bad time {0:?}: expected hh:mm:ss.sss")]
    BadTime(String),
    #[error("bad day of year {0:?}: expected 1 to 366")]
    BadDoy(String),
    #[error("day of year {found} does not match the date (day {expected})")]
    DoyMismatch { found: u16, expected: u16 },
    #[error("bad number {text:?} for element {element} (column {column})")]
    BadNumber {
        /// 1-based field number in the record (date is 1, the first element 4).
        column: usize,
        element: String,
        text: String,
    },
    #[error("wrong column count: {found} fields, expected 7 (date, time, day of year, 4 values)")]
    WrongColumnCount { found: usize },
    #[error(
        "missing column-header line (`DATE       TIME         DOY     BOUH …`) before the data"
    )]
    MissingColumnHeader,
    #[error("bad column-header line {0:?}: expected DATE TIME DOY and four element columns")]
    BadColumnHeader(String),
}

/// Why a header or records cannot be written as a strict IAGA-2002 file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IagaWriteError {
    #[error("the header has no {0:?} record")]
    MissingHeaderRecord(&'static str),
    #[error("header record {0:?} is not one of the 12 records of the format")]
    UnexpectedHeaderRecord(String),
    #[error("header record {label:?} appears twice")]
    DuplicateHeaderRecord { label: &'static str },
    #[error("Format must be IAGA-2002, not {0:?}")]
    WrongFormat(String),
    #[error("{what} {text:?} is longer than {max} characters")]
    TooLong {
        what: String,
        text: String,
        max: usize,
    },
    #[error("{what} {text:?} holds a character other than printable ASCII or `|`")]
    NotPrintableAscii { what: String, text: String },
    #[error("IAGA code {0:?} must be 3 upper-case letters or digits")]
    BadStationCode(String),
    #[error("element code {0:?} must be one upper-case letter or digit")]
    BadElement(String),
    #[error("record {record}: year {year} does not fit YYYY")]
    YearOutOfRange { record: usize, year: i32 },
    #[error(
        "record {record}: time {time} cannot be written as hh:mm:ss.sss (finer than a millisecond, or a leap second)"
    )]
    UnwritableTime { record: usize, time: String },
    #[error("record {record}: day of year {found} does not match the date (day {expected})")]
    DoyMismatch {
        record: usize,
        found: u16,
        expected: u16,
    },
    #[error("record {record}: {element} value {value} does not fit the 9-character field")]
    /// Also for NaN and infinities.
    ValueOutOfRange {
        record: usize,
        element: String,
        value: f64,
    },
    #[error("record {record}: {element} value {value} would be written as a missing-data marker")]
    ValueIsMarker {
        record: usize,
        element: String,
        value: f64,
    },
}
