//! The shared archive's side: the `archive_tokens` table (one per observatory, only its SHA-256
//! kept, revocable) and the `archived_calibrations` table (the sessions observatories pushed,
//! whole, by UUID). The observatories' side, the way there, is [`super::outbox`].

use async_trait::async_trait;
use chrono::{DateTime, Utc};

use macro_rules_attribute::apply;

use super::{Dialect, Store, for_every_backend};
use crate::storage::error::is_unique_violation;
use crate::storage::{ArchiveToken, StorageError};

/// The archive's tokens and the sessions pushed to it.
#[async_trait]
pub trait ArchiveStore: Send + Sync {
    /// Issues an archive token for an observatory (only its SHA-256 is given and kept);
    /// refuses a name that has one ([`StorageError::TokenExists`]), revoked or not.
    async fn add_archive_token(
        &self,
        name: &str,
        token_sha256: &str,
        time: DateTime<Utc>,
    ) -> Result<(), StorageError>;
    /// Revokes a name's token; `false` when it had none in force.
    async fn revoke_archive_token(
        &self,
        name: &str,
        time: DateTime<Utc>,
    ) -> Result<bool, StorageError>;
    async fn list_archive_tokens(&self) -> Result<Vec<ArchiveToken>, StorageError>;
    /// The observatory a token in force belongs to.
    async fn archive_token_owner(&self, token_sha256: &str)
    -> Result<Option<String>, StorageError>;
    /// Keeps a session an observatory pushed (its export, whole); `false` when its UUID is
    /// already stored (a retried push).
    async fn save_archived_calibration(
        &self,
        uuid: &str,
        observatory: &str,
        serial_number: Option<u32>,
        export_json: &str,
        received: DateTime<Utc>,
    ) -> Result<bool, StorageError>;
    /// The pushed sessions of an instrument, as (observatory, export JSON), oldest first.
    async fn archived_calibrations_of(
        &self,
        serial_number: u32,
    ) -> Result<Vec<(String, String)>, StorageError>;
    /// One pushed session by its UUID, as (observatory, export JSON).
    async fn archived_calibration(
        &self,
        uuid: &str,
    ) -> Result<Option<(String, String)>, StorageError>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> ArchiveStore for Store<DB> {
    async fn add_archive_token(
        &self,
        name: &str,
        token_sha256: &str,
        time: DateTime<Utc>,
    ) -> Result<(), StorageError> {
        let inserted = sqlx::query(
            "INSERT INTO archive_tokens (name, token_sha256, created) VALUES ($1, $2, $3)",
        )
        .bind(name)
        .bind(token_sha256)
        .bind(time)
        .execute(&self.pool)
        .await;
        match inserted {
            Ok(_) => Ok(()),
            Err(err) if is_unique_violation(&err) => {
                Err(StorageError::TokenExists(name.to_string()))
            }
            Err(err) => Err(err.into()),
        }
    }

    async fn revoke_archive_token(
        &self,
        name: &str,
        time: DateTime<Utc>,
    ) -> Result<bool, StorageError> {
        let result = sqlx::query(
            "UPDATE archive_tokens SET revoked = $1 WHERE name = $2 AND revoked IS NULL",
        )
        .bind(time)
        .bind(name)
        .execute(&self.pool)
        .await?;
        Ok(DB::rows_affected(&result) > 0)
    }

    async fn list_archive_tokens(&self) -> Result<Vec<ArchiveToken>, StorageError> {
        let rows: Vec<(String, DateTime<Utc>, Option<DateTime<Utc>>)> =
            sqlx::query_as("SELECT name, created, revoked FROM archive_tokens ORDER BY name")
                .fetch_all(&self.pool)
                .await?;
        Ok(rows
            .into_iter()
            .map(|(name, created, revoked)| ArchiveToken {
                name,
                created,
                revoked,
            })
            .collect())
    }

    async fn archive_token_owner(
        &self,
        token_sha256: &str,
    ) -> Result<Option<String>, StorageError> {
        Ok(sqlx::query_scalar(
            "SELECT name FROM archive_tokens WHERE token_sha256 = $1 AND revoked IS NULL",
        )
        .bind(token_sha256)
        .fetch_optional(&self.pool)
        .await?)
    }

    async fn save_archived_calibration(
        &self,
        uuid: &str,
        observatory: &str,
        serial_number: Option<u32>,
        export_json: &str,
        received: DateTime<Utc>,
    ) -> Result<bool, StorageError> {
        let result = sqlx::query(
            "INSERT INTO archived_calibrations \
             (uuid, observatory, serial_number, received, export_json) \
             VALUES ($1, $2, $3, $4, $5) ON CONFLICT (uuid) DO NOTHING",
        )
        .bind(uuid)
        .bind(observatory)
        .bind(serial_number.map(i64::from))
        .bind(received)
        .bind(export_json)
        .execute(&self.pool)
        .await?;
        Ok(DB::rows_affected(&result) > 0)
    }

    async fn archived_calibrations_of(
        &self,
        serial_number: u32,
    ) -> Result<Vec<(String, String)>, StorageError> {
        Ok(sqlx::query_as(
            "SELECT observatory, export_json FROM archived_calibrations \
             WHERE serial_number = $1 ORDER BY received",
        )
        .bind(i64::from(serial_number))
        .fetch_all(&self.pool)
        .await?)
    }

    async fn archived_calibration(
        &self,
        uuid: &str,
    ) -> Result<Option<(String, String)>, StorageError> {
        Ok(sqlx::query_as(
            "SELECT observatory, export_json FROM archived_calibrations WHERE uuid = $1",
        )
        .bind(uuid)
        .fetch_optional(&self.pool)
        .await?)
    }
}
