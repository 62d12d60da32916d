//! `kill -9` of the server in the middle of a calibration, then a restart on the same data
//! folder: the session comes back with every completed step, the measurement that was running
//! starts again from its beginning (never half-applied), and the calibration completes to the
//! same tolerances. The simulated instrument and sensor mount keep their state across the
//! crash, as real ones would.

use crate::calibration_support;

use std::time::Duration;

use calibration_support::{check_against_truth, start_body, truth_file};
use serde_json::{Value, json};
use taratura_tests::calibration::{Operator, step_axis, step_tag};
use taratura_tests::server::TaraturaServer;

const RATE: f64 = 40.0;

fn entries(view: &Value) -> Vec<Value> {
    view["events"].as_array().cloned().unwrap_or_default()
}

/// Runs a session until `at(view)`, starts `action` (a long one), kills the server while it
/// runs, restarts it and completes the calibration; checks the resumed session at each turn.
async fn crash_and_resume(
    at: impl Fn(&Value) -> bool,
    nulls: usize,
    action: Value,
    kill_after_s: f64,
    what: &str,
) {
    let dir = tempfile::tempdir().expect("temp dir");
    let truth = truth_file(dir.path(), 1.5, 3.0, 40.0);
    let rate = RATE.to_string();
    let mut server = TaraturaServer::simulated(RATE, &["--sim-truth", &truth]).await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let (mut op, _) = Operator::start(&admin, start_body(1.5)).await;
    let id = op.id;
    let before = op.run_until(&at).await;
    let step = before["step"]["id"].clone();
    for _ in 0..nulls {
        op.must(json!({"action": "null"})).await;
    }
    let (code, answer) = op.send(action.clone()).await;
    assert_eq!(code, 202, "{action}: {answer}");
    // Inside the measurement (`kill_after_s` of instrument time after it started).
    admin
        .wait_instrument_seconds(kill_after_s.round() as u64, Duration::from_secs(60))
        .await;
    let during = op.view().await;
    assert!(
        !during["busy"].is_null(),
        "the {what} is still running when killed"
    );
    let completed = entries(&during).len();
    drop(op);
    server.kill9().await;
    eprintln!("{what}: killed at step {step} with {completed} entries (rate {rate})");

    let server = server.restart().await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let mut op = Operator::resume(&admin, id);
    // The session is there at once, at the same step, with every entry it had on disk.
    let view = op.view().await;
    assert_eq!(view["status"], "active", "{view}");
    assert_eq!(view["step"]["id"], step, "resumed at the step it was at");
    assert!(
        entries(&view).len() >= completed,
        "entries lost: {} < {completed}",
        entries(&view).len()
    );
    assert_eq!(
        &entries(&view)[..completed],
        &entries(&during)[..completed],
        "the history before the crash is unchanged"
    );
    // It says so, and the measurement runs again from its beginning (nothing half-applied:
    // the step is still the one that was being measured).
    let resumed = op.idle().await;
    let notes: Vec<String> = entries(&resumed)
        .iter()
        .filter_map(|e| e["note"].as_str().map(str::to_string))
        .collect();
    assert!(
        notes.iter().any(|n| n.contains("the server restarted")),
        "{notes:#?}"
    );
    assert!(
        notes
            .iter()
            .any(|n| n.contains("starts again from its beginning")),
        "{notes:#?}"
    );
    // The restarted measurement either completes its step, or — when the field drifted past
    // the null's ±1 nT while the server was down (the site's diurnal variation goes on during
    // a slow restart) — is refused by its precondition before it records anything, as it
    // would be for a person; then the operator nulls again, below. Any other error fails.
    if resumed["last_error"].is_null() {
        assert_ne!(
            resumed["step"]["id"], step,
            "the restarted measurement completed its step"
        );
    } else {
        let error = resumed["last_error"].to_string();
        assert!(
            error.contains("precondition failed") && error.contains("within ±1 nT"),
            "the restarted measurement failed otherwise than by a drifted null: {error}"
        );
        assert_eq!(
            resumed["step"]["id"], step,
            "a refused measurement stays at its step"
        );
        eprintln!("{what}: the field drifted off the null during the restart: {error}");
    }

    // Control is not kept across a restart: the operator takes it again and goes on.
    let (code, _) = admin.post("/api/control/take", json!({})).await;
    assert_eq!(code, 200);
    let view = op.run_to_end().await;
    assert_eq!(view["status"], "done", "{view}");
    let figures = check_against_truth(&admin, &view).await;
    eprintln!("{what}, after kill -9 and restart:\n{figures}");
    reference_windows_are_whole(&admin, id).await;
}

/// Every reference F window the session averaged covers its interval: its first and last
/// readings within a tenth of its length of the interval's ends, and at least half of the
/// simulated GSM-90's reading a second in between (a loaded machine may make it skip some) —
/// not only the readings that came after the restart.
async fn reference_windows_are_whole(admin: &taratura_tests::client::ApiClient, id: i64) {
    let (code, export) = admin.get(&format!("/api/calibrations/{id}/export")).await;
    assert_eq!(code, 200, "{export}");
    for axis in ["x", "y", "z"] {
        let reference = &export["record"]["procedure"]["k1"][axis]["reference"];
        for p in 0..2 {
            let window = &reference["windows"][p];
            let interval = &reference["intervals"][p];
            let time = |v: &Value| -> chrono::DateTime<chrono::Utc> {
                v.as_str()
                    .and_then(|t| t.parse().ok())
                    .unwrap_or_else(|| panic!("a time in {reference}"))
            };
            let (start, end) = (time(&interval[0]), time(&interval[1]));
            let (first, last) = (time(&window["first"]), time(&window["last"]));
            let length = (end - start).as_seconds_f64();
            let count = window["count"].as_u64().unwrap_or(0) as f64;
            let words = format!(
                "{axis} window {p}: {count} readings from {first} to {last} in {start} – {end}"
            );
            assert!((first - start).as_seconds_f64() <= 0.1 * length, "{words}");
            assert!((end - last).as_seconds_f64() <= 0.1 * length, "{words}");
            assert!(count >= 0.5 * length, "{words}");
        }
    }
}

#[tokio::test]
async fn kill_9_in_the_middle_of_part_1_resumes_and_completes() {
    crash_and_resume(
        |view| step_tag(view) == "null" && step_axis(view).as_deref() == Some("x"),
        3,
        json!({"action": "record"}),
        40.0,
        "part 1 reading window of X",
    )
    .await;
}

/// The case of issue 20: killed in the second position of an axis, minutes after the first
/// was recorded. The reference readings around the first position must survive the crash (the
/// journal), or the axis' K1 would be computed from a window of the readings after it.
#[tokio::test]
async fn kill_9_between_an_axis_positions_keeps_its_reference_windows() {
    crash_and_resume(
        |view| {
            step_tag(view) == "null"
                && step_axis(view).as_deref() == Some("z")
                && view["step"]["id"]["position"] == "antiparallel"
        },
        3,
        json!({"action": "record"}),
        40.0,
        "part 1 reading window of Z antiparallel",
    )
    .await;
}

#[tokio::test]
async fn kill_9_in_the_middle_of_a_k2_measurement_resumes_and_completes() {
    crash_and_resume(
        |view| step_tag(view) == "k2_measure" && step_axis(view).as_deref() == Some("y"),
        0,
        json!({"action": "record"}),
        150.0,
        "K2 measurement of Y",
    )
    .await;
}

/// A session resumed on an instrument whose acquisition was stopped says so and starts it.
#[tokio::test]
async fn a_resumed_session_starts_acquisition_it_finds_stopped() {
    let mut server = TaraturaServer::simulated(RATE, &[]).await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let (op, _) = Operator::start(
        &admin,
        json!({"check_field_before_start": false, "comparison": false}),
    )
    .await;
    let id = op.id;
    op.idle().await;
    admin.command(json!({"command": "stop_acquisition"})).await;
    admin
        .wait_status(Duration::from_secs(20), "acquisition stopped", |s| {
            s["recording"] == false
        })
        .await;
    drop(op);
    server.kill9().await;

    let server = server.restart().await;
    let admin = server.admin().await;
    let op = Operator::resume(&admin, id);
    let view = op.idle().await;
    assert!(view["last_error"].is_null(), "{}", view["last_error"]);
    let notes: Vec<String> = entries(&view)
        .iter()
        .filter_map(|e| e["note"].as_str().map(str::to_string))
        .collect();
    assert!(
        notes
            .iter()
            .any(|n| n.contains("acquisition was stopped when the session resumed: started again")),
        "{notes:#?}"
    );
    admin.wait_streaming_with_coefficients().await;
    assert_eq!(step_tag(&view), "align", "{}", view["step"]);
}
