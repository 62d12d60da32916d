//! A damaged or interrupted serial line: corrupt bytes are resynchronised over and cost only
//! the frames they hit; a pty closed and reopened is reconnected within 2 s.

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use taratura_tests::client::ApiClient;
use taratura_tests::server::TaraturaServer;

const WAIT: Duration = Duration::from_secs(20);

async fn ready(admin: &ApiClient) -> Value {
    admin
        .wait_status(WAIT, "recording with coefficients known", |s| {
            s["recording"] == true && !s["coefficients"].is_null()
        })
        .await
}

#[tokio::test]
async fn corrupt_bytes_resync_and_cost_only_the_frames_they_hit() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    ready(&admin).await;
    let mut live = admin.live().await;
    let first = live.next_frame(WAIT).await.expect("frame");
    let resyncs_before = first.counters.resyncs;

    // 10 flipped bytes land inside one frame.
    let (code, state) = admin
        .post(
            "/api/simulator/fault",
            json!({"kind": "corrupt", "bytes": 10}),
        )
        .await;
    assert_eq!(code, 200, "{state}");
    let mut marks = vec![first.time_mark];
    let mut last = first;
    for _ in 0..30 {
        last = live
            .next_frame(WAIT)
            .await
            .expect("frames continue after the corruption");
        marks.push(last.time_mark);
    }
    let (_, state) = admin.get("/api/simulator/state").await;
    assert!(
        state["faults"]["counters"]["corrupted_bytes"]
            .as_u64()
            .unwrap_or(0)
            >= 10,
        "{state}"
    );
    // Each frame's GPS mark is one second after the previous one; count the ones that never came.
    let missing: i64 = marks
        .windows(2)
        .map(|w| (w[1] - w[0]).num_seconds() - 1)
        .sum();
    assert!(
        last.counters.resyncs > resyncs_before,
        "the decoder resynchronised"
    );
    assert!(
        last.counters.skipped_bytes >= 153,
        "the hit frame was skipped"
    );
    assert!(
        (1..=2).contains(&missing),
        "{missing} frames lost; 10 bytes can hit at most 2 frames"
    );
}

#[tokio::test]
async fn a_closed_and_reopened_pty_is_reconnected_within_two_seconds() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    ready(&admin).await;
    // The simulator closes its pty for 0.5 s and opens a new one behind the same path.
    let (code, state) = admin
        .post(
            "/api/simulator/fault",
            json!({"kind": "hang_up", "seconds": 0.5}),
        )
        .await;
    assert_eq!(code, 200, "{state}");
    let start = Instant::now();
    admin
        .wait_status(WAIT, "the link to notice the hang-up", |s| {
            s["link"]["state"] != "connected"
        })
        .await;
    let lost = Instant::now();
    let status = admin
        .wait_status(WAIT, "the link to reconnect", |s| {
            s["link"]["state"] == "connected" && s["recording"] == true
        })
        .await;
    let back = Instant::now();
    // Down for the 0.5 s of the hang-up; the reconnection itself must take less than 2 s.
    let outage = back - lost;
    assert!(
        outage < Duration::from_millis(2500),
        "reconnected {outage:?} after the loss"
    );
    assert!(back - start < Duration::from_secs(4), "{:?}", back - start);
    let gaps = status["gaps"].as_array().expect("gaps");
    assert!(
        gaps.iter().any(|g| !g["to"].is_null()),
        "a closed gap is recorded: {gaps:?}"
    );
    let mut live = admin.live().await;
    assert!(live.next_frame(WAIT).await.is_some(), "frames flow again");
}
