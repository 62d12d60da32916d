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

    // The interface's texts, which the page fetches (frontend/src/i18n.rs): the catalogue of
    // every language, as JSON, the same as in the repository, whatever version it is asked as.
    let root = taratura_tests::workspace_root()
        .join("frontend")
        .join("i18n");
    let mut served = 0;
    for file in std::fs::read_dir(&root).expect("frontend/i18n") {
        let file = file.expect("an entry").path();
        let name = file.file_name().expect("a name").to_string_lossy();
        let url = server.url(&format!("/i18n/{name}?v=0123456789abcdef"));
        let response = reqwest::get(&url).await.expect("GET a catalogue");
        assert_eq!(response.status(), 200, "{url}");
        assert_eq!(
            response.headers()["content-type"],
            "application/json",
            "{url}"
        );
        let text = response.text().await.expect("a catalogue's body");
        let expected = std::fs::read_to_string(&file).expect("the file");
        assert_eq!(text, expected, "{url}");
        served += 1;
    }
    assert!(served >= 2, "{served} catalogue files served");
}

/// What a hostile page could use is closed: the app's page allows exactly its own inline loader
/// (by hash) and the wasm, nothing inline beyond it, no framing; and a state-changing request
/// sent from another site's page is refused by the running server.
#[tokio::test]
async fn the_page_has_a_strict_policy_and_foreign_pages_cannot_write() {
    use base64::Engine as _;
    use sha2::Digest as _;

    let server = TaraturaServer::start(&[]).await;
    let response = reqwest::get(server.url("/")).await.expect("GET /");
    let headers = response.headers().clone();
    let page = response.text().await.expect("body");
    let policy = headers["content-security-policy"]
        .to_str()
        .expect("ascii policy")
        .to_string();
    assert_eq!(headers["x-content-type-options"], "nosniff");
    assert!(policy.contains("frame-ancestors 'none'"), "{policy}");
    assert!(policy.contains("'wasm-unsafe-eval'"), "{policy}");
    let script_src = policy
        .split(';')
        .map(str::trim)
        .find(|d| d.starts_with("script-src "))
        .unwrap_or_else(|| panic!("no script-src in {policy}"));
    assert!(!script_src.contains("'unsafe-inline'"), "{policy}");
    assert!(!policy.contains("'unsafe-eval'"), "{policy}");
    // Trunk's loader: the one inline module script of the page.
    let inline: Vec<&str> = page
        .split("<script")
        .skip(1)
        .filter(|tag| !tag[..tag.find('>').unwrap_or(0)].contains("src="))
        .filter_map(|tag| {
            let body = &tag[tag.find('>')? + 1..];
            Some(&body[..body.find("</script>")?])
        })
        .collect();
    assert_eq!(inline.len(), 1, "inline scripts: {inline:?}");
    let hash = base64::engine::general_purpose::STANDARD.encode(sha2::Sha256::digest(inline[0]));
    assert!(
        policy.contains(&format!("'sha256-{hash}'")),
        "the policy {policy} does not name the loader's hash {hash}"
    );

    let refused = reqwest::Client::new()
        .post(server.url("/api/login"))
        .header("origin", "http://evil.example")
        .json(&serde_json::json!({"name": "admin", "password": "whatever-it-is"}))
        .send()
        .await
        .expect("POST /api/login");
    assert_eq!(refused.status(), 403);
    let body: serde_json::Value = refused.json().await.expect("an error body");
    let words = body["error"].as_str().unwrap_or_default();
    assert!(words.contains("http://evil.example"), "{body}");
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
