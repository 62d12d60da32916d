//! The archive on PostgreSQL, through the real binary: `taratura serve --archive --database
//! postgres://…` on a throw-away cluster, tokens made with `taratura archive token add NAME
//! --database URL`, and two observatories (LAQ and DUR, each with its own simulated LEMI-025)
//! calibrating and pushing. The archive holds both instruments under their observatories, each
//! set and session once; its certificate of a pushed session prints; an instrument moved from
//! LAQ to DUR is found at DUR with its LAQ history, merged without duplicates; and malformed
//! pushes are refused with words naming what is wrong, storing nothing.

use std::path::Path;
use std::time::Duration;

use serde_json::{Value, json};
use taratura_tests::archive::{TokenStore, eventually, token_cli};
use taratura_tests::calibration::Operator;
use taratura_tests::client::ApiClient;
use taratura_tests::server::TaraturaServer;

/// Writes an issued token where `--archive-token-file` reads it.
fn write_token(dir: &Path, name: &str, issued: &Value) -> String {
    let file = dir.join(format!("{name}.token"));
    std::fs::write(&file, issued["token"].as_str().expect("a token")).expect("token file");
    file.to_str().expect("UTF-8").to_string()
}

/// A simulator truth naming the instrument's serial and station numbers.
fn truth(dir: &Path, name: &str, serial: u8, station: u8) -> String {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(
        &file,
        format!("[instrument]\nserial_number = {serial}\nstation = {station}\n"),
    )
    .expect("truth file");
    file.to_str().expect("UTF-8").to_string()
}

/// A short calibration of Z (K1 and K2) through the session API.
async fn calibrate_z(client: &ApiClient) -> i64 {
    client
        .wait_status(Duration::from_secs(60), "coefficients read", |s| {
            !s["coefficients"].is_null()
        })
        .await;
    let (mut op, _) = Operator::start(
        client,
        json!({"k1_axes": ["z"], "k2_axes": ["z"], "check_field_before_start": false,
               "comparison": false, "site_difference": {"delta_f_nt": 0.0, "u_nt": 0.1}}),
    )
    .await;
    let end = op.run_to_end().await;
    assert_eq!(end["status"], "done", "{}", end["step"]);
    op.id
}

async fn drained(client: &ApiClient, what: &str) {
    eventually(90, what, async || {
        let (_, s) = client.get("/api/archive/status").await;
        (s["pending"] == 0 && s["delivered"].as_u64().is_some_and(|d| d > 0)).then_some(s)
    })
    .await;
}

async fn sets(client: &ApiClient, serial: u64) -> Vec<Value> {
    let (code, sets) = client
        .get(&format!("/api/instruments/{serial}/coefficients"))
        .await;
    assert_eq!(code, 200, "{sets}");
    sets.as_array().cloned().unwrap_or_default()
}

#[tokio::test]
async fn two_observatories_calibrate_into_a_postgresql_archive() {
    let Some(database) = taratura_tests::postgres::TestDatabase::create().await else {
        return;
    };
    let db = database.url().to_string();
    let dir = tempfile::tempdir().expect("temp dir");
    // Tokens made on the archive's database before it first starts (the CLI migrates it).
    let laq = token_cli(TokenStore::Database(&db), &["add", "LAQ"]);
    let dur = token_cli(TokenStore::Database(&db), &["add", "DUR"]);
    assert_eq!(
        (laq["name"].as_str(), dur["name"].as_str()),
        (Some("LAQ"), Some("DUR"))
    );
    let listed = token_cli(TokenStore::Database(&db), &["list"]);
    assert_eq!(listed.as_array().map(Vec::len), Some(2), "{listed}");
    let (laq_token, dur_token) = (
        write_token(dir.path(), "LAQ", &laq),
        write_token(dir.path(), "DUR", &dur),
    );

    let port = taratura_tests::free_port();
    let listen = format!("127.0.0.1:{port}");
    let archive =
        TaraturaServer::start(&["--archive", "--listen", &listen, "--database", &db]).await;
    let central = archive.admin().await;
    let url = format!("http://{listen}");

    let laq_truth = truth(dir.path(), "laq", 22, 3);
    let dur_truth = truth(dir.path(), "dur", 41, 7);
    let at_laq = TaraturaServer::simulated(
        40.0,
        &[
            "--observatory",
            "LAQ",
            "--sim-truth",
            &laq_truth,
            "--archive-url",
            &url,
            "--archive-token-file",
            &laq_token,
        ],
    )
    .await;
    let at_dur = TaraturaServer::simulated(
        40.0,
        &[
            "--observatory",
            "DUR",
            "--sim-truth",
            &dur_truth,
            "--archive-url",
            &url,
            "--archive-token-file",
            &dur_token,
        ],
    )
    .await;
    let (laq_client, dur_client) = (at_laq.admin().await, at_dur.admin().await);
    // Both calibrate at once.
    let (laq_session, dur_session) =
        tokio::join!(calibrate_z(&laq_client), calibrate_z(&dur_client));
    drained(&laq_client, "LAQ's outbox emptied").await;
    drained(&dur_client, "DUR's outbox emptied").await;

    // The archive: both instruments, each under its observatory.
    let (_, found) = central.get("/api/instruments").await;
    let mut found: Vec<(u64, String)> = found
        .as_array()
        .expect("a list")
        .iter()
        .map(|i| {
            (
                i["serial_number"].as_u64().unwrap_or(0),
                i["observatory"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    found.sort();
    assert_eq!(found, [(22, "LAQ".to_string()), (41, "DUR".to_string())]);
    for (serial, client, observatory) in [(22, &laq_client, "LAQ"), (41, &dur_client, "DUR")] {
        let local = sets(client, serial).await;
        let archived = sets(&central, serial).await;
        let ids = |s: &[Value]| {
            s.iter()
                .map(|v| v["id"].as_str().unwrap_or("").to_string())
                .collect::<Vec<_>>()
        };
        // Every set once, in the same order, with the same 20 values bit for bit.
        assert_eq!(ids(&archived), ids(&local), "{serial}");
        assert!(archived.len() >= 2, "read and calibration: {archived:?}");
        assert!(
            archived.iter().any(|s| s["kind"] == "calibration"),
            "{archived:?}"
        );
        for (a, l) in archived.iter().zip(&local) {
            assert_eq!(a["coefficients"], l["coefficients"]);
            assert_eq!(a["observatory"], observatory);
        }
    }
    // Each session once in the archive, with its certificate.
    let mut laq_uuid = String::new();
    for (serial, session, observatory) in [(22, laq_session, "LAQ"), (41, dur_session, "DUR")] {
        let (_, sessions) = central
            .get(&format!("/api/instruments/{serial}/calibrations"))
            .await;
        let sessions = sessions.as_array().cloned().unwrap_or_default();
        assert_eq!(sessions.len(), 1, "instrument {serial}: {sessions:?}");
        assert_eq!(sessions[0]["source"], "archive");
        assert_eq!(sessions[0]["observatory"], observatory);
        assert_eq!(sessions[0]["id"], session, "its number at {observatory}");
        assert_eq!(sessions[0]["status"], "done");
        let uuid = sessions[0]["uuid"].as_str().expect("a UUID").to_string();
        let (code, certificate) = central
            .get_text(&format!("/api/calibrations/archived/{uuid}/certificate"))
            .await;
        assert_eq!(code, 200, "{certificate}");
        assert!(
            certificate.contains("LEMI-025 calibration certificate"),
            "{certificate:.300}"
        );
        assert!(certificate.contains(observatory), "the observatory named");
        if serial == 22 {
            laq_uuid = uuid;
        }
    }

    // The LAQ instrument moves to DUR: DUR's server now reads #22, and finds its LAQ history.
    drop(at_dur);
    let moved = TaraturaServer::simulated(
        40.0,
        &[
            "--observatory",
            "DUR",
            "--sim-truth",
            &laq_truth,
            "--archive-url",
            &url,
            "--archive-token-file",
            &dur_token,
        ],
    )
    .await;
    let moved_client = moved.admin().await;
    moved_client
        .wait_status(Duration::from_secs(60), "coefficients read", |s| {
            !s["coefficients"].is_null()
        })
        .await;
    let merged = sets(&moved_client, 22).await;
    let laq_sets = sets(&laq_client, 22).await;
    let merged_ids: Vec<&str> = merged.iter().filter_map(|s| s["id"].as_str()).collect();
    let mut unique = merged_ids.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(
        unique.len(),
        merged_ids.len(),
        "no duplicates: {merged_ids:?}"
    );
    // (LAQ's own list now shows DUR's read of #22 too, from the archive: only LAQ's own count.)
    for set in laq_sets.iter().filter(|s| s["source"] == "local") {
        let there = merged
            .iter()
            .find(|m| m["id"] == set["id"])
            .expect("LAQ's set at DUR");
        assert_eq!(there["source"], "archive", "{merged:#?}");
        assert_eq!(there["observatory"], "LAQ");
    }
    let times: Vec<&str> = merged.iter().filter_map(|s| s["time"].as_str()).collect();
    assert!(
        times.windows(2).all(|w| w[0] <= w[1]),
        "oldest first: {times:?}"
    );
    // Its LAQ session too, listed once, opened through the archive.
    let (_, sessions) = moved_client.get("/api/instruments/22/calibrations").await;
    let sessions = sessions.as_array().cloned().unwrap_or_default();
    assert_eq!(sessions.len(), 1, "{sessions:?}");
    assert_eq!(sessions[0]["uuid"], laq_uuid.as_str());
    assert_eq!(sessions[0]["source"], "archive");
    let (code, export) = moved_client
        .get(&format!("/api/calibrations/archived/{laq_uuid}/export"))
        .await;
    assert_eq!(code, 200, "{export}");
    assert_eq!(export["format"], "taratura-session/1");
    assert_eq!(export["record"]["operator"], "admin");
    let (code, certificate) = moved_client
        .get_text(&format!(
            "/api/calibrations/archived/{laq_uuid}/certificate"
        ))
        .await;
    assert_eq!(code, 200, "{certificate:.300}");
    let (code, missing) = moved_client
        .get("/api/calibrations/archived/00000000-0000-4000-8000-000000000000/export")
        .await;
    assert_eq!(code, 404, "{missing}");
    // At LAQ itself, its own session only, not again from the archive.
    let (_, own) = laq_client.get("/api/instruments/22/calibrations").await;
    assert_eq!(own.as_array().map(Vec::len), Some(1), "{own}");
    assert_eq!(own[0]["source"], "local");
    let (_, instrument) = moved_client.get("/api/instruments?serial=22").await;
    assert_eq!(
        instrument[0]["observatory"], "DUR",
        "last seen at DUR: {instrument}"
    );

    // Malformed pushes: refused, named, nothing stored.
    let before = sets(&central, 22).await.len();
    taratura_tests::install_crypto_provider();
    let http = reqwest::Client::new();
    let push = async |token: Option<&str>, body: String| -> (u16, String) {
        let mut request = http
            .post(format!("{url}/api/archive/items"))
            .header("content-type", "application/json")
            .body(body);
        if let Some(token) = token {
            request = request.bearer_auth(token);
        }
        let response = request.send().await.expect("push");
        (
            response.status().as_u16(),
            response.text().await.unwrap_or_default(),
        )
    };
    let good = laq["token"].as_str().expect("token");
    let mut valid_set = laq_sets[0].clone();
    valid_set["id"] = json!("5f0c5d1e-8a3b-4c1d-9e2f-0a1b2c3d4e5f");
    let item = |set: &Value| {
        json!({"kind": "coefficient_set", "model": "LEMI-025", "serial_number": 22, "station": 3, "set": set}).to_string()
    };
    let mut not_uuid = valid_set.clone();
    not_uuid["id"] = json!("not-a-uuid");
    let mut bad_place = valid_set.clone();
    bad_place["observatory"] = json!("laq!");
    let mut short = valid_set.clone();
    short["coefficients"]
        .as_object_mut()
        .expect("coefficients")
        .remove("K1x");
    let session = |export: Value| {
        json!({"kind": "calibration", "uuid": "0d9b7b0e-4d7c-4a59-9c43-2f1f3a6b8c11", "serial_number": 22, "export": export}).to_string()
    };
    let cases: Vec<(Option<&str>, String, u16, &str)> = vec![
        (None, item(&valid_set), 401, "Authorization: Bearer"),
        (
            Some("0000000000000000000000000000000000000000000000000000000000000000"),
            item(&valid_set),
            401,
            "unknown or revoked",
        ),
        (
            Some(good),
            "{\"kind\": \"coefficient_set\", ".to_string(),
            400,
            "EOF",
        ),
        (
            Some(good),
            json!({"kind": "telegram"}).to_string(),
            400,
            "unknown variant `telegram`",
        ),
        (
            Some(good),
            item(&not_uuid),
            400,
            "set id \"not-a-uuid\" is not a UUID",
        ),
        (
            Some(good),
            item(&bad_place),
            400,
            "observatory \"laq!\" is not an IAGA code",
        ),
        (Some(good), item(&short), 400, "K1x"),
        (
            Some(good),
            session(json!({"format": "something else"})),
            400,
            "the export's format is \"something else\"",
        ),
        (
            Some(good),
            session(json!({"format": "taratura-session/1", "record": {"status": "done"}})),
            400,
            "the export's record is not readable",
        ),
    ];
    // A real session's export, pushed for an instrument the archive does not know, or under
    // another instrument's serial number.
    let (_, real) = laq_client
        .get(&format!("/api/calibrations/{laq_session}/export"))
        .await;
    assert_eq!(real["format"], "taratura-session/1", "{real:.200}");
    let mut unknown = real.clone();
    unknown["record"]["instrument"]["serial_number"] = json!(99);
    let pushed = |serial: u64, export: &Value| {
        json!({"kind": "calibration", "uuid": "7c9e6679-7425-40de-944b-e07fc1f90ae7",
               "serial_number": serial, "export": export})
        .to_string()
    };
    let mut cases = cases;
    cases.push((
        Some(good),
        pushed(99, &unknown),
        400,
        "instrument LEMI-025 #99 is unknown to the archive",
    ));
    cases.push((
        Some(good),
        pushed(41, &real),
        400,
        "pushed for instrument #41 but its record is of #22",
    ));
    for (token, body, status, words) in cases {
        let (code, answer) = push(token, body.clone()).await;
        assert_eq!(code, status, "{body:.120} → {answer}");
        // The error's words, as a person reads them (not JSON-escaped).
        let words_said = serde_json::from_str::<Value>(&answer)
            .ok()
            .and_then(|v| v["error"].as_str().map(str::to_string))
            .unwrap_or_else(|| answer.clone());
        assert!(
            words_said.contains(words),
            "{body:.120} → {answer} (expected {words:?})"
        );
    }
    assert_eq!(sets(&central, 22).await.len(), before, "nothing stored");
    for serial in [22, 41, 99] {
        let (_, sessions) = central
            .get(&format!("/api/instruments/{serial}/calibrations"))
            .await;
        let expected = usize::from(serial != 99);
        assert_eq!(
            sessions.as_array().map(Vec::len),
            Some(expected),
            "#{serial}: {sessions}"
        );
    }
    // The valid one is stored once, however often it is pushed.
    for expected in [true, false, false] {
        let (code, answer) = push(Some(good), item(&valid_set)).await;
        assert_eq!(code, 200, "{answer}");
        assert_eq!(
            serde_json::from_str::<Value>(&answer).expect("JSON")["stored"],
            expected
        );
    }
    assert_eq!(sets(&central, 22).await.len(), before + 1);
    drop(archive);
    drop(database);
}
