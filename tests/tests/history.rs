//! An instrument's history through the real binary: the set read on connecting, a calibration
//! whose writes are recorded as such, a restore, the observatory given once and kept, the
//! session exported whole and as a certificate; malformed requests named and refused.

use std::time::Duration;

use serde_json::{Value, json};
use taratura_shared::api::CalibrationView;
use taratura_shared::procedure::Procedure;
use taratura_tests::calibration::Operator;
use taratura_tests::server::TaraturaServer;

const WAIT: Duration = Duration::from_secs(60);

async fn sets_of(admin: &taratura_tests::client::ApiClient, serial: u64) -> Vec<Value> {
    let (code, sets) = admin
        .get(&format!("/api/instruments/{serial}/coefficients"))
        .await;
    assert_eq!(code, 200, "{sets}");
    sets.as_array().cloned().unwrap_or_default()
}

#[tokio::test]
async fn an_instruments_sets_sessions_and_certificate() {
    let server = TaraturaServer::simulated(
        40.0,
        &[
            "--observatory",
            "LAQ",
            "--observatory-name",
            "L'Aquila",
            "--observatory-latitude",
            "42.383",
            "--observatory-longitude",
            "13.317",
        ],
    )
    .await;
    let admin = server.admin().await;
    admin
        .wait_status(WAIT, "coefficients read", |s| !s["coefficients"].is_null())
        .await;

    // The instrument, found by the observatory it is at; its set read on connecting.
    let mut instruments = Value::Null;
    for _ in 0..50 {
        let (code, found) = admin.get("/api/instruments?observatory=laq").await;
        assert_eq!(code, 200, "{found}");
        if found.as_array().is_some_and(|a| !a.is_empty()) {
            instruments = found;
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let instrument = &instruments[0];
    assert_eq!(instrument["model"], "LEMI-025", "{instruments}");
    assert_eq!(instrument["observatory"], "LAQ");
    assert_eq!(instrument["source"], "local");
    assert!(instrument["station"].is_u64(), "{instrument}");
    let serial = instrument["serial_number"].as_u64().expect("serial number");
    let (_, by_serial) = admin
        .get(&format!("/api/instruments?serial={serial}"))
        .await;
    assert_eq!(by_serial.as_array().map(Vec::len), Some(1));
    let (_, elsewhere) = admin.get("/api/instruments?observatory=DUR").await;
    assert_eq!(elsewhere, json!([]));
    let (_, before) = admin.get("/api/instruments?to=2001-01-01").await;
    assert_eq!(before, json!([]), "not seen in 2000");
    let (_, since) = admin.get("/api/instruments?from=2001-01-01").await;
    assert_eq!(since.as_array().map(Vec::len), Some(1), "{since}");
    let sets = sets_of(&admin, serial).await;
    assert_eq!(sets.len(), 1, "{sets:?}");
    assert_eq!(sets[0]["kind"], "read");
    assert_eq!(sets[0]["user"], "taratura");
    assert_eq!(sets[0]["observatory"], "LAQ");
    let status = admin.status().await;
    assert_eq!(sets[0]["coefficients"], status["coefficients"]);
    // Reading the same set again does not record it twice.
    let (_, take) = admin.post("/api/control/take", json!({})).await;
    assert_eq!(take["holder"], "admin", "{take}");
    let read = admin.command(json!({"command": "read_coefficients"})).await;
    assert_eq!(read["outcome"], "coefficients", "{read}");
    assert_eq!(sets_of(&admin, serial).await.len(), 1);

    // A calibration of Z (part 1 and part 2): its writes are in the history as its own.
    let (mut op, _) = Operator::start(
        &admin,
        json!({"k1_axes": ["z"], "k2_axes": ["z"], "check_field_before_start": false,
               "comparison": false, "site_difference": {"delta_f_nt": 0.0, "u_nt": 0.1}}),
    )
    .await;
    let id = op.id;
    let end = op.run_to_end().await;
    assert_eq!(end["status"], "done", "{}", end["step"]);
    let sets = sets_of(&admin, serial).await;
    let calibration: Vec<&Value> = sets.iter().filter(|s| s["kind"] == "calibration").collect();
    assert!(!calibration.is_empty(), "{sets:?}");
    assert!(
        calibration
            .iter()
            .all(|s| s["session"] == id && s["user"] == "admin")
    );
    assert_eq!(
        calibration.last().map(|s| &s["coefficients"]),
        Some(&end["coefficients_now"]),
        "the last set written is the session's result"
    );
    let (_, sessions) = admin
        .get(&format!("/api/instruments/{serial}/calibrations"))
        .await;
    assert_eq!(sessions[0]["id"], id, "{sessions}");
    assert_eq!(sessions[0]["observatory"], "LAQ");

    // The export holds the whole procedure: the shared core recomputes the same results.
    let (code, export) = admin.get(&format!("/api/calibrations/{id}/export")).await;
    assert_eq!(code, 200, "{export}");
    assert_eq!(export["format"], "taratura-session/1");
    let procedure: Procedure =
        serde_json::from_value(export["record"]["procedure"].clone()).expect("a procedure");
    let view: CalibrationView = serde_json::from_value(end.clone()).expect("the view");
    assert_eq!(procedure.results(), view.results);
    assert!(export["entries"].as_array().is_some_and(|e| e.len() > 5));

    // The certificate: the page with its tables, the observatory and the K1 of Z.
    let (code, html) = admin
        .get_text(&format!("/api/calibrations/{id}/certificate"))
        .await;
    assert_eq!(code, 200, "{html}");
    assert!(html.contains("LEMI-025 calibration certificate"), "{html}");
    assert!(
        html.contains("LAQ — L&#39;Aquila") || html.contains("LAQ — L'Aquila"),
        "{html}"
    );
    let k1 = view
        .results
        .k1
        .get(taratura_shared::Axis::Z)
        .clone()
        .expect("K1 of Z");
    assert!(
        html.contains(&format!("{:.7}", k1.k1)),
        "K1 {} not in the certificate",
        k1.k1
    );
    assert!(html.contains("data-axis=\"Z\""), "{html}");
    assert!(html.contains("Coefficients before and after"));
    assert!(
        html.contains("class=\"changed\""),
        "a changed coefficient is marked"
    );
    std::fs::write(
        taratura_tests::artifacts_dir("history").join("certificate.html"),
        &html,
    )
    .expect("artefact");

    // A backup restored: recorded as a restore, naming the backup.
    let (_, backups) = admin.get("/api/coefficients/snapshots").await;
    let backup = &backups[0];
    let written = admin
        .command(json!({"command": "write_coefficients",
                        "coefficients": backup["coefficients"],
                        "origin": {"kind": "restore", "backup": backup["id"]}}))
        .await;
    assert_eq!(written["outcome"], "coefficients_written", "{written}");
    let sets = sets_of(&admin, serial).await;
    let last = sets.last().expect("a set");
    assert_eq!(last["kind"], "restore", "{last}");
    assert_eq!(last["note"], format!("backup {}", backup["id"]));
    let times: Vec<&str> = sets.iter().filter_map(|s| s["time"].as_str()).collect();
    let mut sorted = times.clone();
    sorted.sort();
    assert_eq!(times, sorted, "oldest first");

    // Malformed requests: named, refused.
    for (path, expected) in [
        ("/api/instruments?serial=abc", "serial"),
        ("/api/instruments?colour=red", "colour"),
        ("/api/instruments?from=yesterday", "from"),
        (
            "/api/instruments/xyz/coefficients",
            "is not a serial number",
        ),
    ] {
        let (code, answer) = admin.get(path).await;
        assert_eq!(code, 400, "{path}: {answer}");
        assert!(answer.to_string().contains(expected), "{path}: {answer}");
    }
    let (code, missing) = admin.get("/api/calibrations/999/certificate").await;
    assert_eq!(code, 404, "{missing}");
}

#[tokio::test]
async fn the_observatory_set_in_the_page_is_kept_and_checked() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    let (_, none) = admin.get("/api/observatory").await;
    assert!(none["own"].is_null(), "{none}");
    for (body, expected) in [
        (
            json!({"code": "laq", "name": "L'Aquila", "latitude": null, "longitude": null, "elevation_m": null}),
            "IAGA code",
        ),
        (
            json!({"code": "LAQ", "name": " ", "latitude": null, "longitude": null, "elevation_m": null}),
            "name",
        ),
        (
            json!({"code": "LAQ", "name": "L'Aquila", "latitude": 142.0, "longitude": null, "elevation_m": null}),
            "latitude",
        ),
        (json!({"code": "LAQ"}), "missing field"),
    ] {
        let (code, answer) = admin.put("/api/observatory", body.clone()).await;
        assert_eq!(code, 400, "{body}: {answer}");
        assert!(answer.to_string().contains(expected), "{body}: {answer}");
    }
    server.add_user("olga", "observer", "observer-password-1");
    let olga =
        taratura_tests::client::ApiClient::login(&server.url(""), "olga", "observer-password-1")
            .await;
    let body = json!({"code": "LAQ", "name": "L'Aquila", "latitude": 42.383, "longitude": 13.317, "elevation_m": 682.0});
    let (code, _) = olga.put("/api/observatory", body.clone()).await;
    assert_eq!(code, 403);
    let (code, set) = admin.put("/api/observatory", body.clone()).await;
    assert_eq!(code, 200, "{set}");
    let server = server.restart().await;
    let admin = server.admin().await;
    let (_, kept) = admin.get("/api/observatory").await;
    assert_eq!(kept["own"], body, "{kept}");
    let (_, audit) = admin.get("/api/audit?limit=20").await;
    assert!(audit.to_string().contains("set_observatory"), "{audit}");
}
