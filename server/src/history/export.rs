//! A session whole, as one JSON document: what `GET /api/calibrations/{id}/export` answers and
//! what an observatory pushes to the archive. The record holds the procedure with every
//! measurement, so the shared core recomputes the session's results from it.

use chrono::{DateTime, Utc};
use serde::Serialize;
use taratura_shared::api::CalibrationEventView;

use crate::storage::{CalibrationRecord, StoredCalibration};

/// Names the document's layout, for the tools that read it.
pub const SESSION_FORMAT: &str = "taratura-session/1";

#[derive(Debug, Serialize)]
pub struct SessionExport {
    pub format: &'static str,
    pub id: i64,
    pub exported: DateTime<Utc>,
    pub record: CalibrationRecord,
    pub entries: Vec<CalibrationEventView>,
}

impl SessionExport {
    pub fn of(stored: StoredCalibration, exported: DateTime<Utc>) -> SessionExport {
        SessionExport {
            format: SESSION_FORMAT,
            id: stored.id,
            exported,
            record: stored.record,
            entries: stored.entries,
        }
    }
}
