//! The archive over https (`serve --tls-cert/--tls-key`), through the real binary: an
//! observatory that trusts the archive's certificate with `--archive-ca` delivers to it; one
//! that does not is refused by its own TLS, says why in its outbox, and keeps the items; an
//! archive on a network address without TLS, plain http to a remote archive, and a bad
//! certificate file are refused at start with words that say what to do; a client that opens
//! a connection and never speaks holds nobody else up.

use std::path::Path;
use std::process::Command;

use serde_json::Value;
use taratura_tests::archive::{TokenStore, eventually, token_file};
use taratura_tests::server::{TaraturaServer, taratura_bin};

/// A self-signed certificate for `localhost` and 127.0.0.1, written as cert.pem and key.pem.
fn certificate(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf, Vec<u8>) {
    let certified =
        rcgen::generate_simple_self_signed(vec!["localhost".to_string(), "127.0.0.1".to_string()])
            .expect("a self-signed certificate");
    let cert_pem = certified.cert.pem();
    let cert = dir.join("cert.pem");
    let key = dir.join("key.pem");
    std::fs::write(&cert, &cert_pem).expect("cert.pem");
    std::fs::write(&key, certified.signing_key.serialize_pem()).expect("key.pem");
    (cert, key, cert_pem.into_bytes())
}

/// `taratura serve ARGS` that must refuse to start: its exit status and stderr.
fn refused_start(args: &[&str]) -> String {
    let data = tempfile::tempdir().expect("temp dir");
    let output = Command::new(taratura_bin())
        .arg("serve")
        .arg("--data-dir")
        .arg(data.path())
        .args(args)
        .output()
        .expect("taratura serve");
    assert!(!output.status.success(), "serve {args:?} started");
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// The archive status of `client` once `done` holds for it.
async fn status_until(
    client: &taratura_tests::client::ApiClient,
    what: &str,
    done: impl Fn(&Value) -> bool,
) -> Value {
    eventually(60, what, async || {
        let (_, status) = client.get("/api/archive/status").await;
        done(&status).then_some(status)
    })
    .await
}

#[tokio::test]
async fn the_archive_over_https_trusted_with_archive_ca() {
    let secrets = tempfile::tempdir().expect("temp dir");
    let (cert, key, cert_pem) = certificate(secrets.path());
    let port = taratura_tests::free_port();
    let listen = format!("127.0.0.1:{port}");
    let archive = TaraturaServer::start(&[
        "--archive",
        "--listen",
        &listen,
        "--tls-cert",
        cert.to_str().expect("UTF-8"),
        "--tls-key",
        key.to_str().expect("UTF-8"),
    ])
    .await;
    assert_eq!(archive.base_url, format!("https://{listen}"));
    let central = archive.admin_trusting(&cert_pem).await;

    // A connection that never says a word: the handshake waits in its own task.
    let _silent = std::net::TcpStream::connect(&listen).expect("a silent connection");

    let url = format!("https://localhost:{port}");
    let laq_token = token_file(
        TokenStore::DataDir(archive.data_dir()),
        "LAQ",
        secrets.path(),
    );
    let trusting = TaraturaServer::simulated(
        40.0,
        &[
            "--observatory",
            "LAQ",
            "--archive-url",
            &url,
            "--archive-token-file",
            laq_token.to_str().expect("UTF-8"),
            "--archive-ca",
            cert.to_str().expect("UTF-8"),
        ],
    )
    .await;
    let laq = trusting.admin().await;
    let delivered = status_until(&laq, "LAQ's first set delivered", |s| {
        s["delivered"].as_u64().is_some_and(|d| d >= 1) && s["pending"] == 0
    })
    .await;
    assert_eq!(delivered["url"], url.as_str(), "{delivered}");
    let (code, found) = central.get("/api/instruments").await;
    assert_eq!(code, 200);
    assert_eq!(found[0]["observatory"], "LAQ", "{found}");

    // Without the archive's certificate an observatory's TLS refuses it; the set stays queued.
    let dur_token = token_file(
        TokenStore::DataDir(archive.data_dir()),
        "DUR",
        secrets.path(),
    );
    let distrusting = TaraturaServer::simulated(
        40.0,
        &[
            "--observatory",
            "DUR",
            "--archive-url",
            &url,
            "--archive-token-file",
            dur_token.to_str().expect("UTF-8"),
        ],
    )
    .await;
    let dur = distrusting.admin().await;
    let refused = status_until(&dur, "DUR's refusal", |s| {
        s["pending"].as_u64().is_some_and(|p| p >= 1) && !s["last_error"].is_null()
    })
    .await;
    let words = refused["last_error"].as_str().unwrap_or_default();
    assert!(
        words.contains("cannot be reached") && words.to_lowercase().contains("certificate"),
        "{refused}"
    );
    assert_eq!(refused["delivered"], 0, "{refused}");
    let (_, found) = central.get("/api/instruments?observatory=DUR").await;
    assert_eq!(found, Value::Array(vec![]), "nothing from DUR got through");
}

#[test]
fn an_archive_off_loopback_needs_tls_and_bad_certificates_are_named() {
    let refusal = refused_start(&["--archive", "--listen", "0.0.0.0:0"]);
    assert!(
        refusal.contains("--archive on 0.0.0.0:0 needs --tls-cert and --tls-key"),
        "{refusal}"
    );

    let dir = tempfile::tempdir().expect("temp dir");
    let (_, key, _) = certificate(dir.path());
    let broken = dir.path().join("broken.pem");
    std::fs::write(&broken, "this is not a certificate\n").expect("file");
    let refusal = refused_start(&[
        "--listen",
        "127.0.0.1:0",
        "--tls-cert",
        broken.to_str().expect("UTF-8"),
        "--tls-key",
        key.to_str().expect("UTF-8"),
    ]);
    assert!(
        refusal.contains(&format!(
            "--tls-cert {}: no certificate in it",
            broken.display()
        )),
        "{refusal}"
    );
    let missing = dir.path().join("absent.pem");
    let refusal = refused_start(&[
        "--listen",
        "127.0.0.1:0",
        "--tls-cert",
        dir.path().join("cert.pem").to_str().expect("UTF-8"),
        "--tls-key",
        missing.to_str().expect("UTF-8"),
    ]);
    assert!(
        refusal.contains(&format!("--tls-key {}", missing.display())),
        "{refusal}"
    );
    // A key that is not the certificate's.
    let other = dir.path().join("other");
    std::fs::create_dir(&other).expect("dir");
    let (_, other_key, _) = certificate(&other);
    let refusal = refused_start(&[
        "--listen",
        "127.0.0.1:0",
        "--tls-cert",
        dir.path().join("cert.pem").to_str().expect("UTF-8"),
        "--tls-key",
        other_key.to_str().expect("UTF-8"),
    ]);
    assert!(refusal.contains("does not fit --tls-cert"), "{refusal}");
}

#[test]
fn plain_http_to_a_remote_archive_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let token = dir.path().join("t.token");
    std::fs::write(&token, "ab".repeat(32)).expect("token");
    let refusal = refused_start(&[
        "--listen",
        "127.0.0.1:0",
        "--archive-url",
        "http://192.0.2.10:8025",
        "--archive-token-file",
        token.to_str().expect("UTF-8"),
    ]);
    assert!(
        refusal.contains("the archive is reached over https (plain http only on loopback)"),
        "{refusal}"
    );
}
