//! What a calibration session refuses, and what an abort puts back: an action the step does
//! not take, an observer's action, an action without control, a second session, a body that is
//! not JSON — each leaves the session unchanged and is in the audit trail; `abort` restores the
//! DAC codes of the start (unless the session was started with `restore_dac: false`).

use std::time::Duration;

use serde_json::{Value, json};
use taratura_tests::calibration::{Operator, step_tag};
use taratura_tests::client::ApiClient;
use taratura_tests::server::TaraturaServer;

const RATE: f64 = 40.0;

/// What must not change when an action is refused.
fn fingerprint(view: &Value) -> (Value, usize, Value) {
    (
        view["step"]["id"].clone(),
        view["events"].as_array().map_or(0, Vec::len),
        view["results"].clone(),
    )
}

async fn audit(admin: &ApiClient) -> Vec<Value> {
    let (code, entries) = admin.get("/api/audit?limit=200").await;
    assert_eq!(code, 200, "{entries}");
    entries.as_array().cloned().unwrap_or_default()
}

#[tokio::test]
async fn refused_actions_change_nothing_and_are_audited() {
    let server = TaraturaServer::simulated(RATE, &[]).await;
    server.add_user("olga", "observer", "observer-password-1");
    server.add_user("bob", "operator", "operator-password-1");
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let (mut op, _) = Operator::start(
        &admin,
        json!({"check_field_before_start": false, "comparison": false}),
    )
    .await;
    let view = op.idle().await;
    assert_eq!(step_tag(&view), "align", "{}", view["step"]);
    let before = fingerprint(&view);
    let path = format!("/api/calibrations/{}/actions", op.id);

    // An action the step does not take: 409 naming the step and what it takes.
    let (code, answer) = op.send(json!({"action": "write"})).await;
    assert_eq!(code, 409, "{answer}");
    let message = answer["error"].as_str().unwrap_or_default();
    assert!(
        message.contains("align Z parallel") && message.contains("does not take 'write'"),
        "{message}"
    );
    assert_eq!(fingerprint(&op.view().await), before);

    // An observer: 403, whatever the action.
    let olga = ApiClient::login(&server.base_url, "olga", "observer-password-1").await;
    let (code, answer) = olga.post(&path, json!({"action": "confirm"})).await;
    assert_eq!(code, 403, "{answer}");
    // Observers read the session, though.
    let (code, seen) = olga.get(&format!("/api/calibrations/{}", op.id)).await;
    assert_eq!(code, 200);
    assert_eq!(fingerprint(&seen), before);

    // Without control: another operator holds it, and the answer names them.
    let bob = ApiClient::login(&server.base_url, "bob", "operator-password-1").await;
    let (code, _) = bob.post("/api/control/take", json!({"force": true})).await;
    assert_eq!(code, 200);
    let (code, answer) = admin.post(&path, json!({"action": "confirm"})).await;
    assert_eq!(code, 409, "{answer}");
    assert!(
        answer["error"]
            .as_str()
            .unwrap_or_default()
            .contains("'bob'"),
        "{answer}"
    );
    // …and bob cannot start a second session on the same instrument.
    let (code, answer) = bob.post("/api/calibrations", json!({})).await;
    assert_eq!(code, 409, "{answer}");
    assert!(
        answer["error"]
            .as_str()
            .unwrap_or_default()
            .contains(&format!("session {}", op.id)),
        "{answer}"
    );
    let (code, _) = admin
        .post("/api/control/take", json!({"force": true}))
        .await;
    assert_eq!(code, 200);

    // Not JSON, and JSON of the wrong shape: 400 with the reason.
    let response = admin
        .http
        .post(server.url(&path))
        .header("content-type", "application/json")
        .body("{\"action\": ")
        .send()
        .await
        .expect("POST");
    assert_eq!(response.status(), 400);
    let (code, answer) = admin.post(&path, json!({"action": "fly"})).await;
    assert_eq!(code, 400, "{answer}");
    assert!(
        answer["error"].as_str().unwrap_or_default().contains("fly"),
        "{answer}"
    );
    // A start body with a misspelt key is refused with its name, not ignored.
    let (code, answer) = admin
        .post("/api/calibrations", json!({"tolerances": {"settle_s": 3}}))
        .await;
    assert!(code == 400 || code == 409, "{code} {answer}");

    assert_eq!(fingerprint(&op.view().await), before, "nothing changed");

    // Every attempt is in the audit trail, refused ones marked as such.
    let entries = audit(&admin).await;
    let refused = |user: &str, command: &str| {
        entries
            .iter()
            .any(|e| e["user"] == user && e["command"] == command && e["ok"] == false)
    };
    assert!(refused("admin", "calibration write"), "{entries:#?}");
    assert!(refused("olga", "calibration confirm"), "{entries:#?}");
    assert!(refused("admin", "calibration confirm"), "{entries:#?}");
    assert!(refused("bob", "calibration start"), "{entries:#?}");
    assert!(refused("admin", "calibration action"), "{entries:#?}");
}

async fn dac(admin: &ApiClient) -> Vec<i64> {
    admin.status().await["dac"]
        .as_array()
        .map(|d| d.iter().filter_map(Value::as_i64).collect())
        .unwrap_or_default()
}

/// Sets the DACs, starts a session, brings it to a nulled Z (other DACs at 0), aborts; returns
/// the codes before, during and after.
async fn abort_after_a_null(admin: &ApiClient, restore: bool) -> (Vec<i64>, Vec<i64>, Vec<i64>) {
    for (axis, code) in [("x", 120), ("y", -250), ("z", 300)] {
        admin
            .command(json!({"command": "set_dac", "axis": axis, "code": code}))
            .await;
    }
    let start = admin
        .wait_status(Duration::from_secs(20), "the DAC codes set", |s| {
            s["dac"] == json!([120, -250, 300])
        })
        .await["dac"]
        .clone();
    let (mut op, _) = Operator::start(
        admin,
        json!({"check_field_before_start": false, "comparison": false, "restore_dac": restore}),
    )
    .await;
    op.mount_and_confirm("z_parallel").await;
    op.must(json!({"action": "null"})).await;
    let during = dac(admin).await;
    let view = op.must(json!({"action": "abort", "reason": "test"})).await;
    assert_eq!(view["status"], "aborted", "{view}");
    // The restore runs after the abort is recorded: wait for the codes to settle.
    let mut after = dac(admin).await;
    for _ in 0..100 {
        let expected: Vec<i64> = if restore {
            start
                .as_array()
                .map(|d| d.iter().filter_map(Value::as_i64).collect())
                .unwrap_or_default()
        } else {
            during.clone()
        };
        if after == expected {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
        after = dac(admin).await;
    }
    let (_, stored) = admin.get(&format!("/api/calibrations/{}", op.id)).await;
    let notes: Vec<String> = stored["events"]
        .as_array()
        .map(|e| {
            e.iter()
                .filter_map(|e| e["note"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    let wanted = if restore {
        "restored"
    } else {
        "left as they are"
    };
    assert!(notes.iter().any(|n| n.contains(wanted)), "{notes:#?}");
    let start: Vec<i64> = start
        .as_array()
        .map(|d| d.iter().filter_map(Value::as_i64).collect())
        .unwrap_or_default();
    (start, during, after)
}

#[tokio::test]
async fn abort_restores_the_dac_codes_of_the_start_unless_told_not_to() {
    let server = TaraturaServer::simulated(RATE, &[]).await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let (code, _) = admin.post("/api/control/take", json!({})).await;
    assert_eq!(code, 200);

    let (start, during, after) = abort_after_a_null(&admin, true).await;
    assert_eq!(start, vec![120, -250, 300]);
    assert_eq!(
        &during[..2],
        &[0, 0],
        "part 1 of Z set X and Y to 0: {during:?}"
    );
    assert_ne!(during[2], 300, "Z was nulled: {during:?}");
    assert_eq!(after, start, "abort restored the codes of the start");

    let (_, during, after) = abort_after_a_null(&admin, false).await;
    assert_eq!(
        after, during,
        "restore_dac false leaves the codes as they are"
    );
}

/// Every change of an active session reaches every browser on the live stream, observers'
/// included: the session view as `{"type": "calibration", …}`, with a busy action's progress.
#[tokio::test]
async fn the_live_stream_carries_every_change_of_the_session() {
    use taratura_shared::api::{CalibrationView, LiveMessage};

    let server = TaraturaServer::simulated(RATE, &[]).await;
    server.add_user("olga", "observer", "observer-password-1");
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let olga = ApiClient::login(&server.base_url, "olga", "observer-password-1").await;
    let mut live = olga.live().await;
    let (mut op, _) = Operator::start(&admin, json!({"comparison": false})).await;

    // Collects the observer's calibration messages for `id` until `done` holds for one.
    async fn until(
        live: &mut taratura_tests::client::LiveClient,
        id: i64,
        done: impl Fn(&CalibrationView) -> bool,
    ) -> Vec<CalibrationView> {
        let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
        let mut seen = Vec::new();
        while tokio::time::Instant::now() < deadline {
            match live.next(Duration::from_secs(5)).await {
                Some(LiveMessage::Calibration(view)) if view.id == id => {
                    let stop = done(&view);
                    seen.push(*view);
                    if stop {
                        return seen;
                    }
                }
                Some(_) => {}
                None => break,
            }
        }
        panic!(
            "the live stream did not show the expected change; saw {} views",
            seen.len()
        );
    }

    let first = until(&mut live, op.id, |v| v.status.name() == "active").await;
    assert_eq!(
        format!("{:?}", first.last().map(|v| v.step.id)),
        "Some(FieldStability)"
    );
    let (code, _) = op.send(json!({"action": "record"})).await;
    assert_eq!(code, 202);
    let views = until(&mut live, op.id, |v| {
        v.busy.is_none() && format!("{:?}", v.step.id) != "FieldStability"
    })
    .await;
    assert!(
        views
            .iter()
            .any(|v| v.busy.as_ref().is_some_and(|b| b.action == "record")),
        "the busy record was announced"
    );
    let last = views.last().expect("a view");
    assert!(
        last.events
            .iter()
            .any(|e| e.event.as_ref().is_some_and(|e| e.kind() == "reference_f")),
        "the applied event is in the announced history"
    );
    // What the stream announced is what is stored.
    let stored = op.view().await;
    assert_eq!(
        stored["events"].as_array().map(Vec::len),
        Some(last.events.len())
    );
}

/// A write refuses when the instrument's coefficients changed since the session read them,
/// and goes on with `confirm_changed`, writing only what the procedure computed over the
/// instrument's current set.
#[tokio::test]
async fn a_write_over_coefficients_changed_behind_the_session_needs_confirmation() {
    let server = TaraturaServer::simulated(RATE, &[]).await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let (mut op, _) = Operator::start(
        &admin,
        json!({"check_field_before_start": false, "comparison": false, "k1_axes": ["z"]}),
    )
    .await;
    let view = op.run_until(|v| step_tag(v) == "write_k1").await;
    let computed = view["results"]["k1"]["z"]["k1"]
        .as_f64()
        .expect("K1z computed");

    // Someone changes K2x on the instrument behind the session's back.
    let held = admin.command(json!({"command": "read_coefficients"})).await["coefficients"].clone();
    let mut changed = held.clone();
    let k2x = held["K2x"].as_f64().expect("K2x") * 1.0002;
    changed["K2x"] = json!(k2x);
    admin
        .command(json!({"command": "write_coefficients", "coefficients": changed}))
        .await;

    let before = fingerprint(&op.view().await);
    let (code, answer) = op.send(json!({"action": "write"})).await;
    assert_eq!(code, 409, "{answer}");
    let message = answer["error"].as_str().unwrap_or_default();
    assert!(
        message.contains("changed since the session read them") && message.contains("K2x"),
        "{message}"
    );
    assert!(message.contains("confirm_changed"), "{message}");
    assert_eq!(fingerprint(&op.view().await), before, "nothing changed");

    let view = op
        .must(json!({"action": "write", "confirm_changed": true}))
        .await;
    assert_ne!(step_tag(&view), "write_k1", "the write was applied");
    let (_, state) = admin.get("/api/simulator/state").await;
    let stored = &state["stored_coefficients"];
    assert_eq!(
        stored["K2x"].as_f64().map(|v| v as f32),
        Some(k2x as f32),
        "K2x kept"
    );
    assert_eq!(
        stored["K1z"].as_f64().map(|v| v as f32),
        Some(computed as f32),
        "K1z as the procedure computed it"
    );
}
