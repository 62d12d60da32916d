//! Benchmark of the shared archive on PostgreSQL (a throw-away cluster, as the tests make):
//! - ingest: 10 observatory pushers at once on loopback, each with its own token, pushing
//!   coefficient sets and then finished sessions (`POST /api/archive/items`): items per second;
//! - lookup: with 10 000 instruments × 20 sets in the database, the p50/p99 of an
//!   observatory's lookups (`GET /api/archive/instruments?serial=…` and
//!   `…/instruments/{serial}/coefficients`, 20 sets each);
//! - the outbox's delivery delay: an observatory whose archive was down for D seconds, from
//!   the archive's return to its outbox being empty.
//!
//! Prints figures; asserts nothing. The sets and sessions pushed are real ones (a session run
//! against the simulator first), copied under fresh UUIDs.
//! `cargo run --release -p taratura-tests --bin archive_bench` (uses `$TARATURA_BIN` or
//! `target/release/taratura`).

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use sqlx::Connection;
use taratura_tests::archive::{TokenStore, token_cli, token_file};
use taratura_tests::calibration::Operator;
use taratura_tests::server::TaraturaServer;

const PUSHERS: usize = 10;
const SETS_PER_PUSHER: usize = 200;
const SESSIONS_PER_PUSHER: usize = 20;
const LOOKUP_INSTRUMENTS: u32 = 10_000;
const SETS_PER_INSTRUMENT: u32 = 20;
const LOOKUPS: usize = 1_000;

fn uuid() -> String {
    let n: u128 = rand::random();
    let hex = format!("{n:032x}");
    // Version 4, variant 10.
    format!(
        "{}-{}-4{}-a{}-{}",
        &hex[0..8],
        &hex[8..12],
        &hex[13..16],
        &hex[17..20],
        &hex[20..32]
    )
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let index = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[index.min(sorted.len() - 1)]
}

/// A real coefficient set and session export of instrument #22, from a session run against
/// the simulator.
async fn templates() -> (Value, Value) {
    let server = TaraturaServer::simulated(40.0, &["--observatory", "LAQ"]).await;
    let admin = server.admin().await;
    admin
        .wait_status(Duration::from_secs(60), "coefficients read", |s| {
            !s["coefficients"].is_null()
        })
        .await;
    eprintln!("archive_bench: running a short calibration for the templates…");
    let (mut op, _) = Operator::start(
        &admin,
        json!({"k1_axes": ["z"], "k2_axes": ["z"], "check_field_before_start": false,
               "comparison": false, "site_difference": {"delta_f_nt": 0.0, "u_nt": 0.1}}),
    )
    .await;
    op.run_to_end().await;
    let (_, sets) = admin.get("/api/instruments/22/coefficients").await;
    let (_, export) = admin
        .get(&format!("/api/calibrations/{}/export", op.id))
        .await;
    (sets[0].clone(), export)
}

async fn push(http: &reqwest::Client, url: &str, token: &str, item: &Value) {
    let response = http
        .post(format!("{url}/api/archive/items"))
        .bearer_auth(token)
        .json(item)
        .send()
        .await
        .expect("push");
    let status = response.status();
    assert!(
        status.is_success(),
        "push refused: {status} {}",
        response.text().await.unwrap_or_default()
    );
}

#[tokio::main]
async fn main() {
    taratura_tests::install_crypto_provider();
    let Some(database) = taratura_tests::postgres::TestDatabase::create().await else {
        eprintln!("archive_bench: no PostgreSQL (run scripts/setup)");
        return;
    };
    let db = database.url().to_string();
    let (set, export) = templates().await;
    let tokens: Vec<String> = (0..PUSHERS)
        .map(|i| {
            let issued = token_cli(TokenStore::Database(&db), &["add", &format!("OB{i}")]);
            issued["token"].as_str().expect("token").to_string()
        })
        .collect();
    let archive = TaraturaServer::start(&["--archive", "--database", &db]).await;
    let url = archive.base_url.clone();
    let http = reqwest::Client::new();

    // Ingest: sets, then sessions, 10 pushers at once.
    for (what, per_pusher) in [
        ("coefficient sets", SETS_PER_PUSHER),
        ("sessions", SESSIONS_PER_PUSHER),
    ] {
        let started = Instant::now();
        let mut tasks = Vec::new();
        for (p, token) in tokens.iter().enumerate() {
            let (http, url, token, set, export) = (
                http.clone(),
                url.clone(),
                token.clone(),
                set.clone(),
                export.clone(),
            );
            let serial = 100 + p as u64;
            tasks.push(tokio::spawn(async move {
                for _ in 0..per_pusher {
                    let item = if what == "sessions" {
                        let mut export = export.clone();
                        export["record"]["instrument"]["serial_number"] = json!(serial);
                        json!({"kind": "calibration", "uuid": uuid(), "serial_number": serial, "export": export})
                    } else {
                        let mut set = set.clone();
                        set["id"] = json!(uuid());
                        set["observatory"] = json!(format!("OB{p}"));
                        json!({"kind": "coefficient_set", "model": "LEMI-025", "serial_number": serial, "station": 3, "set": set})
                    };
                    push(&http, &url, &token, &item).await;
                }
            }));
        }
        for task in tasks {
            task.await.expect("pusher");
        }
        let elapsed = started.elapsed().as_secs_f64();
        let count = PUSHERS * per_pusher;
        println!(
            "ingest, {PUSHERS} pushers: {count} {what} in {elapsed:.2} s = {:.0} {what}/s",
            count as f64 / elapsed
        );
    }

    // Lookup: 10 000 instruments × 20 sets, copied in SQL from a real set.
    eprintln!(
        "archive_bench: filling {LOOKUP_INSTRUMENTS} instruments × {SETS_PER_INSTRUMENT} sets…"
    );
    let mut connection = sqlx::PgConnection::connect(&db).await.expect("connect");
    let fill = format!(
        "INSERT INTO instruments (model, serial_number, station, observatory, first_seen, last_seen) \
         SELECT 'LEMI-025', g, 1, 'LAQ', now(), now() FROM generate_series(1000, {last}) g; \
         INSERT INTO coefficient_sets (uuid, model, serial_number, time, kind, observatory, user_name, note, coefficients_json, def_text) \
         SELECT gen_random_uuid()::text, 'LEMI-025', i, now() - make_interval(days => k), 'read', 'LAQ', 'bench', NULL, \
                t.coefficients_json, t.def_text \
         FROM generate_series(1000, {last}) i, generate_series(1, {SETS_PER_INSTRUMENT}) k, \
              (SELECT coefficients_json, def_text FROM coefficient_sets LIMIT 1) t; \
         ANALYZE;",
        last = 999 + LOOKUP_INSTRUMENTS
    );
    sqlx::raw_sql(sqlx::AssertSqlSafe(fill))
        .execute(&mut connection)
        .await
        .expect("fill");
    let token = &tokens[0];
    for (what, path) in [
        ("instruments?serial=N", "/api/archive/instruments?serial="),
        ("instruments/N/coefficients", "/api/archive/instruments/"),
    ] {
        let mut times = Vec::with_capacity(LOOKUPS);
        for _ in 0..LOOKUPS {
            let serial = 1000 + rand::random::<u32>() % LOOKUP_INSTRUMENTS;
            let full = if path.ends_with('/') {
                format!("{url}{path}{serial}/coefficients")
            } else {
                format!("{url}{path}{serial}")
            };
            let started = Instant::now();
            let response = http
                .get(&full)
                .bearer_auth(token)
                .send()
                .await
                .expect("lookup");
            let body: Value = response.json().await.expect("JSON");
            times.push(started.elapsed().as_secs_f64() * 1e3);
            let expected = if path.ends_with('/') {
                SETS_PER_INSTRUMENT as usize
            } else {
                1
            };
            assert_eq!(body.as_array().map(Vec::len), Some(expected), "{full}");
        }
        times.sort_by(f64::total_cmp);
        println!(
            "lookup {what} ({} instruments × {SETS_PER_INSTRUMENT} sets): p50 {:.2} ms, p99 {:.2} ms ({LOOKUPS} lookups)",
            LOOKUP_INSTRUMENTS,
            percentile(&times, 0.5),
            percentile(&times, 0.99)
        );
    }
    drop(archive);

    // The outbox's delay after the archive comes back, for two lengths of absence.
    for down_s in [5u64, 30] {
        let port = taratura_tests::free_port();
        let listen = format!("127.0.0.1:{port}");
        let mut archive = TaraturaServer::start(&["--archive", "--listen", &listen]).await;
        let dir = tempfile::tempdir().expect("temp dir");
        let token_file = token_file(TokenStore::DataDir(archive.data_dir()), "LAQ", dir.path());
        archive.terminate().await;
        let observatory = TaraturaServer::simulated(
            10.0,
            &[
                "--observatory",
                "LAQ",
                "--archive-url",
                &format!("http://{listen}"),
                "--archive-token-file",
                token_file.to_str().expect("UTF-8"),
            ],
        )
        .await;
        let client = observatory.admin().await;
        tokio::time::sleep(Duration::from_secs(down_s)).await;
        let archive = archive.restart().await;
        let back = Instant::now();
        loop {
            let (_, s) = client.get("/api/archive/status").await;
            if s["pending"] == 0 && s["delivered"].as_u64() > Some(0) {
                break;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        println!(
            "outbox: archive down {down_s} s, delivered {:.1} s after it came back",
            back.elapsed().as_secs_f64()
        );
        drop(archive);
    }
    drop(database);
}
