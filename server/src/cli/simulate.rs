//! `taratura simulate`: a simulated LEMI-025 and GSM-90 on pseudo-terminals, with a control
//! interface over HTTP, until Ctrl-C.
//!
//! Prints on stdout, one per line, then runs:
//! ```text
//! lemi025 pty: /tmp/taratura-sim-lemi025
//! gsm90 pty: /tmp/taratura-sim-gsm90
//! control: http://127.0.0.1:40123
//! ```
//! The pty paths are stable symlinks to `/dev/pts/N` (they survive a hang-up fault).

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use tokio::signal::unix::{SignalKind, signal};

use crate::simulator::{self, SimConfig, SimulatorHandle, Truth, control_router};

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Truth file (TOML); missing keys take their documented defaults.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Frames per wall-clock second (each still one second of instrument time).
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Address of the control interface (port 0: any free port, printed).
    #[arg(long, default_value = "127.0.0.1:0")]
    pub control: SocketAddr,
    /// Seed of the noise, hand errors and faults.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Folder of the stable pty links (default: the temporary directory).
    #[arg(long)]
    pub link_dir: Option<PathBuf>,
    /// Save the simulated world (coefficients in flash, DACs, acquisition, sensor orientation,
    /// time) to this file and resume from it on the next start.
    #[arg(long)]
    pub state_file: Option<PathBuf>,
    /// Print the truth in use (the defaults, or --truth with its defaults filled in) as TOML
    /// and exit: a starting point for a truth file.
    #[arg(long)]
    pub print_truth: bool,
}

/// The simulator configuration the arguments ask for.
pub fn config_from_args(args: &SimulateArgs) -> anyhow::Result<SimConfig> {
    let truth = match &args.truth {
        Some(path) => Truth::load(path)?,
        None => Truth::default(),
    };
    let mut config = SimConfig {
        truth,
        seed: args.seed,
        rate_hz: args.rate,
        state_file: args.state_file.clone(),
        ..SimConfig::default()
    };
    if let Some(dir) = &args.link_dir {
        config.link_dir = dir.clone();
    }
    Ok(config)
}

/// The lines printed once the simulator runs.
pub fn banner(handle: &SimulatorHandle, control: SocketAddr) -> String {
    format!(
        "lemi025 pty: {}\ngsm90 pty: {}\ncontrol: http://{control}\n",
        handle.lemi_pty_path().display(),
        handle.gsm_pty_path().display()
    )
}

/// The truth as a complete TOML file.
pub fn truth_toml(truth: &Truth) -> anyhow::Result<String> {
    toml::to_string(truth).context("writing the truth as TOML")
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    if args.print_truth {
        let config = config_from_args(&args)?;
        let text = truth_toml(&config.truth)?;
        let mut out = std::io::stdout().lock();
        return out
            .write_all(text.as_bytes())
            .and_then(|()| out.flush())
            .context("writing to stdout");
    }
    crate::serve::init_logging();
    let runtime = tokio::runtime::Runtime::new().context("starting the async runtime")?;
    runtime.block_on(simulate(args, std::io::stdout()))
}

/// Runs the simulator until Ctrl-C (or SIGTERM), printing the banner to `out`.
pub async fn simulate(args: SimulateArgs, mut out: impl Write) -> anyhow::Result<()> {
    let config = config_from_args(&args)?;
    let listener = tokio::net::TcpListener::bind(args.control)
        .await
        .with_context(|| format!("cannot listen on {}", args.control))?;
    let local = listener
        .local_addr()
        .context("reading the control address")?;
    // Registered before the banner: a Ctrl-C right after it must stop the simulator cleanly
    // (removing its links), not kill it. SIGTERM does the same.
    let mut interrupt = signal(SignalKind::interrupt()).context("installing the Ctrl-C handler")?;
    let mut terminate =
        signal(SignalKind::terminate()).context("installing the SIGTERM handler")?;
    let handle = simulator::start(config).await?;
    out.write_all(banner(&handle, local).as_bytes())
        .and_then(|()| out.flush())
        .context("writing to stdout")?;
    axum::serve(listener, control_router(handle.control()))
        .with_graceful_shutdown(async move {
            tokio::select! {
                _ = interrupt.recv() => {}
                _ = terminate.recv() => {}
            }
        })
        .await
        .context("control server failed")?;
    handle.shutdown().await;
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::cli::{Cli, Command};

    fn parse(extra: &[&str]) -> SimulateArgs {
        let mut argv = vec!["taratura", "simulate"];
        argv.extend_from_slice(extra);
        match Cli::try_parse_from(argv).expect("valid arguments").command {
            Command::Simulate(args) => args,
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn defaults_and_options() {
        let config = config_from_args(&parse(&[])).expect("defaults");
        assert_eq!(config.rate_hz, 1.0);
        assert_eq!(config.seed, 1);
        assert_eq!(config.truth, Truth::default());
        assert_eq!(config.state_file, None);
        let dir = tempfile::tempdir().expect("temp dir");
        let truth = dir.path().join("truth.toml");
        std::fs::write(&truth, "[site]\nf_nt = 47123.0\n").expect("write");
        let args = parse(&[
            "--truth",
            truth.to_str().expect("utf-8 path"),
            "--rate",
            "10",
            "--seed",
            "42",
            "--link-dir",
            "/tmp/x",
            "--control",
            "127.0.0.1:9999",
            "--state-file",
            "/tmp/x/state.json",
        ]);
        assert_eq!(args.control.port(), 9999);
        let config = config_from_args(&args).expect("valid");
        assert_eq!(config.truth.site.f_nt, 47_123.0);
        assert_eq!((config.rate_hz, config.seed), (10.0, 42));
        assert_eq!(config.link_dir, PathBuf::from("/tmp/x"));
        assert_eq!(config.state_file, Some(PathBuf::from("/tmp/x/state.json")));
    }

    #[test]
    fn printed_truth_reads_back_identically() {
        let mut truth = Truth::default();
        truth.site.f_nt = 45_000.0;
        let text = truth_toml(&truth).expect("TOML");
        assert!(text.contains("f_nt = 45000.0"), "{text}");
        assert!(text.contains("[instrument.settling]"), "{text}");
        assert_eq!(Truth::from_toml(&text).expect("valid"), truth);
    }

    #[test]
    fn a_bad_truth_file_is_named() {
        let dir = tempfile::tempdir().expect("temp dir");
        let truth = dir.path().join("bad.toml");
        std::fs::write(&truth, "[site]\nf_nt = 0.0\n").expect("write");
        let err = config_from_args(&parse(&["--truth", truth.to_str().expect("utf-8")]))
            .expect_err("F = 0");
        assert_eq!(err.to_string(), "truth: site.f_nt is 0; it must be > 0");
    }

    #[tokio::test]
    async fn banner_names_both_links_and_the_control_address() {
        let dir = tempfile::tempdir().expect("temp dir");
        let config = SimConfig {
            link_dir: dir.path().to_owned(),
            ..SimConfig::default()
        };
        let handle = simulator::start(config).await.expect("simulator");
        let text = banner(&handle, "127.0.0.1:1234".parse().expect("address"));
        let lemi = dir.path().join("taratura-sim-lemi025");
        let gsm = dir.path().join("taratura-sim-gsm90");
        assert_eq!(
            text,
            format!(
                "lemi025 pty: {}\ngsm90 pty: {}\ncontrol: http://127.0.0.1:1234\n",
                lemi.display(),
                gsm.display()
            )
        );
        assert!(
            std::fs::read_link(&lemi)
                .expect("link")
                .starts_with("/dev/pts")
        );
        handle.shutdown().await;
        assert!(std::fs::symlink_metadata(&lemi).is_err(), "link removed");
    }
}
