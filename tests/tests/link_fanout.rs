//! Fifty browsers watching at 10 Hz while a fifty-first has stopped reading: everyone else
//! still gets every frame, in order.

use std::collections::BTreeSet;
use std::time::Duration;

use serde_json::Value;
use taratura_tests::client::LiveClient;
use taratura_tests::server::TaraturaServer;

const WAIT: Duration = Duration::from_secs(20);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_clients_receive_every_frame_while_one_stalls() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    admin
        .wait_status(WAIT, "recording with coefficients known", |s: &Value| {
            s["recording"] == true && !s["coefficients"].is_null()
        })
        .await;
    // The stalled client: connected, never reads a byte.
    let _stalled = LiveClient::connect(&server.base_url, Some(&admin.cookie), None)
        .await
        .expect("stalled client connects");
    let mut clients = Vec::new();
    for _ in 0..50 {
        clients.push(admin.live().await);
    }
    // 60 frames = 6 s at 10 Hz; every client collects the GPS marks it saw.
    let frames = 60;
    let tasks: Vec<_> = clients
        .into_iter()
        .map(|mut client: LiveClient| {
            tokio::spawn(async move {
                let mut marks = Vec::new();
                while marks.len() < frames {
                    match client.next_frame(WAIT).await {
                        Some(frame) => marks.push(frame.time_mark),
                        None => break,
                    }
                }
                marks
            })
        })
        .collect();
    let mut all = Vec::new();
    for task in tasks {
        all.push(task.await.expect("client task"));
    }
    // Each client got `frames` consecutive frames, one second of instrument time apart.
    for (i, marks) in all.iter().enumerate() {
        assert_eq!(marks.len(), frames, "client {i} got {} frames", marks.len());
        for w in marks.windows(2) {
            assert_eq!(
                (w[1] - w[0]).num_seconds(),
                1,
                "client {i} missed a frame at {}",
                w[0]
            );
        }
    }
    // And they all saw the same frames, give or take where each joined.
    let common: BTreeSet<_> = all
        .iter()
        .map(|m| m.iter().copied().collect::<BTreeSet<_>>())
        .reduce(|a, b| a.intersection(&b).copied().collect())
        .unwrap_or_default();
    assert!(
        common.len() >= frames - 5,
        "only {} frames common to all clients",
        common.len()
    );
}
