//! Helpers for the black-box tests: start the real `taratura` binary and drive a real browser.

pub mod archive;
pub mod browser;
pub mod calibration;
pub mod client;
pub mod magpy;
pub mod pages;
pub mod postgres;
pub mod python;
pub mod server;

use std::path::PathBuf;

/// Chooses rustls' crypto provider for this test process: two are compiled in (fantoccini's
/// aws-lc-rs, and whatever else a dependency enables), and the WebDriver client's and reqwest's
/// TLS need one chosen. Installing twice is refused, harmlessly.
pub fn install_crypto_provider() {
    let _ = rustls::crypto::aws_lc_rs::default_provider().install_default();
}

/// The workspace root (the folder with the top-level `Cargo.toml`).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Where failing tests leave screenshots and logs: `target/test-artifacts/<name>/`.
pub fn artifacts_dir(test_name: &str) -> PathBuf {
    let dir = workspace_root()
        .join("target")
        .join("test-artifacts")
        .join(test_name);
    let _ = std::fs::create_dir_all(&dir);
    dir
}

/// A free TCP port on loopback (bound and released; good enough for tests that start a
/// program on it right away).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("no free port on 127.0.0.1")
}
