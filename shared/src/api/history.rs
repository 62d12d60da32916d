//! An instrument's history: where it has been, and every coefficient set it held — read from
//! it, imported from a `.def`, written by a calibration, restored from a backup. The JSON keys
//! here are a contract: the archive and observatory scripts are written against them.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use crate::coefficients::Coefficients;

/// The model string of the only instrument Taratura knows.
pub const LEMI025: &str = "LEMI-025";

/// An observatory: its IAGA code and where it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observatory {
    /// The IAGA code, three upper-case letters or digits (`LAQ`).
    pub code: String,
    pub name: String,
    pub latitude: Option<f64>,
    pub longitude: Option<f64>,
    pub elevation_m: Option<f64>,
}

impl Observatory {
    /// Whether `code` is an IAGA code: three upper-case letters or digits.
    pub fn valid_code(code: &str) -> bool {
        code.len() == 3
            && code
                .bytes()
                .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit())
    }
}

/// Where a record was found: this server's own database, or the shared archive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordSource {
    Local,
    Archive,
}

/// One instrument as `GET /api/instruments` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InstrumentSummary {
    /// `"LEMI-025"`.
    pub model: String,
    /// The serial-number byte of the configuration answer (0x30).
    pub serial_number: u32,
    /// The station number of its data frames when last seen.
    pub station: Option<u8>,
    /// The observatory it was last seen at.
    pub observatory: Option<String>,
    pub source: RecordSource,
    pub first_seen: DateTime<Utc>,
    pub last_seen: DateTime<Utc>,
}

/// How a coefficient set came to be recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CoefficientSetKind {
    /// Read from the instrument (on connecting, or on request).
    Read,
    /// Written from a `.def` file or typed in by a person.
    Import,
    /// Written by a calibration session.
    Calibration,
    /// Written back from a backup.
    Restore,
}

impl CoefficientSetKind {
    pub fn as_str(self) -> &'static str {
        match self {
            CoefficientSetKind::Read => "read",
            CoefficientSetKind::Import => "import",
            CoefficientSetKind::Calibration => "calibration",
            CoefficientSetKind::Restore => "restore",
        }
    }

    pub fn parse(text: &str) -> Option<CoefficientSetKind> {
        [
            CoefficientSetKind::Read,
            CoefficientSetKind::Import,
            CoefficientSetKind::Calibration,
            CoefficientSetKind::Restore,
        ]
        .into_iter()
        .find(|k| k.as_str() == text)
    }
}

/// One coefficient set of an instrument, as `GET /api/instruments/{serial}/coefficients`
/// lists them (oldest first).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoefficientSetView {
    /// A UUID: the same set has the same id in every database it reaches.
    pub id: String,
    pub time: DateTime<Utc>,
    pub kind: CoefficientSetKind,
    /// Where the instrument was (the IAGA code of the server that recorded it).
    pub observatory: Option<String>,
    /// Who caused it (`taratura` for a read made by the server on connecting).
    pub user: String,
    /// The calibration session that wrote it (its id on the server that recorded it).
    pub session: Option<i64>,
    /// The 20 coefficients under their `.def` names, exact (the float32 values the
    /// instrument holds).
    pub coefficients: Coefficients,
    /// Why, in words (e.g. "edited by hand", "backup 12").
    #[serde(default)]
    pub note: Option<String>,
    #[serde(default = "local")]
    pub source: RecordSource,
}

fn local() -> RecordSource {
    RecordSource::Local
}

/// Where a write of coefficients comes from, so that the history records it as what it is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum WriteOrigin {
    /// A `.def` file (its name, when known).
    Import {
        #[serde(default)]
        file: Option<String>,
    },
    /// Typed in or edited in the page.
    Edit,
    /// A backup written back.
    Restore { backup: i64 },
}
