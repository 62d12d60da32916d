//! The archive's test helpers: archive tokens made with the real CLI, and waiting for the
//! outbox to reach a state.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde_json::Value;

use crate::server::taratura_bin;

/// Where `taratura archive token` finds the archive's database.
#[derive(Debug, Clone, Copy)]
pub enum TokenStore<'a> {
    /// The SQLite file in a server's data folder.
    DataDir(&'a Path),
    /// A database URL (`postgres://…`).
    Database(&'a str),
}

/// `taratura archive token ARGS` (`add NAME`, `list`, `revoke NAME`): its JSON; panics with
/// its stderr when it fails.
pub fn token_cli(store: TokenStore<'_>, args: &[&str]) -> Value {
    let mut command = std::process::Command::new(taratura_bin());
    command.args(["archive", "token"]).args(args);
    match store {
        TokenStore::DataDir(dir) => command.arg("--data-dir").arg(dir),
        TokenStore::Database(url) => command.args(["--database", url]),
    };
    let output = command.output().expect("taratura archive token runs");
    assert!(
        output.status.success(),
        "archive token {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("JSON on stdout")
}

/// Issues a token for observatory `name` and writes it to `dir/NAME.token`, the file
/// `--archive-token-file` takes.
pub fn token_file(store: TokenStore<'_>, name: &str, dir: &Path) -> PathBuf {
    let issued = token_cli(store, &["add", name]);
    let file = dir.join(format!("{name}.token"));
    std::fs::write(&file, issued["token"].as_str().expect("a token")).expect("token file");
    file
}

/// Polls `check` until it answers a value, or panics naming `what` after `seconds`.
pub async fn eventually(
    seconds: u64,
    what: &str,
    mut check: impl AsyncFnMut() -> Option<Value>,
) -> Value {
    let deadline = std::time::Instant::now() + Duration::from_secs(seconds);
    loop {
        if let Some(value) = check().await {
            return value;
        }
        assert!(std::time::Instant::now() < deadline, "never: {what}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}
