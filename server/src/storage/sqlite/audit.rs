//! The `audit_log` table: append-only record of instrument commands.

use chrono::{DateTime, Utc};
use sqlx::SqlitePool;
use taratura_shared::api::AuditEntry;

use crate::storage::{NewAuditEntry, StorageError};

#[derive(sqlx::FromRow)]
struct AuditRow {
    id: i64,
    time: DateTime<Utc>,
    user_name: String,
    command: String,
    arguments: String,
    outcome: String,
    ok: bool,
}

impl AuditRow {
    fn into_entry(self) -> Result<AuditEntry, StorageError> {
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
