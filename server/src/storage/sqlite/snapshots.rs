//! The `coefficient_snapshots` table: the coefficients as they were before each write.

use chrono::{DateTime, Utc};
use sqlx::SqlitePool;
use taratura_shared::coefficients::{Coefficients, write_def};

use crate::storage::{CoefficientSnapshot, NewSnapshot, StorageError};

#[derive(sqlx::FromRow)]
struct SnapshotRow {
    id: i64,
    instrument: String,
    time: DateTime<Utc>,
    user_name: String,
    reason: String,
    coefficients_json: String,
    def_text: String,
}

impl SnapshotRow {
    fn into_snapshot(self) -> Result<CoefficientSnapshot, StorageError> {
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

/// `SELECT` head shared by the queries (a macro, so `concat!` keeps the SQL `'static`).
macro_rules! select_snapshots {
    () => {
        "SELECT id, instrument, time, user_name, reason, coefficients_json, def_text \
         FROM coefficient_snapshots "
    };
}

pub(super) async fn save(pool: &SqlitePool, snapshot: NewSnapshot) -> Result<i64, StorageError> {
    // The .def writer refuses NaN/infinity, which JSON could not hold either.
    let def_text = write_def(&snapshot.coefficients)?;
    let coefficients_json = serde_json::to_string(&snapshot.coefficients)?;
    let id: i64 = sqlx::query_scalar(
        "INSERT INTO coefficient_snapshots \
         (instrument, time, user_name, reason, coefficients_json, def_text) \
         VALUES (?, ?, ?, ?, ?, ?) RETURNING id",
    )
    .bind(snapshot.instrument)
    .bind(snapshot.time)
    .bind(snapshot.user)
    .bind(snapshot.reason)
    .bind(coefficients_json)
    .bind(def_text)
    .fetch_one(pool)
    .await?;
    Ok(id)
}

pub(super) async fn get(
    pool: &SqlitePool,
    id: i64,
) -> Result<Option<CoefficientSnapshot>, StorageError> {
    sqlx::query_as::<_, SnapshotRow>(concat!(select_snapshots!(), "WHERE id = ?"))
        .bind(id)
        .fetch_optional(pool)
        .await?
        .map(SnapshotRow::into_snapshot)
        .transpose()
}

pub(super) async fn list(
    pool: &SqlitePool,
    instrument: &str,
    limit: u32,
) -> Result<Vec<CoefficientSnapshot>, StorageError> {
    sqlx::query_as::<_, SnapshotRow>(concat!(
        select_snapshots!(),
        "WHERE instrument = ? ORDER BY id DESC LIMIT ?"
    ))
    .bind(instrument)
    .bind(i64::from(limit))
    .fetch_all(pool)
    .await?
    .into_iter()
    .map(SnapshotRow::into_snapshot)
    .collect()
}

pub(super) async fn delete(pool: &SqlitePool, id: i64) -> Result<bool, StorageError> {
    let result = sqlx::query("DELETE FROM coefficient_snapshots WHERE id = ?")
        .bind(id)
        .execute(pool)
        .await?;
    Ok(result.rows_affected() > 0)
}
