//! `taratura serve`.

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Address and port to listen on.
    #[arg(long, default_value = "127.0.0.1:8025")]
    pub listen: SocketAddr,
    /// Serve the front end from this folder (e.g. `dist`) instead of the bundle embedded in the
    /// binary.
    #[arg(long)]
    pub ui_dir: Option<PathBuf>,
    /// Folder of the server's data: the database `taratura.sqlite` (created on first start).
    #[arg(long, default_value = DEFAULT_DATA_DIR)]
    pub data_dir: PathBuf,
}

/// Default `--data-dir` of `serve` and `user`: `data` in the working folder.
pub const DEFAULT_DATA_DIR: &str = "data";

pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    crate::serve::init_logging();
    let runtime = tokio::runtime::Runtime::new().context("starting the async runtime")?;
    runtime.block_on(crate::serve::serve(
        args.listen,
        args.ui_dir,
        &args.data_dir,
    ))
}
