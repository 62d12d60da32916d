//! The `observatories`, `instruments` and `coefficient_sets` tables.

use sqlx::PgPool;
use taratura_shared::api::{CoefficientSetView, InstrumentSummary, Observatory};
use taratura_shared::coefficients::write_def;

use crate::storage::rows::{InstrumentRow, ObservatoryRow, SetRow, parse_calibration};
use crate::storage::{
    CalibrationRecord, InstrumentQuery, InstrumentSighting, NewCoefficientSet, StorageError,
};

/// Makes `observatory` this server's own (and no other).
pub(super) async fn set_own_observatory(
    pool: &PgPool,
    observatory: &Observatory,
) -> Result<(), StorageError> {
    let mut tx = pool.begin().await?;
    // Writers one at a time (readers go on): two servers moving at once would otherwise each
    // clear the old row and both set their own, and the second would break the one-self index.
    sqlx::query("LOCK TABLE observatories IN EXCLUSIVE MODE")
        .execute(&mut *tx)
        .await?;
    sqlx::query("UPDATE observatories SET is_self = FALSE WHERE is_self")
        .execute(&mut *tx)
        .await?;
    upsert(&mut *tx, observatory).await?;
    sqlx::query("UPDATE observatories SET is_self = TRUE WHERE code = $1")
        .bind(&observatory.code)
        .execute(&mut *tx)
        .await?;
    tx.commit().await?;
    Ok(())
}

pub(super) async fn own_observatory(pool: &PgPool) -> Result<Option<Observatory>, StorageError> {
    let row: Option<ObservatoryRow> = sqlx::query_as(
        "SELECT code, name, latitude, longitude, elevation_m FROM observatories WHERE is_self",
    )
    .fetch_optional(pool)
    .await?;
    Ok(row.map(ObservatoryRow::into_observatory))
}

pub(super) async fn upsert_observatory(
    pool: &PgPool,
    observatory: &Observatory,
) -> Result<(), StorageError> {
    upsert(pool, observatory).await
}

async fn upsert<'e>(
    executor: impl sqlx::PgExecutor<'e>,
    observatory: &Observatory,
) -> Result<(), StorageError> {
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

pub(super) async fn list_observatories(pool: &PgPool) -> Result<Vec<Observatory>, StorageError> {
    // COLLATE "C": byte order, as SQLite sorts text, whatever the database's locale.
    let rows: Vec<ObservatoryRow> = sqlx::query_as(
        "SELECT code, name, latitude, longitude, elevation_m FROM observatories \
         ORDER BY code COLLATE \"C\"",
    )
    .fetch_all(pool)
    .await?;
    Ok(rows
        .into_iter()
        .map(ObservatoryRow::into_observatory)
        .collect())
}

pub(super) async fn instrument_seen(
    pool: &PgPool,
    seen: &InstrumentSighting,
) -> Result<(), StorageError> {
    // The station and place of the latest sighting win; a missing station or place does not
    // erase a known one.
    sqlx::query(
        "INSERT INTO instruments (model, serial_number, station, observatory, first_seen, last_seen) \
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
    .execute(pool)
    .await?;
    Ok(())
}

pub(super) async fn find_instruments(
    pool: &PgPool,
    query: &InstrumentQuery,
) -> Result<Vec<InstrumentSummary>, StorageError> {
    let rows: Vec<InstrumentRow> = sqlx::query_as(
        "SELECT model, serial_number, station, observatory, first_seen, last_seen \
         FROM instruments WHERE ($1::BIGINT IS NULL OR serial_number = $1) \
         AND ($2::BIGINT IS NULL OR station = $2) \
         AND ($3::TEXT IS NULL OR lower(observatory) = lower($3)) \
         ORDER BY model COLLATE \"C\", serial_number",
    )
    .bind(query.serial_number.map(i64::from))
    .bind(query.station.map(i64::from))
    .bind(&query.observatory)
    .fetch_all(pool)
    .await?;
    rows.into_iter().map(InstrumentRow::into_summary).collect()
}

/// Saves a set; `false` when a set with that id was already there (nothing changed).
pub(super) async fn save_set(pool: &PgPool, set: &NewCoefficientSet) -> Result<bool, StorageError> {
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
    .execute(pool)
    .await?;
    Ok(result.rows_affected() > 0)
}

pub(super) async fn sets_of(
    pool: &PgPool,
    model: &str,
    serial_number: u32,
) -> Result<Vec<CoefficientSetView>, StorageError> {
    let rows: Vec<SetRow> = sqlx::query_as(
        "SELECT uuid, time, kind, observatory, user_name, calibration_id, note, coefficients_json \
         FROM coefficient_sets WHERE model = $1 AND serial_number = $2 ORDER BY seq",
    )
    .bind(model)
    .bind(i64::from(serial_number))
    .fetch_all(pool)
    .await?;
    rows.into_iter().map(SetRow::into_view).collect()
}

pub(super) async fn calibrations_of(
    pool: &PgPool,
    serial_number: u32,
) -> Result<Vec<(i64, CalibrationRecord)>, StorageError> {
    let rows: Vec<(i64, String)> = sqlx::query_as(
        "SELECT id, record_json FROM calibrations WHERE serial_number = $1 ORDER BY id",
    )
    .bind(i64::from(serial_number))
    .fetch_all(pool)
    .await?;
    rows.into_iter()
        .map(|(id, json)| Ok((id, parse_calibration(id, &json)?)))
        .collect()
}
