//! Shared server state, passed to every handler in an `Arc`.

use std::path::PathBuf;
use std::sync::Arc;

use crate::auth::ControlLock;
use crate::live::LiveHub;
use crate::reference::ReferenceStore;
use crate::storage::{SqliteStorage, Storage};

/// Everything a request handler may need.
pub struct AppState {
    /// Serve the front end from this folder instead of the bundle embedded in the binary
    /// (development with `trunk build --watch`).
    pub ui_dir: Option<PathBuf>,
    /// Users, sessions, audit trail, coefficient snapshots.
    pub storage: Arc<dyn Storage>,
    /// Which operator may change the instrument right now.
    pub control: ControlLock,
    /// The live stream to the browsers.
    pub live: LiveHub,
    /// Origins besides the server's own that may open the live WebSocket (e.g. `trunk serve`).
    pub allowed_origins: Vec<String>,
    /// Total-field readings of the reference magnetometer (serial, uploaded, typed in).
    pub reference: Arc<ReferenceStore>,
}

impl AppState {
    pub fn new(ui_dir: Option<PathBuf>, storage: Arc<dyn Storage>) -> Arc<Self> {
        Arc::new(Self::build(ui_dir, storage))
    }

    /// The state before it is shared, for `serve` to attach the instrument and the rest.
    pub fn build(ui_dir: Option<PathBuf>, storage: Arc<dyn Storage>) -> Self {
        Self {
            ui_dir,
            storage,
            control: ControlLock::default(),
            live: LiveHub::default(),
            allowed_origins: Vec::new(),
            reference: Arc::new(ReferenceStore::default()),
        }
    }

    /// What a newly connected live client receives first.
    pub fn live_hello(&self) -> Vec<Arc<str>> {
        Vec::new()
    }

    /// State on a fresh in-memory database, no UI folder (tests).
    ///
    /// # Panics
    /// If SQLite cannot open an in-memory database.
    pub async fn for_tests() -> Arc<Self> {
        let storage = SqliteStorage::in_memory()
            .await
            .expect("an in-memory SQLite database");
        Self::new(None, Arc::new(storage))
    }
}

impl std::fmt::Debug for AppState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AppState")
            .field("ui_dir", &self.ui_dir)
            .field("control", &self.control)
            .finish_non_exhaustive()
    }
}
