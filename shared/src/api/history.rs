//! An instrument's history: where it has been, and every coefficient set it held — read from
//! it, imported from a `.def`, written by a calibration, restored from a backup. The JSON keys
//! here are a contract: the archive and observatory scripts are written against them.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use crate::coefficients::Coefficients;
use crate::lean_de::tagged_enum;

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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordSource {
    #[default]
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

tagged_enum! {
    /// Where a write of coefficients comes from, so that the history records it as what it is.
    #[derive(Debug, Clone, PartialEq, Eq, Serialize)]
    #[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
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
}

/// One coefficient over an instrument's sets, in ppm of its value in the first set: the
/// trend the History page plots. A first value of zero has no relative change: `None`.
pub fn trend_ppm(
    sets: &[CoefficientSetView],
    key: crate::coefficients::CoefficientKey,
) -> Option<Vec<(DateTime<Utc>, f64)>> {
    let first = sets.first()?.coefficients.get(key);
    if first == 0.0 || !first.is_finite() {
        return None;
    }
    Some(
        sets.iter()
            .map(|s| {
                (
                    s.time,
                    (s.coefficients.get(key) - first) / first.abs() * 1e6,
                )
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coefficients::CoefficientKey;

    fn set(days: i64, k1x: f64) -> CoefficientSetView {
        let mut coefficients = Coefficients::seed_example();
        coefficients.k1x = k1x;
        CoefficientSetView {
            id: format!("{days}"),
            time: DateTime::<Utc>::UNIX_EPOCH + chrono::TimeDelta::days(days),
            kind: CoefficientSetKind::Calibration,
            observatory: None,
            user: "anna".into(),
            session: None,
            coefficients,
            note: None,
            source: RecordSource::Local,
        }
    }

    #[test]
    fn the_trend_is_in_ppm_of_the_first_set() {
        let sets = [set(0, -2.0), set(365, -2.001), set(730, -1.999)];
        let trend = trend_ppm(&sets, CoefficientKey::K1x).expect("a trend");
        let ppm: Vec<f64> = trend.iter().map(|(_, p)| (p * 1e3).round() / 1e3).collect();
        assert_eq!(ppm, [0.0, -500.0, 500.0]);
        assert_eq!(trend[1].0, sets[1].time);
        assert_eq!(trend_ppm(&[], CoefficientKey::K1x), None);
        assert_eq!(trend_ppm(&[set(0, 0.0)], CoefficientKey::K1x), None);
    }

    #[test]
    fn kinds_and_origins_keep_their_json_names() {
        let json = serde_json::to_string(&CoefficientSetKind::Restore).expect("json");
        assert_eq!(json, "\"restore\"");
        let origin: WriteOrigin =
            serde_json::from_str(r#"{"kind": "restore", "backup": 4}"#).expect("origin");
        assert_eq!(origin, WriteOrigin::Restore { backup: 4 });
        assert!(serde_json::from_str::<WriteOrigin>(r#"{"kind": "magic"}"#).is_err());
        for kind in ["read", "import", "calibration", "restore"] {
            assert_eq!(
                CoefficientSetKind::parse(kind).map(|k| k.as_str()),
                Some(kind)
            );
        }
    }
}

tagged_enum! {
    /// What an observatory pushes to the archive (`POST /api/archive/items`, with its archive
    /// token): one coefficient set or one finished session, each by its UUID, so that a retried
    /// push is stored once.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
    pub enum ArchiveItem {
        /// A coefficient set of an instrument, as the observatory recorded it.
        CoefficientSet {
            model: String,
            serial_number: u32,
            station: Option<u8>,
            set: Box<CoefficientSetView>,
        },
        /// A finished calibration session: its export (`GET /api/calibrations/{id}/export`).
        Calibration {
            uuid: String,
            serial_number: Option<u32>,
            export: serde_json::Value,
        },
    }
}

impl ArchiveItem {
    /// The UUID the archive keeps it under.
    pub fn uuid(&self) -> &str {
        match self {
            ArchiveItem::CoefficientSet { set, .. } => &set.id,
            ArchiveItem::Calibration { uuid, .. } => uuid,
        }
    }
}

/// The archive's answer to a push: whether it was new.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArchiveReceipt {
    /// `false`: the archive had it already (a retried push).
    pub stored: bool,
}

/// `GET /api/archive/status`: whether this server pushes its history to a shared archive, and
/// how its outbox stands (all zero and null without an archive).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArchiveStatus {
    pub configured: bool,
    /// The archive's base URL.
    #[serde(default)]
    pub url: Option<String>,
    /// Items waiting to be delivered (each coefficient set and finished session is one).
    #[serde(default)]
    pub pending: u64,
    /// Items delivered since the outbox began.
    #[serde(default)]
    pub delivered: u64,
    /// Why the oldest waiting item was not delivered at its last attempt.
    #[serde(default)]
    pub last_error: Option<String>,
    /// How often the oldest waiting item was tried.
    #[serde(default)]
    pub attempts: u64,
    /// When it is tried again (retries back off from 1 s to 5 min).
    #[serde(default)]
    pub next_attempt: Option<DateTime<Utc>>,
    /// When an item was last delivered.
    #[serde(default)]
    pub last_delivery: Option<DateTime<Utc>>,
}

impl ArchiveStatus {
    /// A server that pushes to no archive.
    pub fn not_configured() -> ArchiveStatus {
        ArchiveStatus {
            configured: false,
            url: None,
            pending: 0,
            delivered: 0,
            last_error: None,
            attempts: 0,
            next_attempt: None,
            last_delivery: None,
        }
    }
}
