//! Where instruments have been: the `observatories` table (this server's own among them) and
//! the `instruments` table (each instrument seen, first and last, with its latest station and
//! observatory).

use async_trait::async_trait;
use sqlx::{Database, Executor, IntoArguments};
use taratura_shared::api::{InstrumentSummary, Observatory};

use macro_rules_attribute::apply;

use super::{Dialect, Store, Stored, for_every_backend};
use crate::storage::rows::{InstrumentRow, ObservatoryRow};
use crate::storage::{InstrumentQuery, InstrumentSighting, StorageError};

/// The observatories and the instruments seen at them.
#[async_trait]
pub trait HistoryStore: Send + Sync {
    /// Makes `observatory` (added or updated) the one this server is at.
    async fn set_own_observatory(&self, observatory: &Observatory) -> Result<(), StorageError>;
    /// The observatory this server is at, once given.
    async fn own_observatory(&self) -> Result<Option<Observatory>, StorageError>;
    /// Adds or updates an observatory (by its IAGA code).
    async fn upsert_observatory(&self, observatory: &Observatory) -> Result<(), StorageError>;
    /// All observatories known here, by code.
    async fn list_observatories(&self) -> Result<Vec<Observatory>, StorageError>;
    /// Records that an instrument was seen: first seen the first time, last seen every time;
    /// the station and observatory of the latest sighting that names them.
    async fn instrument_seen(&self, seen: &InstrumentSighting) -> Result<(), StorageError>;
    /// The instruments matching every condition given, by model and serial number.
    async fn find_instruments(
        &self,
        query: &InstrumentQuery,
    ) -> Result<Vec<InstrumentSummary>, StorageError>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> HistoryStore for Store<DB> {
    async fn set_own_observatory(&self, observatory: &Observatory) -> Result<(), StorageError> {
        // Writers one at a time: two servers moving at once would otherwise each clear the
        // old row and both set their own, and the second would break the one-self index.
        let mut transaction = DB::begin_alone_on(&self.pool, "observatories").await?;
        sqlx::query("UPDATE observatories SET is_self = FALSE WHERE is_self")
            .execute(&mut *transaction)
            .await?;
        upsert(&mut *transaction, observatory).await?;
        sqlx::query("UPDATE observatories SET is_self = TRUE WHERE code = $1")
            .bind(&observatory.code)
            .execute(&mut *transaction)
            .await?;
        transaction.commit().await?;
        Ok(())
    }

    async fn own_observatory(&self) -> Result<Option<Observatory>, StorageError> {
        let row: Option<ObservatoryRow> = sqlx::query_as(
            "SELECT code, name, latitude, longitude, elevation_m FROM observatories \
             WHERE is_self",
        )
        .fetch_optional(&self.pool)
        .await?;
        Ok(row.map(ObservatoryRow::into_observatory))
    }

    async fn upsert_observatory(&self, observatory: &Observatory) -> Result<(), StorageError> {
        upsert(&self.pool, observatory).await
    }

    async fn list_observatories(&self) -> Result<Vec<Observatory>, StorageError> {
        let rows: Vec<ObservatoryRow> = sqlx::query_as(
            "SELECT code, name, latitude, longitude, elevation_m FROM observatories \
             ORDER BY code",
        )
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .into_iter()
            .map(ObservatoryRow::into_observatory)
            .collect())
    }

    async fn instrument_seen(&self, seen: &InstrumentSighting) -> Result<(), StorageError> {
        // The station and place of the latest sighting win; a missing station or place does
        // not erase a known one.
        sqlx::query(
            "INSERT INTO instruments \
             (model, serial_number, station, observatory, first_seen, last_seen) \
             VALUES ($1, $2, $3, $4, $5, $5) ON CONFLICT (model, serial_number) DO UPDATE SET \
             station = COALESCE(excluded.station, instruments.station), \
             observatory = COALESCE(excluded.observatory, instruments.observatory), \
             last_seen = excluded.last_seen",
        )
        .bind(&seen.model)
        .bind(i64::from(seen.serial_number))
        .bind(seen.station.map(i64::from))
        .bind(&seen.observatory)
        .bind(seen.time)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    async fn find_instruments(
        &self,
        query: &InstrumentQuery,
    ) -> Result<Vec<InstrumentSummary>, StorageError> {
        // The CASTs give PostgreSQL the parameters' types where they stand alone.
        let rows: Vec<InstrumentRow> = sqlx::query_as(
            "SELECT model, serial_number, station, observatory, first_seen, last_seen \
             FROM instruments WHERE (CAST($1 AS BIGINT) IS NULL OR serial_number = $1) \
             AND (CAST($2 AS BIGINT) IS NULL OR station = $2) \
             AND (CAST($3 AS TEXT) IS NULL OR lower(observatory) = lower($3)) \
             ORDER BY model, serial_number",
        )
        .bind(query.serial_number.map(i64::from))
        .bind(query.station.map(i64::from))
        .bind(&query.observatory)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(InstrumentRow::into_summary).collect()
    }
}

/// Adds an observatory or updates it by its code, on the pool or in a transaction.
async fn upsert<'e, DB, E>(executor: E, observatory: &Observatory) -> Result<(), StorageError>
where
    DB: Database,
    E: Executor<'e, Database = DB>,
    DB::Arguments: IntoArguments<DB>,
    String: Stored<DB>,
    Option<f64>: Stored<DB>,
{
    sqlx::query(
        "INSERT INTO observatories (code, name, latitude, longitude, elevation_m) \
         VALUES ($1, $2, $3, $4, $5) ON CONFLICT (code) DO UPDATE SET name = excluded.name, \
         latitude = excluded.latitude, longitude = excluded.longitude, \
         elevation_m = excluded.elevation_m",
    )
    .bind(&observatory.code)
    .bind(&observatory.name)
    .bind(observatory.latitude)
    .bind(observatory.longitude)
    .bind(observatory.elevation_m)
    .execute(executor)
    .await?;
    Ok(())
}
