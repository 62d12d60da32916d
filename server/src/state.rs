//! Shared server state, passed to every handler in an `Arc`.

use std::path::PathBuf;
use std::sync::Arc;

use crate::reference::ReferenceStore;

/// Everything a request handler may need.
#[derive(Debug, Default)]
pub struct AppState {
    /// Serve the front end from this folder instead of the bundle embedded in the binary
    /// (development with `trunk build --watch`).
    pub ui_dir: Option<PathBuf>,
    /// Recent readings of the reference magnetometer, from every source.
    pub reference: Arc<ReferenceStore>,
}

impl AppState {
    pub fn new(ui_dir: Option<PathBuf>) -> Arc<Self> {
        Arc::new(Self {
            ui_dir,
            reference: Arc::default(),
        })
    }
}
