//! `taratura serve` as a deployed binary: API and front end over real HTTP.

use taratura_shared::api::k1_check_value;
use taratura_tests::server::{TaraturaServer, taratura_bin};

#[tokio::test]
async fn health_over_http_reports_the_shared_value() {
    let server = TaraturaServer::start(&[]).await;
    let health: serde_json::Value = reqwest::get(server.url("/api/health"))
        .await
        .expect("GET /api/health")
        .json()
        .await
        .expect("JSON body");
    assert_eq!(health["status"], "ok");
    assert_eq!(
        health["k1_check_nt_per_code"].as_f64(),
        Some(k1_check_value())
    );
}

#[tokio::test]
async fn the_release_binary_serves_the_embedded_front_end() {
    let server = TaraturaServer::start(&[]).await;
    let response = reqwest::get(server.url("/calibrate"))
        .await
        .expect("GET /calibrate");
    assert_eq!(response.status(), 200);
    let page = response.text().await.expect("body");
    assert!(page.contains("<title>Taratura</title>"), "page: {page}");
    // Trunk's loader references the hashed wasm bundle; it must be served with the wasm type.
    let wasm = page
        .split(['"', '\''])
        .find(|s| s.ends_with(".wasm"))
        .unwrap_or_else(|| panic!("no .wasm referenced in {page}"));
    let wasm_url = server.url(&format!("/{}", wasm.trim_start_matches('/')));
    let response = reqwest::get(&wasm_url).await.expect("GET wasm");
    assert_eq!(response.status(), 200, "{wasm_url}");
    assert_eq!(response.headers()["content-type"], "application/wasm");
    let bytes = response.bytes().await.expect("wasm body");
    assert_eq!(&bytes[..4], b"\0asm");
}

#[test]
fn a_bad_listen_address_is_a_one_line_error() {
    let out = std::process::Command::new(taratura_bin())
        .args(["serve", "--listen", "not-an-address"])
        .output()
        .expect("run taratura");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--listen"), "stderr: {stderr}");
}
