//! The real `taratura` binary, started on a free port for one test.

use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;

use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};

use crate::workspace_root;

/// The binary under test: `$TARATURA_BIN` (set by `make test` to the release build, the one that
/// embeds the front end), else `target/release/taratura`, else `target/debug/taratura`.
pub fn taratura_bin() -> PathBuf {
    if let Some(path) = std::env::var_os("TARATURA_BIN") {
        return PathBuf::from(path);
    }
    let target = workspace_root().join("target");
    for profile in ["release", "debug"] {
        let candidate = target.join(profile).join("taratura");
        if candidate.exists() {
            return candidate;
        }
    }
    panic!(
        "no taratura binary: build it first (`make build`, or `cargo build -p taratura-server`) \
         or set TARATURA_BIN"
    );
}

/// A running `taratura serve`; killed when dropped.
pub struct TaraturaServer {
    child: Child,
    /// e.g. `http://127.0.0.1:41234`
    pub base_url: String,
}

impl TaraturaServer {
    /// Starts `taratura serve --listen 127.0.0.1:0 <extra>` and waits for its
    /// "listening on" line.
    pub async fn start(extra_args: &[&str]) -> TaraturaServer {
        let bin = taratura_bin();
        let mut child = Command::new(&bin)
            .arg("serve")
            .args(["--listen", "127.0.0.1:0"])
            .args(extra_args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .kill_on_drop(true)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", bin.display()));
        let stdout = child.stdout.take().expect("piped stdout");
        let mut lines = BufReader::new(stdout).lines();
        let wait = async {
            while let Some(line) = lines.next_line().await.expect("reading server stdout") {
                if let Some(url) = line.strip_prefix("taratura listening on ") {
                    return url.trim().to_string();
                }
            }
            panic!("taratura exited before listening");
        };
        let base_url = tokio::time::timeout(Duration::from_secs(30), wait)
            .await
            .expect("taratura did not start listening within 30 s");
        // Keep draining stdout so the server never blocks on a full pipe.
        tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });
        TaraturaServer { child, base_url }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{}", self.base_url, path)
    }

    /// The server's process id (for measuring it).
    pub fn pid(&self) -> Option<u32> {
        self.child.id()
    }
}
