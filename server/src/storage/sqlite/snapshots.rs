//! The `coefficient_snapshots` table: the coefficients as they were before each write.

use sqlx::SqlitePool;
use taratura_shared::coefficients::write_def;

use crate::storage::rows::SnapshotRow;
use crate::storage::{CoefficientSnapshot, NewSnapshot, StorageError};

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
