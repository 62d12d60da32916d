//! The audit trail: the `audit_log` table, an append-only record of instrument commands.

use async_trait::async_trait;
use taratura_shared::api::AuditEntry;

use macro_rules_attribute::apply;

use super::{Dialect, Store, for_every_backend};
use crate::storage::rows::AuditRow;
use crate::storage::{NewAuditEntry, StorageError};

/// Who did what to the instrument, and how it went.
#[async_trait]
pub trait AuditStore: Send + Sync {
    /// Appends to the audit trail; returns the new entry's id (ids increase with time of append).
    async fn append_audit(&self, entry: NewAuditEntry) -> Result<i64, StorageError>;
    /// Up to `limit` entries, newest first, only those with id < `before_id` when given (paging).
    async fn list_audit(
        &self,
        limit: u32,
        before_id: Option<i64>,
    ) -> Result<Vec<AuditEntry>, StorageError>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> AuditStore for Store<DB> {
    async fn append_audit(&self, entry: NewAuditEntry) -> Result<i64, StorageError> {
        let arguments = serde_json::to_string(&entry.arguments)?;
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO audit_log (time, user_name, command, arguments, outcome, ok) \
             VALUES ($1, $2, $3, $4, $5, $6) RETURNING id",
        )
        .bind(entry.time)
        .bind(entry.user)
        .bind(entry.command)
        .bind(arguments)
        .bind(entry.outcome)
        .bind(entry.ok)
        .fetch_one(&self.pool)
        .await?;
        Ok(id)
    }

    async fn list_audit(
        &self,
        limit: u32,
        before_id: Option<i64>,
    ) -> Result<Vec<AuditEntry>, StorageError> {
        // The CAST gives PostgreSQL the parameter's type where it stands alone.
        sqlx::query_as::<_, AuditRow>(
            "SELECT id, time, user_name, command, arguments, outcome, ok FROM audit_log \
             WHERE CAST($1 AS BIGINT) IS NULL OR id < $1 ORDER BY id DESC LIMIT $2",
        )
        .bind(before_id)
        .bind(i64::from(limit))
        .fetch_all(&self.pool)
        .await?
        .into_iter()
        .map(AuditRow::into_entry)
        .collect()
    }
}
