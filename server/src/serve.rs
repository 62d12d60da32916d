//! Binding the socket and running the HTTP server until Ctrl-C.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use tracing_subscriber::EnvFilter;

use crate::auth::{ensure_first_operator, first_operator_notice};
use crate::storage::{DATABASE_FILE, SqliteStorage, Storage};
use crate::{AppState, app};

/// Structured logs on stderr; `RUST_LOG` overrides the default level.
pub fn init_logging() {
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new("info,tower_http=info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

/// Opens the database in `data_dir` (creating an operator on first start), then serves until
/// Ctrl-C.
pub async fn serve(
    listen: SocketAddr,
    ui_dir: Option<PathBuf>,
    data_dir: &Path,
) -> anyhow::Result<()> {
    let storage = open_storage(data_dir).await?;
    let listener = tokio::net::TcpListener::bind(listen)
        .await
        .with_context(|| format!("cannot listen on {listen}"))?;
    let local = listener.local_addr().context("reading the bound address")?;
    tracing::info!(version = env!("CARGO_PKG_VERSION"), %local, "taratura listening");
    // One line on stdout that scripts and tests can wait for.
    println!("taratura listening on http://{local}");
    axum::serve(listener, app(AppState::new(ui_dir, storage)))
        .with_graceful_shutdown(async {
            let _ = tokio::signal::ctrl_c().await;
            tracing::info!("shutting down");
        })
        .await
        .context("HTTP server failed")
}

/// The database `<data_dir>/taratura.sqlite`; on first start prints the generated operator
/// password once on stdout.
async fn open_storage(data_dir: &Path) -> anyhow::Result<Arc<dyn Storage>> {
    let path = data_dir.join(DATABASE_FILE);
    let storage = SqliteStorage::open(&path).await?;
    tracing::info!(database = %path.display(), "storage open");
    if let Some((name, password)) = ensure_first_operator(&storage).await? {
        println!("{}", first_operator_notice(&name, &password));
    }
    Ok(Arc::new(storage))
}
