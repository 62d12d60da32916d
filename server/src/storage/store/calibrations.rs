//! Calibration sessions: the `calibrations` table (a session's record, one JSON document) and
//! the `calibration_entries` table (every entry of its history, with the procedure as it was
//! after it).

use async_trait::async_trait;
use chrono::{DateTime, Utc};
use sqlx::query::Query;
use sqlx::{Database, Encode, Type};
use taratura_shared::api::CalibrationEventView;

use macro_rules_attribute::apply;

use super::{Dialect, Store, Stored, for_every_backend};
use crate::storage::error::is_unique_violation;
use crate::storage::rows::{parse_calibration, parse_calibration_entry};
use crate::storage::{CalibrationRecord, StorageError, StoredCalibration};

/// The calibration sessions this server hosted, with their history.
#[async_trait]
pub trait CalibrationStore: Send + Sync {
    /// Stores a new session; refuses a second active one for the same instrument
    /// ([`StorageError::ActiveCalibration`], naming the active one). Returns its id.
    async fn create_calibration(&self, record: &CalibrationRecord) -> Result<i64, StorageError>;
    /// Appends a history entry and rewrites the session's record, atomically.
    async fn append_calibration_entry(
        &self,
        id: i64,
        entry: &CalibrationEventView,
        record: &CalibrationRecord,
    ) -> Result<(), StorageError>;
    /// Rewrites the session's record (a measurement started, the DAC codes it set).
    async fn update_calibration(
        &self,
        id: i64,
        record: &CalibrationRecord,
    ) -> Result<(), StorageError>;
    async fn get_calibration(&self, id: i64) -> Result<Option<StoredCalibration>, StorageError>;
    /// Up to `limit` sessions, newest first, without their history.
    async fn list_calibrations(
        &self,
        limit: u32,
    ) -> Result<Vec<(i64, CalibrationRecord)>, StorageError>;
    /// The active sessions with their history (to resume them after a restart).
    async fn active_calibrations(&self) -> Result<Vec<StoredCalibration>, StorageError>;
    /// The sessions of the instrument with this serial number, oldest first.
    async fn calibrations_of(
        &self,
        serial_number: u32,
    ) -> Result<Vec<(i64, CalibrationRecord)>, StorageError>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> CalibrationStore for Store<DB> {
    async fn create_calibration(&self, record: &CalibrationRecord) -> Result<i64, StorageError> {
        let json = serde_json::to_string(record)?;
        let key = record.instrument.key();
        let inserted = sqlx::query_scalar(
            "INSERT INTO calibrations \
             (instrument_key, status, operator, started, finished, record_json, serial_number) \
             VALUES ($1, $2, $3, $4, $5, $6, $7) RETURNING id",
        )
        .bind(&key)
        .bind(record.status.name())
        .bind(&record.operator)
        .bind(record.started)
        .bind(record.finished)
        .bind(json)
        .bind(record.instrument.serial_number.map(i64::from))
        .fetch_one(&self.pool)
        .await;
        match inserted {
            Ok(id) => Ok(id),
            // The only unique index besides the id: calibrations_one_active.
            Err(err) if is_unique_violation(&err) => {
                let active: Option<i64> = sqlx::query_scalar(
                    "SELECT id FROM calibrations WHERE instrument_key = $1 AND status = 'active'",
                )
                .bind(&key)
                .fetch_optional(&self.pool)
                .await?;
                Err(StorageError::ActiveCalibration {
                    instrument: key,
                    id: active.unwrap_or_default(),
                })
            }
            Err(err) => Err(err.into()),
        }
    }

    /// The record is written first: its row lock (PostgreSQL; SQLite's write lock) makes
    /// concurrent appends to one session wait for each other, so each reads the `seq` the
    /// one before it committed.
    async fn append_calibration_entry(
        &self,
        id: i64,
        entry: &CalibrationEventView,
        record: &CalibrationRecord,
    ) -> Result<(), StorageError> {
        let entry_json = serde_json::to_string(entry)?;
        let procedure_json = serde_json::to_string(&record.procedure)?;
        let mut transaction = self.pool.begin().await?;
        let written = record_update::<DB>(id, record)?
            .execute(&mut *transaction)
            .await?;
        if DB::rows_affected(&written) == 0 {
            return Err(StorageError::UnknownCalibration(id));
        }
        sqlx::query(
            "INSERT INTO calibration_entries \
             (calibration_id, seq, time, user_name, entry_json, procedure_json) \
             VALUES ($1, (SELECT COALESCE(MAX(seq), 0) + 1 FROM calibration_entries \
             WHERE calibration_id = $1), $2, $3, $4, $5)",
        )
        .bind(id)
        .bind(entry.time)
        .bind(&entry.user)
        .bind(entry_json)
        .bind(procedure_json)
        .execute(&mut *transaction)
        .await?;
        transaction.commit().await?;
        Ok(())
    }

    async fn update_calibration(
        &self,
        id: i64,
        record: &CalibrationRecord,
    ) -> Result<(), StorageError> {
        let written = record_update::<DB>(id, record)?.execute(&self.pool).await?;
        if DB::rows_affected(&written) == 0 {
            return Err(StorageError::UnknownCalibration(id));
        }
        Ok(())
    }

    async fn get_calibration(&self, id: i64) -> Result<Option<StoredCalibration>, StorageError> {
        let json: Option<String> =
            sqlx::query_scalar("SELECT record_json FROM calibrations WHERE id = $1")
                .bind(id)
                .fetch_optional(&self.pool)
                .await?;
        let Some(json) = json else {
            return Ok(None);
        };
        let record = parse_calibration(id, &json)?;
        let rows: Vec<(i64, String)> = sqlx::query_as(
            "SELECT seq, entry_json FROM calibration_entries WHERE calibration_id = $1 \
             ORDER BY seq",
        )
        .bind(id)
        .fetch_all(&self.pool)
        .await?;
        let entries = rows
            .into_iter()
            .map(|(seq, json)| parse_calibration_entry(id, seq, &json))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Some(StoredCalibration {
            id,
            record,
            entries,
        }))
    }

    async fn list_calibrations(
        &self,
        limit: u32,
    ) -> Result<Vec<(i64, CalibrationRecord)>, StorageError> {
        let rows: Vec<(i64, String)> =
            sqlx::query_as("SELECT id, record_json FROM calibrations ORDER BY id DESC LIMIT $1")
                .bind(i64::from(limit))
                .fetch_all(&self.pool)
                .await?;
        rows.into_iter()
            .map(|(id, json)| Ok((id, parse_calibration(id, &json)?)))
            .collect()
    }

    async fn active_calibrations(&self) -> Result<Vec<StoredCalibration>, StorageError> {
        let ids: Vec<i64> =
            sqlx::query_scalar("SELECT id FROM calibrations WHERE status = 'active' ORDER BY id")
                .fetch_all(&self.pool)
                .await?;
        let mut out = Vec::new();
        for id in ids {
            if let Some(stored) = self.get_calibration(id).await? {
                out.push(stored);
            }
        }
        Ok(out)
    }

    async fn calibrations_of(
        &self,
        serial_number: u32,
    ) -> Result<Vec<(i64, CalibrationRecord)>, StorageError> {
        let rows: Vec<(i64, String)> = sqlx::query_as(
            "SELECT id, record_json FROM calibrations WHERE serial_number = $1 ORDER BY id",
        )
        .bind(i64::from(serial_number))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter()
            .map(|(id, json)| Ok((id, parse_calibration(id, &json)?)))
            .collect()
    }
}

/// The statement that rewrites session `id`'s record (its status and end with it).
fn record_update<DB: Database>(
    id: i64,
    record: &CalibrationRecord,
) -> Result<Query<'static, DB, DB::Arguments>, StorageError>
where
    for<'a> &'a str: Encode<'a, DB> + Type<DB>,
    String: Stored<DB>,
    i64: Stored<DB>,
    Option<DateTime<Utc>>: Stored<DB>,
{
    let json = serde_json::to_string(record)?;
    Ok(sqlx::query(
        "UPDATE calibrations SET status = $1, finished = $2, record_json = $3 WHERE id = $4",
    )
    .bind(record.status.name())
    .bind(record.finished)
    .bind(json)
    .bind(id))
}
