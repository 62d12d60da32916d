//! A thousand idle connections and a slow-loris client (a request header trickled one byte at a
//! time) held open against the server do not stop a calibration: its reading windows complete,
//! the operator's requests are answered, the live stream goes on.

use std::time::Duration;

use serde_json::json;
use taratura_tests::calibration::{Operator, step_tag};
use taratura_tests::server::TaraturaServer;
use tokio::io::AsyncWriteExt;
use tokio::net::TcpStream;

const RATE: f64 = 40.0;
const IDLE_CONNECTIONS: usize = 1000;

#[tokio::test]
async fn idle_and_slow_clients_do_not_stop_a_calibration() {
    let server = TaraturaServer::simulated(RATE, &[]).await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let address = server
        .base_url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string();

    let mut idle = Vec::with_capacity(IDLE_CONNECTIONS);
    for n in 0..IDLE_CONNECTIONS {
        let stream = TcpStream::connect(&address)
            .await
            .unwrap_or_else(|e| panic!("idle connection {n} to {address}: {e}"));
        idle.push(stream);
    }
    let slow_address = address.clone();
    let slow_loris = tokio::spawn(async move {
        let mut stream = TcpStream::connect(&slow_address)
            .await
            .expect("slow client");
        let header = format!("GET /api/health HTTP/1.1\r\nHost: {slow_address}\r\nX-Slow: ");
        for byte in header.bytes().chain(std::iter::repeat(b'a')) {
            if stream.write_all(&[byte]).await.is_err() {
                // The server may close a client that never finishes its header: that is fine.
                return;
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    });

    let mut live = admin.live().await;
    let (mut op, _) = Operator::start(
        &admin,
        json!({"check_field_before_start": false, "comparison": false}),
    )
    .await;
    // The first axis' parallel position, measured whole: mount, null, the reading window.
    let view = op
        .run_until(|view| {
            step_tag(view) == "align" && view["step"]["id"]["position"] == "antiparallel"
        })
        .await;
    assert_eq!(view["status"], "active", "{}", view["step"]);
    assert_eq!(step_tag(&view), "align", "{}", view["step"]);
    let events = view["events"].as_array().map_or(0, Vec::len);
    assert!(
        events >= 3,
        "only {events} events recorded: {}",
        view["events"]
    );
    assert!(
        live.next_frame(Duration::from_secs(10)).await.is_some(),
        "the live stream stopped"
    );
    let (code, health) = admin.get("/api/health").await;
    assert_eq!(code, 200, "{health}");

    // The idle connections are still open: the server did not shed them to cope.
    let mut still_open = 0;
    for stream in &idle {
        let mut byte = [0u8; 1];
        match stream.try_read(&mut byte) {
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => still_open += 1,
            _ => {}
        }
    }
    assert_eq!(
        still_open, IDLE_CONNECTIONS,
        "idle connections closed by the server"
    );
    slow_loris.abort();
}
