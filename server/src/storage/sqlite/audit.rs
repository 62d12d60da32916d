//! The `audit_log` table: append-only record of instrument commands.

use sqlx::SqlitePool;
use taratura_shared::api::AuditEntry;

use crate::storage::rows::AuditRow;
use crate::storage::{NewAuditEntry, StorageError};

pub(super) async fn append(pool: &SqlitePool, entry: NewAuditEntry) -> Result<i64, StorageError> {
    let arguments = serde_json::to_string(&entry.arguments)?;
    let id: i64 = sqlx::query_scalar(
        "INSERT INTO audit_log (time, user_name, command, arguments, outcome, ok) \
         VALUES (?, ?, ?, ?, ?, ?) RETURNING id",
    )
    .bind(entry.time)
    .bind(entry.user)
    .bind(entry.command)
    .bind(arguments)
    .bind(entry.outcome)
    .bind(entry.ok)
    .fetch_one(pool)
    .await?;
    Ok(id)
}

pub(super) async fn list(
    pool: &SqlitePool,
    limit: u32,
    before_id: Option<i64>,
) -> Result<Vec<AuditEntry>, StorageError> {
    sqlx::query_as::<_, AuditRow>(
        "SELECT id, time, user_name, command, arguments, outcome, ok FROM audit_log \
         WHERE ?1 IS NULL OR id < ?1 ORDER BY id DESC LIMIT ?2",
    )
    .bind(before_id)
    .bind(i64::from(limit))
    .fetch_all(pool)
    .await?
    .into_iter()
    .map(AuditRow::into_entry)
    .collect()
}
