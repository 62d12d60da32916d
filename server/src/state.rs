//! Shared server state, passed to every handler in an `Arc`.

use std::path::PathBuf;
use std::sync::Arc;

use std::sync::RwLock;

use taratura_shared::api::LiveMessage;
use taratura_shared::settings::Tolerances;

use crate::auth::{ControlLock, LoginThrottle};
use crate::error::ApiError;
use crate::instrument::{InstrumentHandle, ReceivedFrame};
use crate::live::LiveHub;
use crate::reference::ReferenceStore;
use crate::storage::{SqliteStorage, Storage};

/// Everything a request handler may need.
pub struct AppState {
    /// Serve the front end from this folder instead of the bundle embedded in the binary
    /// (development with `trunk build --watch`).
    pub ui_dir: Option<PathBuf>,
    /// Everything kept across restarts (users and logins, the audit trail, coefficients,
    /// calibrations, the history, the archive and its outbox), on SQLite or PostgreSQL.
    pub storage: Arc<dyn Storage>,
    /// Which operator may change the instrument right now.
    pub control: ControlLock,
    /// The live stream to the browsers.
    pub live: LiveHub,
    /// Origins besides the server's own whose pages may open the live WebSocket and send
    /// state-changing requests (e.g. `trunk serve`; see `guard`).
    pub allowed_origins: Vec<String>,
    /// Total-field readings of the reference magnetometer (serial, uploaded, typed in).
    pub reference: Arc<ReferenceStore>,
    /// The LEMI-025, when the server has one (a serial port or the built-in simulator).
    pub instrument: Option<InstrumentHandle>,
    /// The newest frame, for commands that act on the current reading (the one-step null).
    pub latest_frame: RwLock<Option<Arc<ReceivedFrame>>>,
    /// The procedure's tolerances (the report's defaults).
    pub tolerances: Tolerances,
    /// Failed logins per name, to slow down password guessing.
    pub login_throttle: LoginThrottle,
    /// The LemiBin recorder's health, when the raw stream is recorded.
    pub recording: Option<tokio::sync::watch::Receiver<taratura_shared::api::RecordingStatus>>,
    /// Where the LemiBin day files are written, when the raw stream is recorded.
    pub recordings_dir: Option<PathBuf>,
    /// The calibration sessions running on this server.
    pub calibrations: crate::calibration::Calibrations,
    /// This server's observatory and the instrument's identity, for its history.
    pub history: crate::history::History,
    /// The shared archive this server pushes its history to, if any.
    pub archive: Option<crate::archive::ArchiveLink>,
    /// Served over TLS: the session cookie is then marked `Secure`.
    pub https: bool,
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
            instrument: None,
            latest_frame: RwLock::new(None),
            tolerances: Tolerances::default(),
            login_throttle: LoginThrottle::default(),
            recording: None,
            recordings_dir: None,
            calibrations: Default::default(),
            history: Default::default(),
            archive: None,
            https: false,
        }
    }

    /// What a newly connected live client receives first: the instrument's status, so a new
    /// page shows the state at once instead of waiting for the next change.
    pub fn live_hello(&self) -> Vec<Arc<str>> {
        self.instrument
            .iter()
            .filter_map(|i| serde_json::to_string(&LiveMessage::Status(Box::new(i.status()))).ok())
            .map(Arc::from)
            .collect()
    }

    /// The instrument, or 503 when this server has none.
    pub fn instrument(&self) -> Result<&InstrumentHandle, ApiError> {
        self.instrument.as_ref().ok_or_else(|| {
            ApiError::Unavailable("no instrument is configured on this server".into())
        })
    }

    pub fn latest_frame(&self) -> Option<Arc<ReceivedFrame>> {
        self.latest_frame.read().ok().and_then(|f| f.clone())
    }

    pub fn set_latest_frame(&self, frame: Arc<ReceivedFrame>) {
        if let Ok(mut latest) = self.latest_frame.write() {
            *latest = Some(frame);
        }
    }

    /// Shows the control holder in the instrument status, for every browser to see.
    pub fn publish_controller(&self) {
        if let Some(instrument) = &self.instrument {
            instrument.set_controller(self.control.holder());
        }
    }

    /// State on a fresh in-memory database, no UI folder (tests). Its reference store's clock
    /// stands still at 2026-12-13 00:00 UT, the end of the day the API tests' readings are
    /// dated, so they
    /// never become "in the future" or "too old" as the calendar moves on.
    ///
    /// # Panics
    /// If SQLite cannot open an in-memory database.
    pub async fn for_tests() -> Arc<Self> {
        let storage = SqliteStorage::in_memory()
            .await
            .expect("an in-memory SQLite database");
        let mut state = Self::build(None, Arc::new(storage));
        let midnight = chrono::DateTime::from_timestamp(1_797_120_000, 0).unwrap_or_default();
        state.reference =
            Arc::new(ReferenceStore::default().with_clock(Arc::new(move || midnight)));
        Arc::new(state)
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
