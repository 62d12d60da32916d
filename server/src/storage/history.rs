//! An instrument's history as it goes into storage: sightings and coefficient sets.

use chrono::{DateTime, Utc};
use taratura_shared::api::CoefficientSetKind;
use taratura_shared::coefficients::Coefficients;

/// The instrument was seen (connected, read, calibrated) at a time and place.
#[derive(Debug, Clone, PartialEq)]
pub struct InstrumentSighting {
    pub model: String,
    pub serial_number: u32,
    pub station: Option<u8>,
    pub observatory: Option<String>,
    pub time: DateTime<Utc>,
}

/// A coefficient set before storage.
#[derive(Debug, Clone, PartialEq)]
pub struct NewCoefficientSet {
    /// A UUID; saving the same id twice stores it once (an archive push retried).
    pub id: String,
    pub model: String,
    pub serial_number: u32,
    pub time: DateTime<Utc>,
    pub kind: CoefficientSetKind,
    pub observatory: Option<String>,
    pub user: String,
    pub session: Option<i64>,
    pub note: Option<String>,
    pub coefficients: Coefficients,
}

/// Which instruments `find_instruments` returns: all given conditions must hold.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InstrumentQuery {
    pub serial_number: Option<u32>,
    pub station: Option<u8>,
    pub observatory: Option<String>,
}
