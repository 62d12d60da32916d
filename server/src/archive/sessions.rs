//! Sessions kept in the shared archive: listed with an instrument's own, opened by UUID (their
//! export and certificate), wherever the user is — on the archive itself, where they are in
//! its database, or at an observatory, which asks the archive with its token.

use serde_json::Value;
use taratura_shared::api::{CalibrationSummary, RecordSource};

use crate::AppState;
use crate::error::ApiError;
use crate::storage::CalibrationRecord;

/// A pushed session's export, with the observatory that pushed it.
pub struct ArchivedSession {
    pub observatory: String,
    pub export: Value,
}

impl ArchivedSession {
    /// From the stored row: (observatory, export JSON).
    pub fn from_row((observatory, text): (String, String)) -> Result<ArchivedSession, ApiError> {
        let export = serde_json::from_str(&text)
            .map_err(|e| ApiError::Internal(anyhow::anyhow!("an archived export: {e}")))?;
        Ok(ArchivedSession {
            observatory,
            export,
        })
    }

    /// The record inside the export (checked readable when it was received), naming the
    /// observatory that pushed it when it names none.
    pub fn record(&self) -> Result<CalibrationRecord, ApiError> {
        let mut record: CalibrationRecord = serde_json::from_value(self.export["record"].clone())
            .map_err(|e| {
            ApiError::Internal(anyhow::anyhow!("an archived session's record: {e}"))
        })?;
        if record.observatory.is_none() {
            record.observatory = Some(self.observatory.clone());
        }
        Ok(record)
    }

    /// The session's number at the observatory that ran it.
    pub fn id(&self) -> i64 {
        self.export["id"].as_i64().unwrap_or(0)
    }

    /// Its summary in an instrument's list, marked as the archive's.
    pub fn summary(&self) -> Result<CalibrationSummary, ApiError> {
        let mut summary = crate::api::calibrations::summary_of(self.id(), self.record()?);
        summary.source = RecordSource::Archive;
        Ok(summary)
    }
}

/// The sessions of instrument `serial` kept in this server's archive tables (an archive's).
pub async fn stored_of(state: &AppState, serial: u32) -> Result<Vec<ArchivedSession>, ApiError> {
    state
        .storage
        .archived_calibrations_of(serial)
        .await?
        .into_iter()
        .map(ArchivedSession::from_row)
        .collect()
}

/// The session kept under `uuid`: in this server's archive tables, or else in the shared
/// archive this server pushes to.
pub async fn find(state: &AppState, uuid: &str) -> Result<ArchivedSession, ApiError> {
    if uuid::Uuid::parse_str(uuid).is_err() {
        return Err(ApiError::BadRequest(format!(
            "{uuid:?} is not a session UUID"
        )));
    }
    if let Some(row) = state.storage.archived_calibration(uuid).await? {
        return ArchivedSession::from_row(row);
    }
    if let Some(link) = &state.archive {
        return match super::lookup::session_export(link, uuid).await {
            Ok(Some((observatory, export))) => Ok(ArchivedSession {
                observatory,
                export,
            }),
            Ok(None) => Err(ApiError::NotFound(format!(
                "the archive keeps no session {uuid}"
            ))),
            Err(error) => Err(ApiError::Unavailable(error)),
        };
    }
    Err(ApiError::NotFound(format!("no archived session {uuid}")))
}
