//! Calibration sessions as stored: the session's record and its history entries.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use taratura_shared::api::{
    CalibrationAction, CalibrationEventView, CalibrationStatus, InstrumentIdentity,
};
use taratura_shared::coefficients::Coefficients;
use taratura_shared::procedure::Procedure;

/// Everything about a session except its history: rewritten with every entry. Its `Option`
/// fields came with later releases: missing from an older record, they read as `None`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationRecord {
    pub status: CalibrationStatus,
    pub instrument: InstrumentIdentity,
    pub operator: String,
    pub started: DateTime<Utc>,
    pub finished: Option<DateTime<Utc>>,
    pub note: Option<String>,
    /// The procedure with every record so far (resumable from this form).
    pub procedure: Procedure,
    /// The instrument's coefficients when the session started.
    pub coefficients_before: Coefficients,
    /// The coefficients the instrument holds as far as the session knows (after its writes).
    pub coefficients_now: Coefficients,
    /// DAC codes when the session started.
    pub dac_at_start: [i16; 3],
    /// Put `dac_at_start` back after done or abort.
    pub restore_dac: bool,
    /// The DAC codes the session last set: after a restart, the instrument is checked
    /// against them and set again if it differs.
    pub expected_dac: Option<[i16; 3]>,
    /// A long action that was running when this was written: after a crash it is started
    /// again from its beginning (it applied nothing yet).
    pub pending: Option<PendingAction>,
    /// The IAGA code of the observatory the session ran at, when the server knew it.
    pub observatory: Option<String>,
    /// The reference magnetometer the server was reading when the session started.
    pub reference_instrument: Option<String>,
    /// A UUID: the session keeps one id in every database it reaches (the archive). Sessions
    /// stored before it existed have none.
    pub uuid: Option<String>,
}

/// A long action in progress, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PendingAction {
    pub action: CalibrationAction,
    pub user: String,
    pub started: DateTime<Utc>,
}

/// A stored session with its history, oldest entry first.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredCalibration {
    pub id: i64,
    pub record: CalibrationRecord,
    pub entries: Vec<CalibrationEventView>,
}
