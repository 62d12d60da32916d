//! An observatory's way to the shared archive: the `outbox` table, every coefficient set and
//! finished session waiting for the archive, in the order they happened, with the attempts
//! made and the last error.

use async_trait::async_trait;
use chrono::{DateTime, Utc};
use macro_rules_attribute::apply;

use super::{Dialect, Store, for_every_backend};
use crate::storage::{OutboxEntry, OutboxStatus, StorageError};

/// What waits to be pushed to the archive.
#[async_trait]
pub trait OutboxStore: Send + Sync {
    /// Puts an item in the outbox; `false` when one with its UUID is there already.
    async fn enqueue_outbox(
        &self,
        uuid: &str,
        payload: &str,
        time: DateTime<Utc>,
    ) -> Result<bool, StorageError>;
    /// The oldest undelivered item whose next attempt is due at `now`.
    async fn next_outbox(&self, now: DateTime<Utc>) -> Result<Option<OutboxEntry>, StorageError>;
    async fn outbox_delivered(&self, seq: i64, time: DateTime<Utc>) -> Result<(), StorageError>;
    /// Records a failed attempt and when to try again.
    async fn outbox_failed(
        &self,
        seq: i64,
        error: &str,
        next_attempt: DateTime<Utc>,
    ) -> Result<(), StorageError>;
    async fn outbox_status(&self) -> Result<OutboxStatus, StorageError>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> OutboxStore for Store<DB> {
    async fn enqueue_outbox(
        &self,
        uuid: &str,
        payload: &str,
        time: DateTime<Utc>,
    ) -> Result<bool, StorageError> {
        let result = sqlx::query(
            "INSERT INTO outbox (uuid, payload_json, created) VALUES ($1, $2, $3) \
             ON CONFLICT (uuid) DO NOTHING",
        )
        .bind(uuid)
        .bind(payload)
        .bind(time)
        .execute(&self.pool)
        .await?;
        Ok(DB::rows_affected(&result) > 0)
    }

    async fn next_outbox(&self, now: DateTime<Utc>) -> Result<Option<OutboxEntry>, StorageError> {
        let row: Option<(i64, String, String, i64)> = sqlx::query_as(
            "SELECT seq, uuid, payload_json, attempts FROM outbox \
             WHERE delivered IS NULL AND next_attempt <= $1 ORDER BY seq LIMIT 1",
        )
        .bind(now.timestamp_millis())
        .fetch_optional(&self.pool)
        .await?;
        Ok(row.map(|(seq, uuid, payload, attempts)| OutboxEntry {
            seq,
            uuid,
            payload,
            attempts: u32::try_from(attempts).unwrap_or(u32::MAX),
        }))
    }

    async fn outbox_delivered(&self, seq: i64, time: DateTime<Utc>) -> Result<(), StorageError> {
        sqlx::query("UPDATE outbox SET delivered = $1, last_error = NULL WHERE seq = $2")
            .bind(time)
            .bind(seq)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    async fn outbox_failed(
        &self,
        seq: i64,
        error: &str,
        next_attempt: DateTime<Utc>,
    ) -> Result<(), StorageError> {
        sqlx::query(
            "UPDATE outbox SET attempts = attempts + 1, last_error = $1, next_attempt = $2 \
             WHERE seq = $3",
        )
        .bind(error)
        .bind(next_attempt.timestamp_millis())
        .bind(seq)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    async fn outbox_status(&self) -> Result<OutboxStatus, StorageError> {
        let (pending, delivered): (i64, i64) = sqlx::query_as(
            "SELECT COUNT(*) FILTER (WHERE delivered IS NULL), \
             COUNT(*) FILTER (WHERE delivered IS NOT NULL) FROM outbox",
        )
        .fetch_one(&self.pool)
        .await?;
        // The oldest pending item holds up the rest (delivery is in order): its error and
        // retry.
        let oldest: Option<(Option<String>, i64, i64)> = sqlx::query_as(
            "SELECT last_error, attempts, next_attempt FROM outbox WHERE delivered IS NULL \
             ORDER BY seq LIMIT 1",
        )
        .fetch_optional(&self.pool)
        .await?;
        let (last_error, attempts, next_attempt) = match oldest {
            Some((error, attempts, next)) => (
                error,
                u64::try_from(attempts).unwrap_or(0),
                DateTime::<Utc>::from_timestamp_millis(next),
            ),
            None => (None, 0, None),
        };
        let last_delivery: Option<DateTime<Utc>> = sqlx::query_scalar(
            "SELECT delivered FROM outbox WHERE delivered IS NOT NULL ORDER BY seq DESC LIMIT 1",
        )
        .fetch_optional(&self.pool)
        .await?;
        Ok(OutboxStatus {
            pending: u64::try_from(pending).unwrap_or(0),
            delivered: u64::try_from(delivered).unwrap_or(0),
            last_error,
            attempts,
            next_attempt: next_attempt.filter(|_| attempts > 0),
            last_delivery,
        })
    }
}
