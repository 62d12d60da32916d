//! Calibration sessions hosted by the server: it runs the shared guided procedure
//! ([`taratura_shared::procedure`]) for the instrument it owns.
//!
//! - [`start`]: a new session reads the instrument's identity and coefficients afresh.
//! - [`actions`]: what the operator asks (confirm, null, record, write, skip, remeasure,
//!   abort); each checked against the current step before anything is sent.
//! - [`measure`]: the long actions — settling, reading windows from the stream the server
//!   already decodes, reference-F windows, the K2 sequence DAC0 → DAC+ → DAC0 → DAC− → DAC0.
//! - [`write`]: coefficients through the existing backup → check → write → read-back cycle.
//! - [`resume`]: after a restart (a crash included), active sessions come back where they
//!   were; a measurement that was running starts again from its beginning.
//! - [`session`]: applying an event commits it to the database before anyone hears of it.
//!
//! The session knows only what a real instrument and reference magnetometer would tell it:
//! frames, command answers, reference readings. It never reads the simulator.

pub mod actions;
pub mod compare;
pub mod frames;
pub mod measure;
pub mod ops;
pub mod resume;
pub mod session;
pub mod start;
pub mod write;

use std::sync::{Arc, Mutex, PoisonError};

pub use session::ActiveSession;

/// The active sessions of this server (one instrument: at most one active at a time, the
/// database enforcing it per instrument).
#[derive(Default)]
pub struct Calibrations {
    active: Mutex<Vec<Arc<ActiveSession>>>,
}

impl Calibrations {
    pub fn get(&self, id: i64) -> Option<Arc<ActiveSession>> {
        self.lock().iter().find(|s| s.id == id).cloned()
    }

    pub fn all(&self) -> Vec<Arc<ActiveSession>> {
        self.lock().clone()
    }

    pub fn insert(&self, session: Arc<ActiveSession>) {
        let mut active = self.lock();
        active.retain(|s| s.id != session.id);
        active.push(session);
    }

    pub fn remove(&self, id: i64) {
        self.lock().retain(|s| s.id != id);
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<Arc<ActiveSession>>> {
        self.active.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl std::fmt::Debug for Calibrations {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ids: Vec<i64> = self.lock().iter().map(|s| s.id).collect();
        f.debug_struct("Calibrations")
            .field("active", &ids)
            .finish()
    }
}
