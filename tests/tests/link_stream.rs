//! The live stream from the simulated instrument on a pty, through the real binary, against the
//! simulator's truth.

use std::time::Duration;

use serde_json::{Value, json};
use taratura_tests::client::{ApiClient, LiveClient};
use taratura_tests::server::TaraturaServer;

const WAIT: Duration = Duration::from_secs(20);

/// Waits until the instrument streams and its coefficients have been read at start-up.
async fn ready(admin: &ApiClient) -> Value {
    admin
        .wait_status(WAIT, "recording with coefficients known", |s| {
            s["recording"] == true
                && !s["coefficients"].is_null()
                && s["link"]["state"] == "connected"
        })
        .await
}

fn mean_variation(frame: &taratura_shared::api::LiveFrame, axis: usize) -> f64 {
    frame
        .samples
        .iter()
        .map(|s| s.variation_nt[axis])
        .sum::<f64>()
        / frame.samples.len() as f64
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[tokio::test]
async fn live_samples_match_the_simulated_truth_within_noise() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    ready(&admin).await;
    let mut live = admin.live().await;
    // Skip frames that were in flight before we asked.
    for _ in 0..3 {
        live.next_frame(WAIT).await.expect("a frame");
    }
    let frame = live.next_frame(WAIT).await.expect("a frame");
    let (_, state) = admin.get("/api/simulator/state").await;
    for axis in 0..3 {
        // What the instrument should display without noise (through its stored K2), and the
        // bias it reports for its DAC code (through its stored K1).
        let expected = f(&state["displayed_nt"][axis]);
        let got = mean_variation(&frame, axis);
        // Noise 0.015 nT rms per sample, mean of 10: the slow diurnal drift over the 0.1 s
        // between the frame and the snapshot is far below this.
        assert!(
            (got - expected).abs() < 0.1,
            "axis {axis}: streamed {got}, truth {expected}"
        );
        // The wire carries the bias in steps of 1/400 µT = 2.5 nT.
        let bias = f(&state["bias_nt"][axis]);
        assert!(
            (frame.bias_nt[axis] - bias).abs() <= 1.25,
            "axis {axis}: bias {} vs {bias}",
            frame.bias_nt[axis]
        );
        assert_eq!(frame.bias_nt[axis] % 2.5, 0.0);
        assert_eq!(
            i64::from(frame.dac[axis]),
            state["dac_codes"][axis].as_i64().expect("code")
        );
        for sample in &frame.samples {
            let field = sample.variation_nt[axis] - frame.bias_nt[axis];
            assert!(
                (sample.field_nt[axis] - field).abs() < 1e-9,
                "field = variation − bias"
            );
        }
    }
    // Ten samples, 0.1 s apart, the first 0.3 s before the GPS mark.
    assert_eq!(frame.samples.len(), 10);
    let first = frame.samples[0].time;
    assert_eq!((frame.time_mark - first).num_milliseconds(), 300);
    assert_eq!((frame.samples[9].time - first).num_milliseconds(), 900);
}

#[tokio::test]
async fn a_dac_change_moves_the_reading_by_k1_times_the_step() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    let status = ready(&admin).await;
    let (code, _) = admin.post("/api/control/take", json!({})).await;
    assert_eq!(code, 200);
    let (_, truth) = admin.get("/api/simulator/truth").await;
    let (_, state) = admin.get("/api/simulator/state").await;
    let axis = 2; // Z: K1z is negative on real instruments
    let k1_true = f(&truth["instrument"]["k1_true"][axis]);
    let gain = f(&state["display_gain"][axis]);
    let before = f(&state["displayed_nt"][axis]);
    let dac0 = status["dac"][axis].as_i64().expect("dac");
    let step = 150;
    admin
        .command(json!({"command": "set_dac", "axis": "z", "code": dac0 + step}))
        .await;
    // Wait for the filter to settle, then average a few frames.
    let mut live = admin.live().await;
    let deadline = tokio::time::Instant::now() + WAIT;
    let mut settled = Vec::new();
    while settled.len() < 5 {
        assert!(tokio::time::Instant::now() < deadline, "no settled frames");
        let frame = live.next_frame(WAIT).await.expect("frame");
        let (_, state) = admin.get("/api/simulator/state").await;
        if i64::from(frame.dac[axis]) == dac0 + step && state["settling"][axis] == false {
            settled.push(mean_variation(&frame, axis));
        } else {
            settled.clear();
        }
    }
    let after = settled.iter().sum::<f64>() / settled.len() as f64;
    let expected = k1_true * step as f64 * gain;
    assert!(
        (after - before - expected).abs() < 0.1,
        "reading moved by {} nT, K1·ΔDAC predicts {expected} nT",
        after - before
    );
    assert!(
        k1_true < 0.0 && after < before,
        "a positive step on Z lowers the reading"
    );
}

#[tokio::test]
async fn observers_get_403_and_foreign_origins_are_refused() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    server.add_user("olga", "observer", "olga-password");
    let observer = ApiClient::login(&server.base_url, "olga", "olga-password").await;
    let admin = server.admin().await;
    ready(&admin).await;

    for body in [
        json!({"command": "set_dac", "axis": "x", "code": 0}),
        json!({"command": "start_acquisition"}),
        json!({"command": "read_coefficients"}),
    ] {
        let (code, answer) = observer.post("/api/instrument/commands", body).await;
        assert_eq!(code, 403, "{answer}");
        assert!(
            answer["error"]
                .as_str()
                .expect("message")
                .contains("observer")
        );
    }
    let (code, _) = observer.post("/api/control/take", json!({})).await;
    assert_eq!(code, 403);
    let (code, _) = observer
        .post(
            "/api/simulator/rotate",
            json!({"axis": "z", "degrees": 180}),
        )
        .await;
    assert_eq!(code, 403);

    // Observers see everything live.
    let mut live = observer.live().await;
    assert!(
        live.next_frame(WAIT).await.is_some(),
        "observer receives frames"
    );
    let (code, _) = observer.get("/api/instrument/status").await;
    assert_eq!(code, 200);

    // No cookie: refused; a foreign Origin: refused even with a valid cookie.
    assert!(
        LiveClient::connect(&server.base_url, None, None)
            .await
            .is_err()
    );
    let foreign = LiveClient::connect(
        &server.base_url,
        Some(&admin.cookie),
        Some("http://evil.example"),
    )
    .await;
    let err = foreign.err().expect("foreign origin refused").to_string();
    assert!(err.contains("403"), "{err}");
    let same = server.base_url.clone();
    assert!(
        LiveClient::connect(&server.base_url, Some(&admin.cookie), Some(&same))
            .await
            .is_ok()
    );

    // The refused commands are in the audit trail: who tried what, and why it was not done.
    let (code, audit) = admin.get("/api/audit").await;
    assert_eq!(code, 200);
    let mut tried: Vec<&str> = audit
        .as_array()
        .expect("list")
        .iter()
        .filter(|e| e["user"] == "olga")
        .map(|e| {
            assert_eq!(e["ok"], false, "{e}");
            assert_eq!(
                e["outcome"], "observers cannot change the instrument",
                "{e}"
            );
            e["command"].as_str().expect("command")
        })
        .collect();
    tried.sort_unstable();
    assert_eq!(tried, ["read_coefficients", "set_dac", "start_acquisition"]);
}

#[tokio::test]
async fn the_one_step_null_brings_an_axis_within_the_null_tolerance() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    let status = ready(&admin).await;
    let (code, _) = admin.post("/api/control/take", json!({})).await;
    assert_eq!(code, 200);
    let dac0 = status["dac"][0].as_i64().expect("dac");
    // Push X about 600 nT off, wait for the filter to settle.
    admin
        .command(json!({"command": "set_dac", "axis": "x", "code": dac0 + 280}))
        .await;
    let settled =
        |s: &Value| s["settling"][0] == false && s["dac_codes"][0].as_i64() == Some(dac0 + 280);
    let deadline = tokio::time::Instant::now() + WAIT;
    loop {
        let (_, state) = admin.get("/api/simulator/state").await;
        if settled(&state) {
            break;
        }
        assert!(
            tokio::time::Instant::now() < deadline,
            "never settled: {state}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let mut live = admin.live().await;
    let _in_flight = live.next_frame(WAIT).await;
    let before = mean_variation(&live.next_frame(WAIT).await.expect("frame"), 0);
    assert!(before.abs() > 400.0, "X reads {before} nT before the null");

    let outcome = admin.command(json!({"command": "null", "axis": "x"})).await;
    assert_eq!(outcome["outcome"], "nulled");
    let k1 = f(&outcome["k1"]);
    let moved =
        outcome["to_code"].as_i64().expect("code") - outcome["from_code"].as_i64().expect("code");
    // DAC ← DAC − round(R / K1), R being the reading the server saw (≈ ours).
    assert!(
        (moved as f64 + before / k1).abs() <= 1.5,
        "moved {moved} codes for {before} nT, K1 {k1}"
    );
    let deadline = tokio::time::Instant::now() + WAIT;
    loop {
        let (_, state) = admin.get("/api/simulator/state").await;
        if state["settling"][0] == false && state["dac_codes"][0] == outcome["to_code"] {
            // Noise-free display: within half a code (|K1|/2 ≈ 1.06 nT) plus the stored K1's
            // 0.05 % error on the step (≈ 0.3 nT).
            let after = f(&state["displayed_nt"][0]);
            assert!(after.abs() < 1.5, "X reads {after} nT after the null");
            break;
        }
        assert!(
            tokio::time::Instant::now() < deadline,
            "never settled after the null: {state}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}
