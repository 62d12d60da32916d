//! `taratura serve`.

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use taratura_shared::reference::ReferenceInstrument;

#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Address and port to listen on.
    #[arg(long, default_value = "127.0.0.1:8025")]
    pub listen: SocketAddr,
    /// Serve the front end from this folder (e.g. `dist`) instead of the bundle embedded in the
    /// binary.
    #[arg(long)]
    pub ui_dir: Option<PathBuf>,
    /// Folder of the server's data: the database `taratura.sqlite` (created on first start) and
    /// the LemiBin recordings under `recordings/`.
    #[arg(long, default_value = DEFAULT_DATA_DIR)]
    pub data_dir: PathBuf,
    /// Serial port of the LEMI-025, e.g. `/dev/ttyUSB0`.
    #[arg(long, conflicts_with = "simulate")]
    pub port: Option<String>,
    /// Baud rate of the LEMI-025 port.
    #[arg(long, default_value_t = 57_600)]
    pub baud: u32,
    /// Serial port of the reference magnetometer (GSM-90 or GSM-19 ASCII output).
    #[arg(long, conflicts_with = "simulate")]
    pub reference_port: Option<String>,
    /// Baud rate of the reference magnetometer.
    #[arg(long, default_value_t = 115_200)]
    pub reference_baud: u32,
    /// Which reference magnetometer: gsm90 or gsm19 (detected per line when not given).
    #[arg(long, value_parser = parse_reference_instrument)]
    pub reference_model: Option<ReferenceInstrument>,
    /// Run the built-in simulated LEMI-025 and GSM-90 on pseudo-terminals and use them as the
    /// instruments (their control API is mounted under `/api/simulator`).
    #[arg(long)]
    pub simulate: bool,
    /// Simulator truth (TOML); the documented defaults otherwise.
    #[arg(long, requires = "simulate")]
    pub sim_truth: Option<PathBuf>,
    /// Simulated frames per second of wall time (1 is real time).
    #[arg(long, default_value_t = 1.0, requires = "simulate")]
    pub sim_rate: f64,
    /// Seed of the simulator's noise.
    #[arg(long, requires = "simulate")]
    pub sim_seed: Option<u64>,
    /// Sensor id in the LemiBin recordings' names and header (MARTAS style).
    #[arg(long, default_value = "LEMI025_1_0001")]
    pub sensor_id: String,
    /// Do not record the raw stream as LemiBin files.
    #[arg(long)]
    pub no_record: bool,
    /// Another origin whose pages may act on this server with the user's cookie — open the
    /// live WebSocket and send requests that change something — e.g. `http://127.0.0.1:8080`
    /// for `trunk serve`; repeatable. Any other foreign origin is refused.
    #[arg(long = "allow-origin")]
    pub allowed_origins: Vec<String>,
    /// IAGA code of the observatory this server is at (e.g. `LAQ`): recorded with every
    /// coefficient set and session. Kept in the database: later starts need not repeat it.
    #[arg(long, value_parser = parse_observatory_code)]
    pub observatory: Option<String>,
    /// The observatory's name (with `--observatory`; the code otherwise).
    #[arg(long, requires = "observatory")]
    pub observatory_name: Option<String>,
    /// The observatory's geographic latitude and longitude in degrees, and elevation in m.
    #[arg(long, requires = "observatory", allow_hyphen_values = true)]
    pub observatory_latitude: Option<f64>,
    #[arg(long, requires = "observatory", allow_hyphen_values = true)]
    pub observatory_longitude: Option<f64>,
    #[arg(long, requires = "observatory", allow_hyphen_values = true)]
    pub observatory_elevation: Option<f64>,
    /// The database: `sqlite:PATH` or `postgres://…` (the shared archive's); by default
    /// `taratura.sqlite` in `--data-dir`.
    #[arg(long, value_parser = crate::storage::connect::DatabaseUrl::parse)]
    pub database: Option<crate::storage::connect::DatabaseUrl>,
    /// Be the shared archive: take the observatories' pushes at `/api/archive/items` (each
    /// with its token, `taratura archive token add`). It answers only over TLS
    /// (`--tls-cert`/`--tls-key`) or on a loopback address.
    #[arg(long, conflicts_with_all = ["archive_url", "simulate", "port"])]
    pub archive: bool,
    /// The shared archive this server pushes every coefficient set and finished session to.
    #[arg(long, requires = "archive_token_file")]
    pub archive_url: Option<String>,
    /// The file holding this observatory's archive token (one line).
    #[arg(long, requires = "archive_url")]
    pub archive_token_file: Option<PathBuf>,
    /// A CA certificate (PEM) to trust for the archive's https, besides the system's.
    #[arg(long, requires = "archive_url")]
    pub archive_ca: Option<PathBuf>,
    /// Serve https with this certificate chain (PEM, the server's certificate first).
    #[arg(long, requires = "tls_key")]
    pub tls_cert: Option<PathBuf>,
    /// The private key of `--tls-cert` (PEM: PKCS#8, PKCS#1 or SEC1).
    #[arg(long, requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
}

fn parse_observatory_code(s: &str) -> Result<String, String> {
    if taratura_shared::api::Observatory::valid_code(s) {
        Ok(s.to_string())
    } else {
        Err(format!(
            "{s:?} is not an IAGA code: three upper-case letters or digits, e.g. LAQ"
        ))
    }
}

/// Default `--data-dir` of `serve` and `user`: `data` in the working folder.
pub const DEFAULT_DATA_DIR: &str = "data";

fn parse_reference_instrument(s: &str) -> Result<ReferenceInstrument, String> {
    match s.to_ascii_lowercase().replace('-', "").as_str() {
        "gsm90" => Ok(ReferenceInstrument::Gsm90),
        "gsm19" => Ok(ReferenceInstrument::Gsm19),
        other => Err(format!(
            "unknown reference magnetometer {other:?}: expected gsm90 or gsm19"
        )),
    }
}

pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    crate::serve::init_logging();
    let runtime = tokio::runtime::Runtime::new().context("starting the async runtime")?;
    runtime.block_on(crate::serve::serve(args))
}
