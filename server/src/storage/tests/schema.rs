//! The schema itself, on every backend: the constraints the code relies on, rows that do not
//! decode, the migrations applied, and records written before their newer fields.

use async_trait::async_trait;
use macro_rules_attribute::apply;
use sqlx::AssertSqlSafe;
use taratura_shared::api::Role;
use taratura_shared::coefficients::Coefficients;

use super::{at, calibration};
use crate::storage::store::{Dialect, Store, for_every_backend};
use crate::storage::{
    CalibrationRecord, DATABASE_FILE, NewSnapshot, SqliteStorage, Storage, StorageError,
};

on_every_backend!(
    the_schema_itself_refuses_what_the_code_relies_on,
    corrupt_rows_are_named,
    every_migration_is_applied_once,
);

/// The store with its tables in reach: how the suite looks at or breaks rows directly.
#[async_trait]
pub(crate) trait Tables: Storage {
    /// Runs `sql` as it stands (no parameters); the number of rows it changed.
    async fn run_sql(&self, sql: &str) -> Result<u64, sqlx::Error>;
    /// The versions of the migrations applied, in order.
    async fn migrations_applied(&self) -> Result<Vec<i64>, sqlx::Error>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> Tables for Store<DB> {
    async fn run_sql(&self, sql: &str) -> Result<u64, sqlx::Error> {
        let done = sqlx::raw_sql(AssertSqlSafe(sql.to_string()))
            .execute(self.pool())
            .await?;
        Ok(DB::rows_affected(&done))
    }

    async fn migrations_applied(&self) -> Result<Vec<i64>, sqlx::Error> {
        sqlx::query_scalar("SELECT version FROM _sqlx_migrations ORDER BY version")
            .fetch_all(self.pool())
            .await
    }
}

#[test]
fn a_record_from_before_its_optional_fields_reads_with_none() {
    let mut json = serde_json::to_value(calibration(22, 0)).expect("JSON");
    let fields = json.as_object_mut().expect("an object");
    for later in [
        "expected_dac",
        "pending",
        "observatory",
        "reference_instrument",
        "uuid",
    ] {
        assert!(fields.remove(later).is_some(), "{later} is written");
    }
    let old: CalibrationRecord = serde_json::from_value(json).expect("an older record");
    assert_eq!(
        (old.expected_dac, old.pending, old.observatory),
        (None, None, None)
    );
    assert_eq!((old.reference_instrument, old.uuid), (None, None));
    assert_eq!(old.operator, "anna");
}

/// The index or constraint that refused `err`: its name where the driver tells it
/// (PostgreSQL), else what SQLite's message names (`index 'x'` or `table.column`).
fn refused_by(err: &sqlx::Error) -> String {
    let Some(db) = err.as_database_error() else {
        return format!("not a database error: {err}");
    };
    if let Some(constraint) = db.constraint() {
        return constraint.to_string();
    }
    let message = db.message();
    let named = message
        .strip_prefix("UNIQUE constraint failed: ")
        .unwrap_or(message);
    named
        .strip_prefix("index '")
        .and_then(|n| n.strip_suffix('\''))
        .unwrap_or(named)
        .to_string()
}

/// `err` is a refusal by one of `names` (what PostgreSQL or SQLite calls the same index).
fn assert_refused_by(err: &sqlx::Error, names: &[&str]) {
    let by = refused_by(err);
    assert!(
        names.contains(&by.as_str()),
        "refused by {by}, not by one of {names:?}: {err}"
    );
}

async fn the_schema_itself_refuses_what_the_code_relies_on(storage: &dyn Tables) {
    storage
        .create_user("anna", Role::Operator, "anna-password")
        .await
        .expect("create");
    let err = storage
        .run_sql(
            "INSERT INTO users (name, role, password_hash, created_at) \
             VALUES ('ANNA', 'observer', 'x', '2024-01-01T00:00:00+00:00')",
        )
        .await
        .expect_err("the same name in another case");
    assert_refused_by(&err, &["users_name_lower"]);

    storage
        .run_sql(
            "INSERT INTO observatories (code, name, is_self) \
             VALUES ('LAQ', 'L''Aquila', TRUE), ('DUR', 'Duronia', FALSE)",
        )
        .await
        .expect("insert");
    let err = storage
        .run_sql("UPDATE observatories SET is_self = TRUE WHERE code = 'DUR'")
        .await
        .expect_err("a second own observatory");
    assert_refused_by(&err, &["observatories_one_self", "observatories.is_self"]);

    let id = storage
        .create_calibration(&calibration(22, 0))
        .await
        .expect("create");
    let err = storage
        .run_sql(&format!(
            "INSERT INTO calibrations (instrument_key, status, operator, started, record_json) \
             SELECT instrument_key, 'active', operator, started, record_json \
             FROM calibrations WHERE id = {id}"
        ))
        .await
        .expect_err("a second active session");
    assert_refused_by(
        &err,
        &["calibrations_one_active", "calibrations.instrument_key"],
    );
}

async fn corrupt_rows_are_named(storage: &dyn Tables) {
    let snapshot = storage
        .save_snapshot(NewSnapshot {
            instrument: "LVIV/120".into(),
            time: at(0),
            user: "anna".into(),
            reason: "before write_coefficients".into(),
            coefficients: Coefficients::seed_example(),
        })
        .await
        .expect("save");
    storage
        .run_sql(&format!(
            "UPDATE coefficient_snapshots SET coefficients_json = '{{\"k1x\": 1' \
             WHERE id = {snapshot}"
        ))
        .await
        .expect("corrupt it");
    let err = storage.get_snapshot(snapshot).await.expect_err("corrupt");
    assert!(
        matches!(&err, StorageError::Corrupt { table: "coefficient_snapshots", key, .. } if *key == snapshot.to_string()),
        "{err}"
    );
    assert!(
        err.to_string().starts_with(&format!(
            "corrupt coefficient_snapshots row {snapshot}: coefficients JSON: "
        )),
        "{err}"
    );

    let id = storage
        .create_calibration(&calibration(22, 0))
        .await
        .expect("create");
    storage
        .run_sql(&format!(
            "UPDATE calibrations SET record_json = '[]' WHERE id = {id}"
        ))
        .await
        .expect("corrupt it");
    for err in [
        storage.get_calibration(id).await.map(|_| ()),
        storage.list_calibrations(10).await.map(|_| ()),
        storage.calibrations_of(22).await.map(|_| ()),
    ]
    .into_iter()
    .map(|result| result.expect_err("corrupt"))
    {
        assert!(
            err.to_string()
                .starts_with(&format!("corrupt calibrations row {id}: record JSON: ")),
            "{err}"
        );
    }
}

async fn every_migration_is_applied_once(storage: &dyn Tables) {
    assert_eq!(
        storage.migrations_applied().await.expect("migrations"),
        [1, 2, 3, 4, 5]
    );
}
