//! The `calibrations` and `calibration_entries` tables.

use sqlx::PgPool;
use taratura_shared::api::CalibrationEventView;

use crate::storage::error::is_unique_violation;
use crate::storage::rows::{parse_calibration, parse_calibration_entry};
use crate::storage::{CalibrationRecord, StorageError, StoredCalibration};

pub(super) async fn create(pool: &PgPool, record: &CalibrationRecord) -> Result<i64, StorageError> {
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
    .fetch_one(pool)
    .await;
    match inserted {
        Ok(id) => Ok(id),
        // The only unique index besides the id: calibrations_one_active.
        Err(err) if is_unique_violation(&err) => {
            let active: Option<i64> = sqlx::query_scalar(
                "SELECT id FROM calibrations WHERE instrument_key = $1 AND status = 'active'",
            )
            .bind(&key)
            .fetch_optional(pool)
            .await?;
            Err(StorageError::ActiveCalibration {
                instrument: key,
                id: active.unwrap_or_default(),
            })
        }
        Err(err) => Err(err.into()),
    }
}

/// Appends `entry` and rewrites the record, in one transaction: both or neither. The record is
/// written first: its row lock makes concurrent appends to one session wait for each other, so
/// each reads the `seq` the one before it committed.
pub(super) async fn append(
    pool: &PgPool,
    id: i64,
    entry: &CalibrationEventView,
    record: &CalibrationRecord,
) -> Result<(), StorageError> {
    let entry_json = serde_json::to_string(entry)?;
    let procedure_json = serde_json::to_string(&record.procedure)?;
    let mut tx = pool.begin().await?;
    write_record(&mut tx, id, record).await?;
    sqlx::query(
        "INSERT INTO calibration_entries (calibration_id, seq, time, user_name, entry_json, procedure_json) \
         VALUES ($1, (SELECT COALESCE(MAX(seq), 0) + 1 FROM calibration_entries WHERE calibration_id = $1), \
         $2, $3, $4, $5)",
    )
    .bind(id)
    .bind(entry.time)
    .bind(&entry.user)
    .bind(entry_json)
    .bind(procedure_json)
    .execute(&mut *tx)
    .await?;
    tx.commit().await?;
    Ok(())
}

pub(super) async fn update(
    pool: &PgPool,
    id: i64,
    record: &CalibrationRecord,
) -> Result<(), StorageError> {
    let mut tx = pool.begin().await?;
    write_record(&mut tx, id, record).await?;
    tx.commit().await?;
    Ok(())
}

async fn write_record(
    tx: &mut sqlx::Transaction<'_, sqlx::Postgres>,
    id: i64,
    record: &CalibrationRecord,
) -> Result<(), StorageError> {
    let json = serde_json::to_string(record)?;
    let done = sqlx::query(
        "UPDATE calibrations SET status = $1, finished = $2, record_json = $3 WHERE id = $4",
    )
    .bind(record.status.name())
    .bind(record.finished)
    .bind(json)
    .bind(id)
    .execute(&mut **tx)
    .await?;
    if done.rows_affected() == 0 {
        return Err(StorageError::UnknownCalibration(id));
    }
    Ok(())
}

pub(super) async fn get(pool: &PgPool, id: i64) -> Result<Option<StoredCalibration>, StorageError> {
    let json: Option<String> =
        sqlx::query_scalar("SELECT record_json FROM calibrations WHERE id = $1")
            .bind(id)
            .fetch_optional(pool)
            .await?;
    let Some(json) = json else {
        return Ok(None);
    };
    let record = parse_calibration(id, &json)?;
    let rows: Vec<(i64, String)> = sqlx::query_as(
        "SELECT seq, entry_json FROM calibration_entries WHERE calibration_id = $1 ORDER BY seq",
    )
    .bind(id)
    .fetch_all(pool)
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

pub(super) async fn list(
    pool: &PgPool,
    limit: u32,
) -> Result<Vec<(i64, CalibrationRecord)>, StorageError> {
    let rows: Vec<(i64, String)> =
        sqlx::query_as("SELECT id, record_json FROM calibrations ORDER BY id DESC LIMIT $1")
            .bind(i64::from(limit))
            .fetch_all(pool)
            .await?;
    rows.into_iter()
        .map(|(id, json)| Ok((id, parse_calibration(id, &json)?)))
        .collect()
}

pub(super) async fn active(pool: &PgPool) -> Result<Vec<StoredCalibration>, StorageError> {
    let ids: Vec<i64> =
        sqlx::query_scalar("SELECT id FROM calibrations WHERE status = 'active' ORDER BY id")
            .fetch_all(pool)
            .await?;
    let mut out = Vec::new();
    for id in ids {
        if let Some(stored) = get(pool, id).await? {
            out.push(stored);
        }
    }
    Ok(out)
}
