//! Why a comparison cannot give numbers.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ComparisonError {
    #[error(
        "{element}: {pairs} sample(s) at common times with values in both series; at least \
         {required} needed"
    )]
    TooFewPairs {
        element: String,
        pairs: usize,
        required: usize,
    },
    #[error(
        "{element}: the reference does not vary over the common interval (all {pairs} values \
         equal), so no scale ratio can be fitted"
    )]
    ConstantReference { element: String, pairs: usize },
    #[error("{element}: value {index} of the {series} is not a finite number ({value})")]
    NotFinite {
        element: String,
        series: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{element}: the reference has {reference} values but the candidate {candidate}")]
    LengthMismatch {
        element: String,
        reference: usize,
        candidate: usize,
    },
    #[error("{element}: {times} times were given for {pairs} pairs")]
    TimesMismatch {
        element: String,
        times: usize,
        pairs: usize,
    },
    #[error(
        "{element}: time {index} is not after the one before it (the pairs must be in time order, once each)"
    )]
    TimesOutOfOrder { element: String, index: usize },
    #[error("the {series} file has no element {element} (its elements are {available})")]
    UnknownElement {
        series: &'static str,
        element: String,
        available: String,
    },
    #[error(
        "the two files have no element code in common (reference {reference}, candidate \
         {candidate}): name the pairs to compare"
    )]
    NoCommonElement {
        reference: String,
        candidate: String,
    },
    #[error("no element pairs to compare")]
    NoPairs,
    #[error("no element could be compared: {reasons}")]
    NothingComparable { reasons: String },
    /// A caller's runner of [`super::ElementJob`]s returned a different number of outcomes
    /// (a programming error, named rather than reported as a shorter comparison).
    #[error("{expected} elements were to be compared but {returned} results came back")]
    LostElements { expected: usize, returned: usize },
    #[error(
        "the {what} must be a finite number above zero (or zero for a resolution), not {value}"
    )]
    BadPrecision { what: &'static str, value: f64 },
    #[error("the {series} file has no data records")]
    NoRecords { series: &'static str },
    #[error(
        "the {series} file's records are not in time order: record {record} ({time}) does not \
         follow {previous}"
    )]
    NotInTimeOrder {
        series: &'static str,
        record: usize,
        time: String,
        previous: String,
    },
    #[error(
        "the two files do not overlap in time: the reference covers {reference}, the candidate \
         {candidate}"
    )]
    NoOverlap {
        reference: String,
        candidate: String,
    },
    #[error(
        "the reference is from station {reference} but the candidate from {candidate}: the \
         files are not from the same observatory (if that is meant, allow different stations)"
    )]
    DifferentStations {
        reference: String,
        candidate: String,
    },
}
