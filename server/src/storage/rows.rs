//! Rows as every backend reads them, and how they become records. The row types derive
//! `sqlx::FromRow` for any database whose column types decode into their fields (SQLite's
//! text times and PostgreSQL's `TIMESTAMPTZ` both decode into `DateTime<Utc>`), so a corrupt
//! row is reported the same way whichever database it came from.

use chrono::{DateTime, Utc};
use taratura_shared::api::{
    AuditEntry, CalibrationEventView, CoefficientSetKind, CoefficientSetView, InstrumentSummary,
    Observatory, RecordSource, Role,
};
use taratura_shared::coefficients::Coefficients;

use crate::storage::{CalibrationRecord, CoefficientSnapshot, StorageError, UserRecord};

/// A role as stored in the `users` table of user `name`.
pub(crate) fn parse_role(name: &str, role: &str) -> Result<Role, StorageError> {
    role.parse::<Role>()
        .map_err(|detail| StorageError::Corrupt {
            table: "users",
            key: name.to_string(),
            detail,
        })
}

#[derive(sqlx::FromRow)]
pub(crate) struct UserRow {
    name: String,
    role: String,
    created_at: DateTime<Utc>,
}

impl UserRow {
    pub(crate) fn into_record(self) -> Result<UserRecord, StorageError> {
        let role = parse_role(&self.name, &self.role)?;
        Ok(UserRecord {
            name: self.name,
            role,
            created_at: self.created_at,
        })
    }
}

#[derive(sqlx::FromRow)]
pub(crate) struct AuditRow {
    id: i64,
    time: DateTime<Utc>,
    user_name: String,
    command: String,
    arguments: String,
    outcome: String,
    ok: bool,
}

impl AuditRow {
    pub(crate) fn into_entry(self) -> Result<AuditEntry, StorageError> {
        let arguments =
            serde_json::from_str(&self.arguments).map_err(|err| StorageError::Corrupt {
                table: "audit_log",
                key: self.id.to_string(),
                detail: format!("arguments are not JSON: {err}"),
            })?;
        Ok(AuditEntry {
            id: self.id,
            time: self.time,
            user: self.user_name,
            command: self.command,
            arguments,
            outcome: self.outcome,
            ok: self.ok,
        })
    }
}

#[derive(sqlx::FromRow)]
pub(crate) struct SnapshotRow {
    id: i64,
    instrument: String,
    time: DateTime<Utc>,
    user_name: String,
    reason: String,
    coefficients_json: String,
    def_text: String,
}

impl SnapshotRow {
    pub(crate) fn into_snapshot(self) -> Result<CoefficientSnapshot, StorageError> {
        let coefficients: Coefficients =
            serde_json::from_str(&self.coefficients_json).map_err(|err| StorageError::Corrupt {
                table: "coefficient_snapshots",
                key: self.id.to_string(),
                detail: format!("coefficients JSON: {err}"),
            })?;
        Ok(CoefficientSnapshot {
            id: self.id,
            instrument: self.instrument,
            time: self.time,
            user: self.user_name,
            reason: self.reason,
            coefficients,
            def_text: self.def_text,
        })
    }
}

fn corrupt_calibration(id: i64, detail: String) -> StorageError {
    StorageError::Corrupt {
        table: "calibrations",
        key: id.to_string(),
        detail,
    }
}

/// The record JSON of calibration session `id`.
pub(crate) fn parse_calibration(id: i64, json: &str) -> Result<CalibrationRecord, StorageError> {
    serde_json::from_str(json).map_err(|err| corrupt_calibration(id, format!("record JSON: {err}")))
}

/// History entry `seq` of calibration session `id`.
pub(crate) fn parse_calibration_entry(
    id: i64,
    seq: i64,
    json: &str,
) -> Result<CalibrationEventView, StorageError> {
    serde_json::from_str(json)
        .map_err(|err| corrupt_calibration(id, format!("entry {seq} JSON: {err}")))
}

#[derive(sqlx::FromRow)]
pub(crate) struct ObservatoryRow {
    code: String,
    name: String,
    latitude: Option<f64>,
    longitude: Option<f64>,
    elevation_m: Option<f64>,
}

impl ObservatoryRow {
    pub(crate) fn into_observatory(self) -> Observatory {
        Observatory {
            code: self.code,
            name: self.name,
            latitude: self.latitude,
            longitude: self.longitude,
            elevation_m: self.elevation_m,
        }
    }
}

#[derive(sqlx::FromRow)]
pub(crate) struct InstrumentRow {
    model: String,
    serial_number: i64,
    station: Option<i64>,
    observatory: Option<String>,
    first_seen: DateTime<Utc>,
    last_seen: DateTime<Utc>,
}

impl InstrumentRow {
    pub(crate) fn into_summary(self) -> Result<InstrumentSummary, StorageError> {
        let key = format!("{} #{}", self.model, self.serial_number);
        Ok(InstrumentSummary {
            serial_number: u32::try_from(self.serial_number)
                .map_err(|_| corrupt_instrument(&key))?,
            station: self
                .station
                .map(u8::try_from)
                .transpose()
                .map_err(|_| corrupt_instrument(&key))?,
            model: self.model,
            observatory: self.observatory,
            source: RecordSource::Local,
            first_seen: self.first_seen,
            last_seen: self.last_seen,
        })
    }
}

fn corrupt_instrument(key: &str) -> StorageError {
    StorageError::Corrupt {
        table: "instruments",
        key: key.to_string(),
        detail: "serial number or station out of range".into(),
    }
}

#[derive(sqlx::FromRow)]
pub(crate) struct SetRow {
    uuid: String,
    time: DateTime<Utc>,
    kind: String,
    observatory: Option<String>,
    user_name: String,
    calibration_id: Option<i64>,
    note: Option<String>,
    coefficients_json: String,
}

impl SetRow {
    pub(crate) fn into_view(self) -> Result<CoefficientSetView, StorageError> {
        let corrupt = |detail: String| StorageError::Corrupt {
            table: "coefficient_sets",
            key: self.uuid.clone(),
            detail,
        };
        let kind = CoefficientSetKind::parse(&self.kind)
            .ok_or_else(|| corrupt(format!("kind {:?}", self.kind)))?;
        let coefficients: Coefficients = serde_json::from_str(&self.coefficients_json)
            .map_err(|e| corrupt(format!("coefficients JSON: {e}")))?;
        Ok(CoefficientSetView {
            id: self.uuid,
            time: self.time,
            kind,
            observatory: self.observatory,
            user: self.user_name,
            session: self.calibration_id,
            coefficients,
            note: self.note,
            source: RecordSource::Local,
        })
    }
}
