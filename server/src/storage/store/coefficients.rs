//! Coefficients as kept: the `coefficient_snapshots` table (the set an instrument held before
//! each write, to restore it) and the `coefficient_sets` table (every set an instrument held,
//! by UUID, for its history).

use async_trait::async_trait;
use taratura_shared::api::CoefficientSetView;
use taratura_shared::coefficients::write_def;

use macro_rules_attribute::apply;

use super::{Dialect, Store, for_every_backend};
use crate::storage::rows::{SetRow, SnapshotRow};
use crate::storage::{CoefficientSnapshot, NewCoefficientSet, NewSnapshot, StorageError};

/// `SELECT` head of the snapshot queries (a macro, so `concat!` keeps the SQL `'static`).
macro_rules! select_snapshots {
    () => {
        "SELECT id, instrument, time, user_name, reason, coefficients_json, def_text \
         FROM coefficient_snapshots "
    };
}

/// Instruments' coefficients: the backups taken before writes, and the history of sets.
#[async_trait]
pub trait CoefficientStore: Send + Sync {
    /// Saves the coefficients of an instrument (JSON and `.def` text); returns the snapshot id.
    /// Non-finite coefficients are refused ([`StorageError::Coefficients`]).
    async fn save_snapshot(&self, snapshot: NewSnapshot) -> Result<i64, StorageError>;
    async fn get_snapshot(&self, id: i64) -> Result<Option<CoefficientSnapshot>, StorageError>;
    /// Removes a snapshot; `false` if there was none with that id. For the backup of a write
    /// that then wrote nothing (the instrument turned out to hold another set, or could not
    /// be stopped): kept, it would claim a set the instrument never held.
    async fn delete_snapshot(&self, id: i64) -> Result<bool, StorageError>;
    /// Up to `limit` snapshots of one instrument, newest first.
    async fn list_snapshots(
        &self,
        instrument: &str,
        limit: u32,
    ) -> Result<Vec<CoefficientSnapshot>, StorageError>;

    /// Saves a coefficient set; `false` when one with its id is already stored (nothing is
    /// changed: a retried push stores it once). Non-finite coefficients are refused.
    async fn save_coefficient_set(&self, set: &NewCoefficientSet) -> Result<bool, StorageError>;
    /// An instrument's coefficient sets in the order they were stored here, oldest first.
    async fn coefficient_sets(
        &self,
        model: &str,
        serial_number: u32,
    ) -> Result<Vec<CoefficientSetView>, StorageError>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> CoefficientStore for Store<DB> {
    async fn save_snapshot(&self, snapshot: NewSnapshot) -> Result<i64, StorageError> {
        // The .def writer refuses NaN/infinity, which JSON could not hold either.
        let def_text = write_def(&snapshot.coefficients)?;
        let coefficients_json = serde_json::to_string(&snapshot.coefficients)?;
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO coefficient_snapshots \
             (instrument, time, user_name, reason, coefficients_json, def_text) \
             VALUES ($1, $2, $3, $4, $5, $6) RETURNING id",
        )
        .bind(snapshot.instrument)
        .bind(snapshot.time)
        .bind(snapshot.user)
        .bind(snapshot.reason)
        .bind(coefficients_json)
        .bind(def_text)
        .fetch_one(&self.pool)
        .await?;
        Ok(id)
    }

    async fn get_snapshot(&self, id: i64) -> Result<Option<CoefficientSnapshot>, StorageError> {
        sqlx::query_as::<_, SnapshotRow>(concat!(select_snapshots!(), "WHERE id = $1"))
            .bind(id)
            .fetch_optional(&self.pool)
            .await?
            .map(SnapshotRow::into_snapshot)
            .transpose()
    }

    async fn delete_snapshot(&self, id: i64) -> Result<bool, StorageError> {
        let result = sqlx::query("DELETE FROM coefficient_snapshots WHERE id = $1")
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(DB::rows_affected(&result) > 0)
    }

    async fn list_snapshots(
        &self,
        instrument: &str,
        limit: u32,
    ) -> Result<Vec<CoefficientSnapshot>, StorageError> {
        sqlx::query_as::<_, SnapshotRow>(concat!(
            select_snapshots!(),
            "WHERE instrument = $1 ORDER BY id DESC LIMIT $2"
        ))
        .bind(instrument)
        .bind(i64::from(limit))
        .fetch_all(&self.pool)
        .await?
        .into_iter()
        .map(SnapshotRow::into_snapshot)
        .collect()
    }

    async fn save_coefficient_set(&self, set: &NewCoefficientSet) -> Result<bool, StorageError> {
        // The .def writer refuses NaN/infinity, which JSON could not hold either.
        let def_text = write_def(&set.coefficients)?;
        let coefficients_json = serde_json::to_string(&set.coefficients)?;
        let result = sqlx::query(
            "INSERT INTO coefficient_sets (uuid, model, serial_number, time, kind, observatory, \
             user_name, calibration_id, note, coefficients_json, def_text) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11) ON CONFLICT (uuid) DO NOTHING",
        )
        .bind(&set.id)
        .bind(&set.model)
        .bind(i64::from(set.serial_number))
        .bind(set.time)
        .bind(set.kind.as_str())
        .bind(&set.observatory)
        .bind(&set.user)
        .bind(set.session)
        .bind(&set.note)
        .bind(coefficients_json)
        .bind(def_text)
        .execute(&self.pool)
        .await?;
        Ok(DB::rows_affected(&result) > 0)
    }

    async fn coefficient_sets(
        &self,
        model: &str,
        serial_number: u32,
    ) -> Result<Vec<CoefficientSetView>, StorageError> {
        let rows: Vec<SetRow> = sqlx::query_as(
            "SELECT uuid, time, kind, observatory, user_name, calibration_id, note, \
             coefficients_json FROM coefficient_sets \
             WHERE model = $1 AND serial_number = $2 ORDER BY seq",
        )
        .bind(model)
        .bind(i64::from(serial_number))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(SetRow::into_view).collect()
    }
}
