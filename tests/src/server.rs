//! The real `taratura` binary, started on a free port with its own data folder for one test.

use std::path::{Path, PathBuf};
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

/// A running `taratura serve`; killed when dropped, its data folder removed with it.
pub struct TaraturaServer {
    child: Child,
    /// e.g. `http://127.0.0.1:41234`
    pub base_url: String,
    /// The password of `admin`, printed once on first start.
    pub admin_password: String,
    /// What `serve --simulate` printed as the simulated instruments' ports.
    pub simulated_lemi: Option<String>,
    pub simulated_gsm: Option<String>,
    data_dir: tempfile::TempDir,
    /// The arguments after `--data-dir`, to start it again the same way.
    args: Vec<String>,
}

impl TaraturaServer {
    /// Starts `taratura serve --listen 127.0.0.1:0 --data-dir <temp> <extra>` and waits for its
    /// "listening on" line.
    pub async fn start(extra_args: &[&str]) -> TaraturaServer {
        let data_dir = tempfile::tempdir().expect("a temporary data folder");
        let args: Vec<String> = extra_args.iter().map(|a| a.to_string()).collect();
        Self::start_in(data_dir, args, None).await
    }

    /// The built-in simulator at `rate` frames per second, with a fixed seed.
    pub async fn simulated(rate: f64, extra_args: &[&str]) -> TaraturaServer {
        let rate = rate.to_string();
        let mut args = vec!["--simulate", "--sim-rate", rate.as_str(), "--sim-seed", "7"];
        args.extend_from_slice(extra_args);
        Self::start(&args).await
    }

    /// Kills the server with SIGKILL (a crash: no shutdown of any kind) and waits for it.
    pub async fn kill9(&mut self) {
        self.child.start_kill().expect("SIGKILL");
        let _ = self.child.wait().await;
    }

    /// Starts the server again on the same data folder with the same arguments (after
    /// [`Self::kill9`] or [`Self::terminate`]).
    pub async fn restart(self) -> TaraturaServer {
        let TaraturaServer {
            data_dir,
            args,
            admin_password,
            ..
        } = self;
        Self::start_in(data_dir, args, Some(admin_password)).await
    }

    async fn start_in(
        data_dir: tempfile::TempDir,
        args: Vec<String>,
        known_password: Option<String>,
    ) -> TaraturaServer {
        // Any reqwest client a test makes to talk to it needs rustls' provider chosen.
        crate::install_crypto_provider();
        let extra_args = &args;
        let bin = taratura_bin();
        // A free port unless the caller chose one (to reach it again after a restart).
        let listen: &[&str] = if args.iter().any(|a| a == "--listen") {
            &[]
        } else {
            &["--listen", "127.0.0.1:0"]
        };
        let mut child = Command::new(&bin)
            .arg("serve")
            .args(listen)
            .arg("--data-dir")
            .arg(data_dir.path())
            .args(extra_args)
            .env(
                "RUST_LOG",
                std::env::var("RUST_LOG").unwrap_or_else(|_| "warn".into()),
            )
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .kill_on_drop(true)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", bin.display()));
        let stdout = child.stdout.take().expect("piped stdout");
        let mut lines = BufReader::new(stdout).lines();
        let mut admin_password = known_password.unwrap_or_default();
        let mut simulated_lemi = None;
        let mut simulated_gsm = None;
        let wait = async {
            while let Some(line) = lines.next_line().await.expect("reading server stdout") {
                if let Some(rest) =
                    line.strip_prefix("first start: created operator 'admin' with password ")
                {
                    admin_password = rest
                        .split_whitespace()
                        .next()
                        .unwrap_or_default()
                        .to_string();
                } else if let Some(port) = line.strip_prefix("simulated lemi025 on ") {
                    simulated_lemi = Some(port.trim().to_string());
                } else if let Some(port) = line.strip_prefix("simulated gsm90 on ") {
                    simulated_gsm = Some(port.trim().to_string());
                } else if let Some(url) = line.strip_prefix("taratura listening on ") {
                    return url.trim().to_string();
                }
            }
            panic!("taratura exited before listening");
        };
        let base_url = tokio::time::timeout(Duration::from_secs(30), wait)
            .await
            .expect("taratura did not start listening within 30 s");
        assert!(
            !admin_password.is_empty(),
            "no first-start password was printed"
        );
        // Keep draining stdout so the server never blocks on a full pipe.
        tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });
        TaraturaServer {
            child,
            base_url,
            admin_password,
            simulated_lemi,
            simulated_gsm,
            data_dir,
            args,
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{}", self.base_url, path)
    }

    /// `ws://…/api/live`
    pub fn live_url(&self) -> String {
        format!("{}/api/live", self.base_url.replacen("http://", "ws://", 1))
    }

    pub fn data_dir(&self) -> &Path {
        self.data_dir.path()
    }

    /// Stops the server the way a service manager does (SIGTERM) and waits for it to exit;
    /// its data folder stays until the value is dropped, so a test can inspect what it left.
    pub async fn terminate(&mut self) -> std::process::ExitStatus {
        let pid = self.child.id().expect("the server is still running");
        let pid = nix::unistd::Pid::from_raw(i32::try_from(pid).expect("a pid fits in i32"));
        nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM).expect("send SIGTERM");
        tokio::time::timeout(Duration::from_secs(10), self.child.wait())
            .await
            .expect("taratura did not exit within 10 s of SIGTERM")
            .expect("waiting for taratura")
    }

    /// The server's process id (for measuring it).
    pub fn pid(&self) -> Option<u32> {
        self.child.id()
    }

    /// A client logged in as `admin` (an operator).
    pub async fn admin(&self) -> crate::client::ApiClient {
        crate::client::ApiClient::login(&self.base_url, "admin", &self.admin_password).await
    }

    /// [`Self::admin`] over https, trusting the certificate `ca_pem` the server was given.
    pub async fn admin_trusting(&self, ca_pem: &[u8]) -> crate::client::ApiClient {
        crate::client::ApiClient::login_trusting(
            &self.base_url,
            "admin",
            &self.admin_password,
            Some(ca_pem),
        )
        .await
    }

    /// Creates a user with the real CLI on this server's database (it is shared with the
    /// running server: SQLite in WAL mode).
    pub fn add_user(&self, name: &str, role: &str, password: &str) {
        use std::io::Write;
        let mut child = std::process::Command::new(taratura_bin())
            .args([
                "user",
                "add",
                name,
                "--role",
                role,
                "--password-stdin",
                "--data-dir",
            ])
            .arg(self.data_dir())
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("run taratura user add");
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(format!("{password}\n").as_bytes())
            .expect("write password");
        let status = child.wait().expect("taratura user add");
        assert!(status.success(), "taratura user add {name} failed");
    }
}
