//! Databases written by the previous release (`tests/fixtures/db/`, schema 0001–0004: an SQLite
//! file and a pg_dump) open with this code: the migrations run in place, no row changes, and
//! every row reads back through the store equal to what that release stored — read here with
//! plain SQL before migrating, so the store is checked against the rows, not against itself.

use std::path::PathBuf;

use async_trait::async_trait;
use chrono::{DateTime, Utc};
use sqlx::postgres::PgPoolOptions;
use sqlx::sqlite::SqliteConnectOptions;
use sqlx::{AssertSqlSafe, Connection, SqlitePool};
use taratura_shared::api::{InstrumentSummary, Observatory, UserInfo};

use super::Tables;
use macro_rules_attribute::apply;

use crate::storage::store::{Dialect, Store, for_every_backend};
use crate::storage::{InstrumentQuery, PostgresStorage, SqliteStorage, Storage};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures/db")
        .join(name)
}

/// The login tokens still in force in the fixture of `database` ("sqlite" or "postgres"), as
/// (user, role, token).
fn tokens(database: &str) -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(fixture("previous-release-sessions.json"))
        .expect("previous-release-sessions.json");
    let all: Vec<serde_json::Value> = serde_json::from_str(&text).expect("sessions JSON");
    all.iter()
        .filter(|s| s["database"] == database)
        .map(|s| {
            let field = |key: &str| s[key].as_str().expect("a string").to_string();
            (field("user"), field("role"), field("token"))
        })
        .collect()
}

type AuditRow = (i64, DateTime<Utc>, String, String, String, String, bool);
type SnapshotRow = (i64, String, DateTime<Utc>, String, String, String, String);
type ObservatoryRow = (String, String, Option<f64>, Option<f64>, Option<f64>, bool);
type InstrumentRow = (
    String,
    i64,
    Option<i64>,
    Option<String>,
    DateTime<Utc>,
    DateTime<Utc>,
);
type SetRow = (
    String,
    String,
    i64,
    DateTime<Utc>,
    String,
    Option<String>,
    String,
    Option<i64>,
    Option<String>,
    String,
);
type TokenRow = (String, String, DateTime<Utc>, Option<DateTime<Utc>>);
type ArchivedRow = (String, String, Option<i64>, DateTime<Utc>, String);
type OutboxRow = (
    i64,
    String,
    String,
    i64,
    i64,
    Option<String>,
    Option<DateTime<Utc>>,
);

/// Every row of every table but `sessions` (whose columns the migration changes), as stored.
#[derive(Debug, PartialEq)]
struct Contents {
    users: Vec<(String, String, String, DateTime<Utc>)>,
    audit: Vec<AuditRow>,
    snapshots: Vec<SnapshotRow>,
    calibrations: Vec<(i64, String, Option<i64>, String)>,
    entries: Vec<(i64, i64, DateTime<Utc>, String, String)>,
    observatories: Vec<ObservatoryRow>,
    instruments: Vec<InstrumentRow>,
    sets: Vec<SetRow>,
    tokens: Vec<TokenRow>,
    archived: Vec<ArchivedRow>,
    outbox: Vec<OutboxRow>,
}

impl Contents {
    /// Every table holds rows: the fixture tests what it claims to.
    fn assert_every_table_has_rows(&self) {
        let counts = [
            ("users", self.users.len()),
            ("audit_log", self.audit.len()),
            ("coefficient_snapshots", self.snapshots.len()),
            ("calibrations", self.calibrations.len()),
            ("calibration_entries", self.entries.len()),
            ("observatories", self.observatories.len()),
            ("instruments", self.instruments.len()),
            ("coefficient_sets", self.sets.len()),
            ("archive_tokens", self.tokens.len()),
            ("archived_calibrations", self.archived.len()),
            ("outbox", self.outbox.len()),
        ];
        for (table, count) in counts {
            assert!(count > 0, "the fixture's {table} is empty");
        }
    }
}

/// Plain SQL on the tables, in the column names both schemas share.
#[async_trait]
trait ReadContents: Send + Sync {
    async fn contents(&self) -> Contents;
    /// `(token_sha256, user_name, created_at, expires_at)` of the migrated `sessions` table.
    async fn sessions(&self) -> Vec<(String, String, DateTime<Utc>, DateTime<Utc>)>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> ReadContents for Store<DB> {
    async fn contents(&self) -> Contents {
        let pool = self.pool();
        macro_rules! rows {
            ($sql:literal) => {
                sqlx::query_as($sql)
                    .fetch_all(pool)
                    .await
                    .unwrap_or_else(|err| panic!("{}: {err}", $sql))
            };
        }
        Contents {
            users: rows!(
                "SELECT name, role, password_hash, created_at FROM users ORDER BY lower(name)"
            ),
            audit: rows!(
                "SELECT id, time, user_name, command, arguments, outcome, ok FROM audit_log \
                 ORDER BY id DESC"
            ),
            snapshots: rows!(
                "SELECT id, instrument, time, user_name, reason, coefficients_json, def_text \
                 FROM coefficient_snapshots ORDER BY id"
            ),
            calibrations: rows!(
                "SELECT id, status, serial_number, record_json FROM calibrations ORDER BY id"
            ),
            entries: rows!(
                "SELECT calibration_id, seq, time, user_name, entry_json \
                 FROM calibration_entries ORDER BY calibration_id, seq"
            ),
            observatories: rows!(
                "SELECT code, name, latitude, longitude, elevation_m, is_self \
                 FROM observatories ORDER BY code"
            ),
            instruments: rows!(
                "SELECT model, serial_number, station, observatory, first_seen, last_seen \
                 FROM instruments ORDER BY model, serial_number"
            ),
            sets: rows!(
                "SELECT uuid, model, serial_number, time, kind, observatory, user_name, \
                 calibration_id, note, coefficients_json FROM coefficient_sets ORDER BY seq"
            ),
            tokens: rows!(
                "SELECT name, token_sha256, created, revoked FROM archive_tokens ORDER BY name"
            ),
            archived: rows!(
                "SELECT uuid, observatory, serial_number, received, export_json \
                 FROM archived_calibrations ORDER BY received"
            ),
            outbox: rows!(
                "SELECT seq, uuid, payload_json, attempts, next_attempt, last_error, delivered \
                 FROM outbox ORDER BY seq"
            ),
        }
    }

    async fn sessions(&self) -> Vec<(String, String, DateTime<Utc>, DateTime<Utc>)> {
        sqlx::query_as(
            "SELECT token_sha256, user_name, created_at, expires_at FROM sessions \
             ORDER BY token_sha256",
        )
        .fetch_all(self.pool())
        .await
        .expect("sessions")
    }
}

/// A session of the previous release, its times as instants.
type SessionRow = (String, String, DateTime<Utc>, DateTime<Utc>);

/// When the fixture's sessions are made to expire before migrating (they were written for a
/// week): far enough that the test logs in with them whenever it runs.
const FAR_EXPIRY_UNIX: i64 = 4_102_444_800; // 2100-01-01T00:00:00Z

#[tokio::test]
async fn an_sqlite_database_of_the_previous_release_opens_and_keeps_everything() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join(crate::storage::DATABASE_FILE);
    std::fs::copy(fixture("previous-release.sqlite"), &path).expect("copy the fixture");

    let pool = SqlitePool::connect_with(SqliteConnectOptions::new().filename(&path))
        .await
        .expect("open the fixture as it is");
    sqlx::query(AssertSqlSafe(format!(
        "UPDATE sessions SET expires_unix = {FAR_EXPIRY_UNIX}"
    )))
    .execute(&pool)
    .await
    .expect("sessions live on");
    let unix: Vec<(String, String, i64, i64)> = sqlx::query_as(
        "SELECT token_sha256, user_name, created_unix, expires_unix FROM sessions \
         ORDER BY token_sha256",
    )
    .fetch_all(&pool)
    .await
    .expect("sessions of the previous release");
    let instant = |unix| DateTime::<Utc>::from_timestamp(unix, 0).expect("a time");
    let sessions: Vec<SessionRow> = unix
        .into_iter()
        .map(|(token, user, created, expires)| (token, user, instant(created), instant(expires)))
        .collect();
    let unmigrated = Store::unmigrated(pool);
    let before = unmigrated.contents().await;
    unmigrated.close().await;

    let storage = SqliteStorage::open(&path).await.expect("open and migrate");
    keeps_everything(&storage, &before, &sessions, &tokens("sqlite")).await;
    storage.close().await;
}

#[tokio::test]
async fn a_postgresql_database_of_the_previous_release_opens_and_keeps_everything() {
    let Some(database) = taratura_tests::postgres::TestDatabase::create().await else {
        return;
    };
    let mut dump = String::new();
    let gzipped = std::fs::File::open(fixture("previous-release-postgres.sql.gz"))
        .expect("previous-release-postgres.sql.gz");
    std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(gzipped), &mut dump)
        .expect("a gzipped dump");
    // psql's own commands (`\restrict`) are not SQL.
    let sql: String = dump
        .lines()
        .filter(|line| !line.starts_with('\\'))
        .map(|line| format!("{line}\n"))
        .collect();
    let mut restore = sqlx::PgConnection::connect(database.url())
        .await
        .expect("connect");
    sqlx::raw_sql(AssertSqlSafe(sql))
        .execute(&mut restore)
        .await
        .expect("restore the dump");
    restore.close().await.expect("close");

    let pool = PgPoolOptions::new()
        .max_connections(1)
        .connect(database.url())
        .await
        .expect("connect");
    sqlx::query("UPDATE sessions SET expires_at = to_timestamp($1)")
        .bind(FAR_EXPIRY_UNIX as f64)
        .execute(&pool)
        .await
        .expect("sessions live on");
    let unmigrated = Store::unmigrated(pool);
    let sessions = unmigrated.sessions().await;
    let before = unmigrated.contents().await;
    unmigrated.close().await;

    let storage = PostgresStorage::connect(database.url())
        .await
        .expect("connect and migrate");
    keeps_everything(&storage, &before, &sessions, &tokens("postgres")).await;
    storage.close().await;
}

/// `storage`, just migrated from a database that held `before` and `sessions`, holds the same
/// rows and gives each back through its traits; `tokens` (user, role, token) log in.
async fn keeps_everything<S: Tables + ReadContents>(
    storage: &S,
    before: &Contents,
    sessions: &[SessionRow],
    tokens: &[(String, String, String)],
) {
    before.assert_every_table_has_rows();
    assert_eq!(
        storage.migrations_applied().await.expect("migrations"),
        [1, 2, 3, 4, 5]
    );
    let after = storage.contents().await;
    assert_eq!(&after, before, "rows changed in migrating");
    assert_eq!(
        storage.sessions().await,
        sessions,
        "sessions changed in migrating"
    );

    users_and_logins(storage, before, tokens).await;
    audit_and_coefficients(storage, before).await;
    calibrations(storage, before).await;
    history_and_archive(storage, before).await;
}

async fn users_and_logins(
    storage: &dyn Storage,
    before: &Contents,
    tokens: &[(String, String, String)],
) {
    let users = storage.list_users().await.expect("users");
    let listed: Vec<(String, String, DateTime<Utc>)> = users
        .iter()
        .map(|u| (u.name.clone(), u.role.as_str().to_string(), u.created_at))
        .collect();
    let stored: Vec<(String, String, DateTime<Utc>)> = before
        .users
        .iter()
        .map(|(name, role, _, created)| (name.clone(), role.clone(), *created))
        .collect();
    assert_eq!(listed, stored);
    // A name with capitals is found, logged into and kept unique whatever the case given.
    let (capitalised, role, _) = tokens
        .iter()
        .find(|(user, _, _)| user.chars().any(|c| c.is_ascii_uppercase()))
        .expect("a user named with capitals in the fixture");
    let lower = capitalised.to_lowercase();
    let found = storage.get_user(&lower).await.expect("get").expect("found");
    assert_eq!(&found.name, capitalised);
    assert!(matches!(
        storage
            .create_user(&capitalised.to_uppercase(), found.role, "another-password")
            .await,
        Err(crate::storage::StorageError::UserExists(_))
    ));
    for (user, role_name, token) in tokens {
        assert_eq!(
            storage
                .user_for_session(token)
                .await
                .expect("session")
                .map(|u| (u.name, u.role.as_str().to_string())),
            Some((user.clone(), role_name.clone())),
            "the session of {user}"
        );
    }
    assert_eq!(
        storage.operator_has_session(&lower).await.expect("lookup"),
        role == "operator"
    );
    let new = storage
        .create_session(&lower, chrono::TimeDelta::hours(1))
        .await
        .expect("a new session");
    assert_eq!(
        storage.user_for_session(&new).await.expect("session"),
        Some(UserInfo {
            name: capitalised.clone(),
            role: found.role
        })
    );
}

async fn audit_and_coefficients(storage: &dyn Storage, before: &Contents) {
    let audit = storage.list_audit(u32::MAX, None).await.expect("audit");
    assert_eq!(audit.len(), before.audit.len());
    for (entry, (id, time, user, command, arguments, outcome, ok)) in
        audit.iter().zip(&before.audit)
    {
        assert_eq!(
            (
                entry.id,
                entry.time,
                &entry.user,
                &entry.command,
                &entry.outcome,
                entry.ok
            ),
            (*id, *time, user, command, outcome, *ok)
        );
        assert_eq!(
            entry.arguments,
            serde_json::from_str::<serde_json::Value>(arguments).expect("JSON")
        );
    }

    for (id, instrument, time, user, reason, json, def_text) in &before.snapshots {
        let snapshot = storage
            .get_snapshot(*id)
            .await
            .expect("get")
            .expect("there");
        assert_eq!(
            (
                &snapshot.instrument,
                snapshot.time,
                &snapshot.user,
                &snapshot.reason
            ),
            (instrument, *time, user, reason)
        );
        assert_eq!(
            snapshot.coefficients,
            serde_json::from_str(json).expect("JSON")
        );
        assert_eq!(&snapshot.def_text, def_text);
        let listed = storage.list_snapshots(instrument, 100).await.expect("list");
        assert!(listed.iter().any(|s| s.id == *id), "{id} listed");
    }

    let mut instruments: Vec<(&str, i64)> =
        before.sets.iter().map(|s| (s.1.as_str(), s.2)).collect();
    instruments.dedup();
    for (model, serial) in instruments {
        let sets = storage
            .coefficient_sets(model, u32::try_from(serial).expect("a serial"))
            .await
            .expect("sets");
        let stored: Vec<&SetRow> = before
            .sets
            .iter()
            .filter(|s| s.1 == model && s.2 == serial)
            .collect();
        assert_eq!(sets.len(), stored.len());
        for (set, (uuid, _, _, time, kind, observatory, user, session, note, json)) in
            sets.iter().zip(stored)
        {
            assert_eq!(
                (
                    &set.id,
                    set.time,
                    set.kind.as_str(),
                    &set.observatory,
                    &set.user
                ),
                (uuid, *time, kind.as_str(), observatory, user)
            );
            assert_eq!((set.session, &set.note), (*session, note));
            assert_eq!(set.coefficients, serde_json::from_str(json).expect("JSON"));
        }
    }
}

async fn calibrations(storage: &dyn Storage, before: &Contents) {
    for (id, _, _, json) in &before.calibrations {
        let stored = storage
            .get_calibration(*id)
            .await
            .expect("get")
            .expect("there");
        assert_eq!(
            stored.record,
            serde_json::from_str(json).expect("record JSON")
        );
        let entries: Vec<taratura_shared::api::CalibrationEventView> = before
            .entries
            .iter()
            .filter(|e| e.0 == *id)
            .map(|e| serde_json::from_str(&e.4).expect("entry JSON"))
            .collect();
        assert_eq!(stored.entries, entries, "session {id}");
    }
    let active = storage.active_calibrations().await.expect("active");
    assert_eq!(
        active.iter().map(|s| s.id).collect::<Vec<_>>(),
        before
            .calibrations
            .iter()
            .filter(|c| c.1 == "active")
            .map(|c| c.0)
            .collect::<Vec<_>>()
    );
    let listed = storage.list_calibrations(100).await.expect("list");
    assert_eq!(listed.len(), before.calibrations.len());
    for (id, _, serial, _) in &before.calibrations {
        let serial = u32::try_from(serial.expect("a serial number")).expect("a serial");
        let of = storage.calibrations_of(serial).await.expect("of serial");
        assert!(of.iter().any(|(found, _)| found == id), "{id} of #{serial}");
    }
}

async fn history_and_archive(storage: &dyn Storage, before: &Contents) {
    let observatory = |o: &ObservatoryRow| Observatory {
        code: o.0.clone(),
        name: o.1.clone(),
        latitude: o.2,
        longitude: o.3,
        elevation_m: o.4,
    };
    assert_eq!(
        storage.list_observatories().await.expect("observatories"),
        before
            .observatories
            .iter()
            .map(observatory)
            .collect::<Vec<_>>()
    );
    assert_eq!(
        storage.own_observatory().await.expect("own"),
        before.observatories.iter().find(|o| o.5).map(observatory)
    );
    let found: Vec<InstrumentSummary> = storage
        .find_instruments(&InstrumentQuery::default())
        .await
        .expect("instruments");
    let found: Vec<InstrumentRow> = found
        .into_iter()
        .map(|i| {
            (
                i.model,
                i64::from(i.serial_number),
                i.station.map(i64::from),
                i.observatory,
                i.first_seen,
                i.last_seen,
            )
        })
        .collect();
    assert_eq!(found, before.instruments);
    for instrument in &before.instruments {
        let Some(code) = &instrument.3 else { continue };
        let by_place = storage
            .find_instruments(&InstrumentQuery {
                observatory: Some(code.to_lowercase()),
                ..InstrumentQuery::default()
            })
            .await
            .expect("by observatory");
        assert!(
            by_place
                .iter()
                .any(|i| i64::from(i.serial_number) == instrument.1),
            "#{} at {code}",
            instrument.1
        );
    }

    let tokens = storage.list_archive_tokens().await.expect("tokens");
    assert_eq!(
        tokens
            .iter()
            .map(|t| (t.name.clone(), t.created, t.revoked))
            .collect::<Vec<_>>(),
        before
            .tokens
            .iter()
            .map(|t| (t.0.clone(), t.2, t.3))
            .collect::<Vec<_>>()
    );
    for (name, hash, _, revoked) in &before.tokens {
        assert_eq!(
            storage.archive_token_owner(hash).await.expect("owner"),
            revoked.is_none().then(|| name.clone())
        );
    }
    for (uuid, observatory, serial, _, export) in &before.archived {
        assert_eq!(
            storage.archived_calibration(uuid).await.expect("pushed"),
            Some((observatory.clone(), export.clone()))
        );
        let serial = u32::try_from(serial.expect("a serial number")).expect("a serial");
        let of = storage
            .archived_calibrations_of(serial)
            .await
            .expect("of serial");
        assert!(of.contains(&(observatory.clone(), export.clone())));
    }

    let status = storage.outbox_status().await.expect("outbox");
    let pending: Vec<&OutboxRow> = before.outbox.iter().filter(|o| o.6.is_none()).collect();
    assert_eq!(status.pending, pending.len() as u64);
    assert_eq!(
        status.delivered,
        (before.outbox.len() - pending.len()) as u64
    );
    let oldest = pending.first().expect("a pending item in the fixture");
    assert_eq!(
        (status.last_error.as_ref(), status.attempts),
        (
            oldest.5.as_ref(),
            u64::try_from(oldest.3).expect("attempts")
        )
    );
    let due = storage
        .next_outbox(DateTime::<Utc>::MAX_UTC)
        .await
        .expect("next")
        .expect("due some day");
    assert_eq!(
        (due.seq, &due.uuid, &due.payload),
        (oldest.0, &oldest.1, &oldest.2)
    );
}
