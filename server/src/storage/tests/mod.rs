//! One suite of behaviour, run on every backend: SQLite in memory, an SQLite file, and a fresh
//! PostgreSQL database ([`pg_cluster`]). The same store serves all three: a test that passes on
//! one and fails on another has found a difference the one schema was meant to remove.

use chrono::{DateTime, TimeDelta, TimeZone, Utc};
use serde_json::json;
use taratura_shared::api::{Role, UserInfo};
use taratura_shared::coefficients::{Coefficients, write_def};

use super::{
    AuditStore, CoefficientStore, DATABASE_FILE, NewAuditEntry, NewSnapshot, SqliteStorage,
    Storage, StorageError, UserStore,
};

const HOUR: TimeDelta = TimeDelta::hours(1);

/// Runs `$suite(&storage)` (a `&dyn Storage` or `&dyn Tables`) once in memory, once on a file
/// in a fresh temp folder and once on a fresh PostgreSQL database ([`pg_cluster`]).
macro_rules! on_every_backend {
    ($($suite:ident),* $(,)?) => {$(
        mod $suite {
            #[tokio::test]
            async fn in_memory() {
                let storage = super::SqliteStorage::in_memory().await.expect("in-memory database");
                super::$suite(&storage).await;
            }

            #[tokio::test]
            async fn on_file() {
                let dir = tempfile::tempdir().expect("temp dir");
                let path = dir.path().join(super::DATABASE_FILE);
                let storage = super::SqliteStorage::open(&path).await.expect("database file");
                super::$suite(&storage).await;
                storage.close().await;
            }

            #[tokio::test]
            async fn on_postgres() {
                let Some(database) = crate::storage::tests::pg_cluster::TestDatabase::create().await
                else {
                    return;
                };
                super::$suite(database.storage()).await;
            }
        }
    )*};
}

on_every_backend!(
    users_are_created_listed_and_counted,
    user_names_are_checked_and_unique_regardless_of_case,
    passwords_verify_and_can_be_changed,
    sessions_identify_their_user_until_deleted_or_expired,
    changing_a_password_ends_the_users_sessions,
    audit_entries_list_newest_first_with_paging,
    snapshots_keep_exact_coefficients_and_def_text,
    calibrations_keep_their_record_and_history_and_one_active_per_instrument,
    concurrent_entries_of_one_session_are_all_kept,
);

mod archive;
mod history;
pub(crate) mod pg_cluster;
mod previous_release;
mod schema;

pub(crate) use schema::Tables;

pub(super) fn at(seconds: i64) -> DateTime<Utc> {
    Utc.timestamp_opt(1_700_000_000 + seconds, 123_000_000)
        .single()
        .expect("valid time")
}

async fn users_are_created_listed_and_counted(storage: &dyn Storage) {
    assert_eq!(storage.count_users().await.expect("count"), 0);
    assert!(storage.list_users().await.expect("list").is_empty());
    let before = Utc::now();
    let zoe = storage
        .create_user("zoe", Role::Observer, "zoe-password")
        .await
        .expect("create zoe");
    let anna = storage
        .create_user("anna", Role::Operator, "anna-password")
        .await
        .expect("create anna");
    assert_eq!((zoe.name.as_str(), zoe.role), ("zoe", Role::Observer));
    assert!(anna.created_at >= before && anna.created_at <= Utc::now());
    assert_eq!(storage.count_users().await.expect("count"), 2);

    let listed = storage.list_users().await.expect("list");
    assert_eq!(listed, vec![anna.clone(), zoe.clone()], "sorted by name");
    assert_eq!(storage.get_user("anna").await.expect("get"), Some(anna));
    assert_eq!(
        storage.get_user("ZOE").await.expect("get").map(|u| u.name),
        Some("zoe".to_string())
    );
    assert_eq!(storage.get_user("bruno").await.expect("get"), None);
}

async fn user_names_are_checked_and_unique_regardless_of_case(storage: &dyn Storage) {
    storage
        .create_user("anna", Role::Operator, "anna-password")
        .await
        .expect("create");
    let err = storage
        .create_user("anna", Role::Observer, "other-password")
        .await
        .expect_err("duplicate");
    assert_eq!(err.to_string(), "user 'anna' already exists");
    let err = storage
        .create_user("Anna", Role::Observer, "other-password")
        .await
        .expect_err("duplicate in another case");
    assert!(
        matches!(err, StorageError::UserExists(ref name) if name == "Anna"),
        "{err}"
    );

    let err = storage
        .create_user("anna rossi", Role::Observer, "long-enough")
        .await
        .expect_err("space in name");
    assert!(err.to_string().contains("\"anna rossi\""), "{err}");
    let err = storage
        .create_user("bruno", Role::Observer, "short")
        .await
        .expect_err("short password");
    assert_eq!(
        err.to_string(),
        "password too short: it needs at least 8 characters"
    );
    assert_eq!(storage.count_users().await.expect("count"), 1);
}

async fn passwords_verify_and_can_be_changed(storage: &dyn Storage) {
    storage
        .create_user("anna", Role::Operator, "first-password")
        .await
        .expect("create");
    let anna = UserInfo {
        name: "anna".into(),
        role: Role::Operator,
    };
    let verify = |name: &'static str, password: &'static str| async move {
        storage
            .verify_password(name, password)
            .await
            .expect("verify")
    };
    assert_eq!(verify("anna", "first-password").await, Some(anna.clone()));
    assert_eq!(verify("ANNA", "first-password").await, Some(anna.clone()));
    assert_eq!(verify("anna", "First-password").await, None);
    assert_eq!(verify("bruno", "first-password").await, None);

    storage
        .set_password("anna", "second-password")
        .await
        .expect("set password");
    assert_eq!(verify("anna", "first-password").await, None);
    assert_eq!(verify("anna", "second-password").await, Some(anna));

    let err = storage
        .set_password("bruno", "whatever-password")
        .await
        .expect_err("unknown user");
    assert_eq!(err.to_string(), "no user 'bruno'");
    let err = storage
        .set_password("anna", "short")
        .await
        .expect_err("short password");
    assert!(
        matches!(err, StorageError::PasswordTooShort { min: 8 }),
        "{err}"
    );
}

async fn sessions_identify_their_user_until_deleted_or_expired(storage: &dyn Storage) {
    storage
        .create_user("anna", Role::Operator, "anna-password")
        .await
        .expect("create");
    storage
        .create_user("zoe", Role::Observer, "zoe-password")
        .await
        .expect("create");
    // Logging in as `ANNA` makes a session of `anna`.
    let anna_token = storage.create_session("ANNA", HOUR).await.expect("session");
    let zoe_token = storage.create_session("zoe", HOUR).await.expect("session");
    assert_ne!(anna_token, zoe_token);
    let user =
        |token: String| async move { storage.user_for_session(&token).await.expect("lookup") };
    assert_eq!(
        user(anna_token.clone()).await,
        Some(UserInfo {
            name: "anna".into(),
            role: Role::Operator
        })
    );
    assert_eq!(
        user(zoe_token.clone()).await.map(|u| u.role),
        Some(Role::Observer)
    );
    assert_eq!(user("f".repeat(64)).await, None, "unknown token");
    assert_eq!(user("not a token".into()).await, None);
    let has = |name: &'static str| async move {
        storage.operator_has_session(name).await.expect("lookup")
    };
    assert!(has("anna").await);
    assert!(!has("zoe").await, "an observer's session does not count");
    assert!(!has("bruno").await, "no such user");

    assert!(storage.delete_session(&anna_token).await.expect("delete"));
    assert!(!has("anna").await, "her only session ended");
    assert!(
        !storage
            .delete_session(&anna_token)
            .await
            .expect("delete again")
    );
    assert_eq!(user(anna_token).await, None);
    assert!(user(zoe_token).await.is_some(), "other sessions live on");

    let expired = storage
        .create_session("anna", TimeDelta::seconds(-1))
        .await
        .expect("session");
    assert_eq!(user(expired).await, None);
    assert!(!has("anna").await, "an expired session does not count");

    let err = storage
        .create_session("bruno", HOUR)
        .await
        .expect_err("unknown user");
    assert_eq!(err.to_string(), "no user 'bruno'");
}

async fn changing_a_password_ends_the_users_sessions(storage: &dyn Storage) {
    for name in ["anna", "zoe"] {
        storage
            .create_user(name, Role::Operator, "some-password")
            .await
            .expect("create");
    }
    let anna = storage.create_session("anna", HOUR).await.expect("session");
    let zoe = storage.create_session("zoe", HOUR).await.expect("session");
    storage
        .set_password("Anna", "new-password")
        .await
        .expect("set password");
    assert_eq!(storage.user_for_session(&anna).await.expect("lookup"), None);
    assert!(
        storage
            .user_for_session(&zoe)
            .await
            .expect("lookup")
            .is_some()
    );
}

fn audit(seconds: i64, user: &str, command: &str, ok: bool) -> NewAuditEntry {
    NewAuditEntry {
        time: at(seconds),
        user: user.into(),
        command: command.into(),
        arguments: json!({ "axis": "z", "code": -1234, "nested": [1.5, null] }),
        outcome: if ok {
            "ok".into()
        } else {
            "timeout after 3 attempts".into()
        },
        ok,
    }
}

async fn audit_entries_list_newest_first_with_paging(storage: &dyn Storage) {
    assert!(storage.list_audit(10, None).await.expect("list").is_empty());
    let mut ids = Vec::new();
    for (i, command) in ["set_dac", "start_acquisition", "null", "set_time"]
        .into_iter()
        .enumerate()
    {
        let entry = audit(i as i64 * 60, "anna", command, i != 2);
        ids.push(storage.append_audit(entry).await.expect("append"));
    }
    assert!(ids.windows(2).all(|pair| pair[0] < pair[1]), "{ids:?}");

    let all = storage.list_audit(10, None).await.expect("list");
    let commands: Vec<&str> = all.iter().map(|e| e.command.as_str()).collect();
    assert_eq!(
        commands,
        ["set_time", "null", "start_acquisition", "set_dac"]
    );
    let null = &all[1];
    assert_eq!(null.id, ids[2]);
    assert_eq!(null.time, at(120));
    assert_eq!(null.user, "anna");
    assert!(!null.ok);
    assert_eq!(null.outcome, "timeout after 3 attempts");
    assert_eq!(null.arguments["code"], -1234);
    assert_eq!(null.arguments["nested"], json!([1.5, null]));

    let newest_two = storage.list_audit(2, None).await.expect("list");
    assert_eq!(newest_two, all[..2].to_vec());
    let older = storage
        .list_audit(2, Some(newest_two[1].id))
        .await
        .expect("page");
    assert_eq!(older, all[2..].to_vec());
    assert!(
        storage
            .list_audit(2, Some(ids[0]))
            .await
            .expect("page")
            .is_empty()
    );
    assert!(storage.list_audit(0, None).await.expect("list").is_empty());
}

fn snapshot(instrument: &str, seconds: i64, coefficients: Coefficients) -> NewSnapshot {
    NewSnapshot {
        instrument: instrument.into(),
        time: at(seconds),
        user: "anna".into(),
        reason: "before write_coefficients".into(),
        coefficients,
    }
}

async fn snapshots_keep_exact_coefficients_and_def_text(storage: &dyn Storage) {
    let seed = Coefficients::seed_example();
    let mut changed = seed;
    // A value with no short decimal form: must come back bit for bit.
    changed.k1z = -2.149_644_613_265_990_3 + f64::EPSILON * 4.0;
    let first = storage
        .save_snapshot(snapshot("LVIV/120", 0, seed))
        .await
        .expect("save");
    let other = storage
        .save_snapshot(snapshot("DUR/099", 30, Coefficients::zero()))
        .await
        .expect("save");
    let second = storage
        .save_snapshot(snapshot("LVIV/120", 60, changed))
        .await
        .expect("save");

    let stored = storage
        .get_snapshot(second)
        .await
        .expect("get")
        .expect("present");
    assert_eq!(stored.id, second);
    assert_eq!(stored.instrument, "LVIV/120");
    assert_eq!(stored.time, at(60));
    assert_eq!(stored.user, "anna");
    assert_eq!(stored.reason, "before write_coefficients");
    assert_eq!(stored.coefficients.k1z.to_bits(), changed.k1z.to_bits());
    assert_eq!(stored.coefficients, changed);
    assert_eq!(stored.def_text, write_def(&changed).expect("def"));

    let lviv = storage.list_snapshots("LVIV/120", 10).await.expect("list");
    assert_eq!(
        lviv.iter().map(|s| s.id).collect::<Vec<_>>(),
        [second, first]
    );
    assert_eq!(lviv[1].coefficients, seed);
    let newest = storage.list_snapshots("LVIV/120", 1).await.expect("list");
    assert_eq!(newest.len(), 1);
    assert_eq!(newest[0].id, second);
    let dur = storage.list_snapshots("DUR/099", 10).await.expect("list");
    assert_eq!(dur.len(), 1);
    assert_eq!(dur[0].id, other);
    assert!(
        storage
            .list_snapshots("NONE/1", 10)
            .await
            .expect("list")
            .is_empty()
    );
    assert!(
        storage
            .get_snapshot(second + 100)
            .await
            .expect("get")
            .is_none()
    );

    // An unused backup goes; the others stay.
    assert!(storage.delete_snapshot(first).await.expect("delete"));
    assert!(!storage.delete_snapshot(first).await.expect("delete again"));
    assert!(storage.get_snapshot(first).await.expect("get").is_none());
    assert!(storage.get_snapshot(second).await.expect("get").is_some());

    let mut broken = seed;
    broken.k2x = f64::NAN;
    let err = storage
        .save_snapshot(snapshot("LVIV/120", 90, broken))
        .await
        .expect_err("NaN refused");
    assert!(matches!(err, StorageError::Coefficients(_)), "{err}");
    assert!(err.to_string().contains("K2x"), "{err}");
    assert_eq!(
        storage
            .list_snapshots("LVIV/120", 10)
            .await
            .expect("list")
            .len(),
        1
    );
}

#[test]
fn each_sqlite_migration_has_a_postgresql_twin_and_no_more() {
    // The SQLite migrator reads only the files of migrations/ (not its postgres/ folder): the
    // versions that the databases in the field have applied.
    let names = |migrator: sqlx::migrate::Migrator| -> Vec<(i64, String)> {
        migrator
            .iter()
            .map(|m| (m.version, m.description.to_string()))
            .collect()
    };
    let sqlite = names(sqlx::migrate!("./migrations"));
    assert_eq!(
        sqlite,
        [
            (1, "access".to_string()),
            (2, "calibrations".to_string()),
            (3, "history".to_string()),
            (4, "archive".to_string()),
            (5, "one schema".to_string()),
        ]
    );
    assert_eq!(names(sqlx::migrate!("./migrations/postgres")), sqlite);
}

#[tokio::test]
async fn a_database_file_keeps_everything_across_reopening() {
    let dir = tempfile::tempdir().expect("temp dir");
    // Parent folders are created.
    let path = dir.path().join("data").join("site").join(DATABASE_FILE);
    let storage = SqliteStorage::open(&path).await.expect("open");
    storage
        .create_user("anna", Role::Operator, "anna-password")
        .await
        .expect("create");
    let token = storage.create_session("anna", HOUR).await.expect("session");
    let audit_id = storage
        .append_audit(audit(0, "anna", "set_dac", true))
        .await
        .expect("append");
    let snapshot_id = storage
        .save_snapshot(snapshot("LVIV/120", 0, Coefficients::seed_example()))
        .await
        .expect("save");
    assert!(
        path.with_file_name(format!("{DATABASE_FILE}-wal")).exists(),
        "the database is in WAL mode"
    );
    storage.close().await;
    drop(storage);

    let reopened = SqliteStorage::open_existing(&path).await.expect("reopen");
    assert!(
        reopened
            .verify_password("anna", "anna-password")
            .await
            .expect("verify")
            .is_some()
    );
    assert_eq!(
        reopened
            .user_for_session(&token)
            .await
            .expect("lookup")
            .map(|u| u.name),
        Some("anna".to_string())
    );
    let entries = reopened.list_audit(10, None).await.expect("list");
    assert_eq!(entries.len(), 1);
    assert_eq!(entries[0].id, audit_id);
    let snapshot = reopened
        .get_snapshot(snapshot_id)
        .await
        .expect("get")
        .expect("present");
    assert_eq!(snapshot.coefficients, Coefficients::seed_example());
    reopened.close().await;
}

#[tokio::test]
async fn open_existing_refuses_a_missing_database() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("nowhere").join(DATABASE_FILE);
    let err = SqliteStorage::open_existing(&path)
        .await
        .expect_err("missing");
    assert_eq!(
        err.to_string(),
        format!("no database at {} (is --data-dir right?)", path.display())
    );
    assert!(!path.parent().expect("parent").exists(), "nothing created");
}

#[tokio::test]
async fn open_names_a_folder_it_cannot_create() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("plain-file");
    std::fs::write(&file, "not a folder").expect("write");
    let err = SqliteStorage::open(file.join(DATABASE_FILE))
        .await
        .expect_err("parent is a file");
    assert!(matches!(err, StorageError::CreateDir { .. }), "{err}");
    assert!(err.to_string().contains("plain-file"), "{err}");
}

pub(crate) fn calibration(serial: u8, seconds: i64) -> super::CalibrationRecord {
    use taratura_shared::api::{CalibrationStatus, InstrumentIdentity};
    use taratura_shared::procedure::{PerAxis, Procedure, ProcedureConfig};
    let before = Coefficients::seed_example();
    let config = ProcedureConfig::new(
        PerAxis::from_fn(|axis| before.k1(axis)),
        PerAxis::from_fn(|axis| before.k2(axis)),
    );
    super::CalibrationRecord {
        status: CalibrationStatus::Active,
        instrument: InstrumentIdentity {
            model: "LEMI-025".into(),
            serial_number: Some(serial),
            station: Some(3),
            port: "/dev/ttyUSB0".into(),
        },
        operator: "anna".into(),
        started: at(seconds),
        finished: None,
        note: Some("first".into()),
        procedure: Procedure::new(config).expect("valid configuration"),
        coefficients_before: before,
        coefficients_now: before,
        dac_at_start: [1, -2, 3],
        restore_dac: true,
        expected_dac: None,
        pending: None,
        observatory: Some("LAQ".into()),
        uuid: Some("5e55e55e-0000-4000-8000-000000000001".into()),
        reference_instrument: Some("GEM GSM-90 Overhauser (serial)".into()),
    }
}

async fn calibrations_keep_their_record_and_history_and_one_active_per_instrument(
    storage: &dyn Storage,
) {
    use taratura_shared::api::{CalibrationEventView, CalibrationStatus};
    use taratura_shared::procedure::Event;

    let record = calibration(22, 0);
    let id = storage.create_calibration(&record).await.expect("create");
    // A second active session for the same instrument is refused, naming the first…
    match storage.create_calibration(&calibration(22, 10)).await {
        Err(StorageError::ActiveCalibration {
            id: active,
            instrument,
        }) => {
            assert_eq!(active, id);
            assert!(instrument.contains("#22"), "{instrument}");
        }
        other => panic!("expected ActiveCalibration, got {other:?}"),
    }
    // …another instrument is not.
    let other = storage
        .create_calibration(&calibration(23, 20))
        .await
        .expect("another instrument");

    let mut next = record.clone();
    next.procedure
        .apply(Event::Abort {
            time: at(30),
            reason: "test".into(),
        })
        .expect("abort");
    next.status = CalibrationStatus::Aborted;
    next.finished = Some(at(30));
    let entry = CalibrationEventView {
        time: at(30),
        user: "anna".into(),
        event: Some(Event::Abort {
            time: at(30),
            reason: "test".into(),
        }),
        outcome: None,
        note: Some("why".into()),
    };
    storage
        .append_calibration_entry(id, &entry, &next)
        .await
        .expect("append");
    let stored = storage
        .get_calibration(id)
        .await
        .expect("get")
        .expect("there");
    assert_eq!(
        stored.record, next,
        "the record is rewritten with the entry"
    );
    assert_eq!(stored.entries, vec![entry.clone()]);
    // Finished, it no longer blocks a new session on its instrument.
    let third = storage
        .create_calibration(&calibration(22, 40))
        .await
        .expect("after the first ended");
    let active: Vec<i64> = storage
        .active_calibrations()
        .await
        .expect("active")
        .iter()
        .map(|s| s.id)
        .collect();
    assert_eq!(active, vec![other, third]);
    let listed: Vec<i64> = storage
        .list_calibrations(10)
        .await
        .expect("list")
        .iter()
        .map(|(id, _)| *id)
        .collect();
    assert_eq!(listed, vec![third, other, id], "newest first");
    // An entry for a session that does not exist changes nothing.
    assert!(matches!(
        storage.append_calibration_entry(999, &entry, &next).await,
        Err(StorageError::UnknownCalibration(999))
    ));
    assert!(storage.get_calibration(999).await.expect("get").is_none());
    // A pending action is kept with the record (what a restart starts again).
    let mut pending = calibration(23, 20);
    pending.pending = Some(super::PendingAction {
        action: taratura_shared::api::CalibrationAction::Record {},
        user: "anna".into(),
        started: at(50),
    });
    storage
        .update_calibration(other, &pending)
        .await
        .expect("update");
    let back = storage
        .get_calibration(other)
        .await
        .expect("get")
        .expect("there");
    assert_eq!(back.record.pending, pending.pending);
}

async fn concurrent_entries_of_one_session_are_all_kept(storage: &dyn Storage) {
    use taratura_shared::api::CalibrationEventView;
    let record = calibration(22, 0);
    let id = storage.create_calibration(&record).await.expect("create");
    let entries: Vec<CalibrationEventView> = (0..8)
        .map(|i| CalibrationEventView {
            time: at(i),
            user: "anna".into(),
            event: None,
            outcome: None,
            note: Some(format!("note {i}")),
        })
        .collect();
    let appends = entries
        .iter()
        .map(|entry| storage.append_calibration_entry(id, entry, &record));
    for result in futures::future::join_all(appends).await {
        result.expect("append");
    }
    let stored = storage
        .get_calibration(id)
        .await
        .expect("get")
        .expect("there");
    let mut notes: Vec<String> = stored.entries.into_iter().filter_map(|e| e.note).collect();
    notes.sort();
    assert_eq!(notes.len(), 8, "{notes:?}");
    notes.dedup();
    assert_eq!(notes.len(), 8, "each entry once");
}
