//! Shared server state, passed to every handler in an `Arc`.

use std::path::PathBuf;
use std::sync::Arc;

use crate::live::LiveHub;

/// Everything a request handler may need.
#[derive(Debug, Default)]
pub struct AppState {
    /// Serve the front end from this folder instead of the bundle embedded in the binary
    /// (development with `trunk build --watch`).
    pub ui_dir: Option<PathBuf>,
    /// The live stream to the browsers.
    pub live: LiveHub,
    /// Origins besides the server's own that may open the live WebSocket (e.g. `trunk serve`).
    pub allowed_origins: Vec<String>,
}

impl AppState {
    pub fn new(ui_dir: Option<PathBuf>) -> Arc<Self> {
        Arc::new(Self {
            ui_dir,
            ..Self::default()
        })
    }

    /// What a newly connected live client receives first.
    pub fn live_hello(&self) -> Vec<Arc<str>> {
        Vec::new()
    }
}
