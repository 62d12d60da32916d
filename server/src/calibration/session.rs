//! One active calibration session in the server: its record, its history, what it is doing,
//! and the rule that nothing is announced before it is on disk.

use std::sync::{Arc, Mutex, PoisonError};

use chrono::{DateTime, Utc};
use taratura_shared::api::calibration::LIVE_EVENTS;
use taratura_shared::api::{
    BusyView, CalibrationEventView, CalibrationStatus, CalibrationView, LiveMessage,
};
use taratura_shared::procedure::{Event, Outcome, ProcedureError, StepId};
use tokio::task::JoinHandle;

use super::frames::observation_of;
use crate::AppState;
use crate::storage::{CalibrationRecord, StorageError, StoredCalibration};

/// Live messages of a busy action are sent at most this often (wall time): at a fast simulator
/// rate frames come many times a second, and a browser needs no more.
const PUBLISH_EVERY: std::time::Duration = std::time::Duration::from_millis(250);

/// What a session holds besides the busy state.
#[derive(Debug)]
pub struct Inner {
    pub record: CalibrationRecord,
    pub entries: Vec<CalibrationEventView>,
    /// The last action's failure, in words, until the next action.
    pub last_error: Option<String>,
    /// Instrument time of the last change a reading must settle after (a DAC code taking
    /// effect, the sensor turned); `None` after a restart (then a full settling time is waited).
    pub last_change: Option<DateTime<Utc>>,
}

/// An active session.
pub struct ActiveSession {
    pub id: i64,
    pub(super) state: Arc<AppState>,
    pub(super) inner: tokio::sync::Mutex<Inner>,
    busy: Mutex<Option<BusyView>>,
    pub(super) task: Mutex<Option<JoinHandle<()>>>,
    last_publish: Mutex<Option<std::time::Instant>>,
}

/// Why an event could not be applied.
#[derive(Debug, thiserror::Error)]
pub enum ApplyError {
    #[error(transparent)]
    Procedure(#[from] ProcedureError),
    #[error("the session could not be saved: {0}")]
    Storage(#[from] StorageError),
}

impl ActiveSession {
    pub fn new(state: Arc<AppState>, stored: StoredCalibration) -> Arc<Self> {
        Arc::new(ActiveSession {
            id: stored.id,
            state,
            inner: tokio::sync::Mutex::new(Inner {
                record: stored.record,
                entries: stored.entries,
                last_error: None,
                last_change: None,
            }),
            busy: Mutex::new(None),
            task: Mutex::new(None),
            last_publish: Mutex::new(None),
        })
    }

    pub fn busy(&self) -> Option<BusyView> {
        self.busy
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    pub(super) fn set_busy(&self, busy: Option<BusyView>) {
        *self.busy.lock().unwrap_or_else(PoisonError::into_inner) = busy;
    }

    /// Updates the busy action's phase and progress, publishing at most every 250 ms.
    pub(super) async fn progress(
        &self,
        phase: &str,
        progress: f64,
        remaining_s: f64,
        settling_remaining_s: f64,
    ) {
        {
            let mut busy = self.busy.lock().unwrap_or_else(PoisonError::into_inner);
            let Some(busy) = busy.as_mut() else {
                return;
            };
            busy.phase = phase.to_string();
            busy.progress = progress.clamp(0.0, 1.0);
            busy.remaining_s = remaining_s.max(0.0);
            busy.settling_remaining_s = settling_remaining_s.max(0.0);
        }
        let due = {
            let mut last = self
                .last_publish
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            let now = std::time::Instant::now();
            let due = last.is_none_or(|t| now.duration_since(t) >= PUBLISH_EVERY);
            if due {
                *last = Some(now);
            }
            due
        };
        if due {
            self.publish().await;
        }
    }

    /// The session view, with the live checks on the newest frame.
    pub async fn view(&self) -> CalibrationView {
        let inner = self.inner.lock().await;
        view_of(
            self.id,
            &inner.record,
            &inner.entries,
            self.busy(),
            inner.last_error.clone(),
            self.state.latest_frame().and_then(|f| observation_of(&f)),
        )
    }

    /// Sends the view to every browser (none connected: nothing to build).
    pub async fn publish(&self) {
        if self.state.live.clients() == 0 {
            return;
        }
        let mut view = self.view().await;
        let skip = view.events.len().saturating_sub(LIVE_EVENTS);
        view.events.drain(..skip);
        self.state
            .live
            .publish(&LiveMessage::Calibration(Box::new(view)));
    }

    /// Applies `event` for `user`: on the procedure, then on disk (entry and record in one
    /// transaction), and only then in memory and on the live stream. `prepare` may change the
    /// record alongside (e.g. the coefficients a write left). On any error nothing changed.
    pub async fn apply(
        &self,
        user: &str,
        time: DateTime<Utc>,
        event: Event,
        note: Option<String>,
        prepare: impl FnOnce(&mut CalibrationRecord),
    ) -> Result<Outcome, ApplyError> {
        let outcome = {
            let mut inner = self.inner.lock().await;
            let mut record = inner.record.clone();
            let outcome = record.procedure.apply(event.clone())?;
            prepare(&mut record);
            match record.procedure.current_step_id() {
                StepId::Done => finish(&mut record, CalibrationStatus::Done, time),
                StepId::Aborted => finish(&mut record, CalibrationStatus::Aborted, time),
                _ => {}
            }
            let entry = CalibrationEventView {
                time,
                user: user.to_string(),
                event: Some(event),
                outcome: Some(outcome.clone()),
                note,
            };
            self.state
                .storage
                .append_calibration_entry(self.id, &entry, &record)
                .await?;
            inner.record = record;
            inner.entries.push(entry);
            inner.last_error = None;
            outcome
        };
        self.publish().await;
        Ok(outcome)
    }

    /// Records a note of the server's (no procedure event): something it did or found.
    pub async fn note(
        &self,
        user: &str,
        time: DateTime<Utc>,
        text: String,
        prepare: impl FnOnce(&mut CalibrationRecord),
    ) -> Result<(), StorageError> {
        {
            let mut inner = self.inner.lock().await;
            let mut record = inner.record.clone();
            prepare(&mut record);
            let entry = CalibrationEventView {
                time,
                user: user.to_string(),
                event: None,
                outcome: None,
                note: Some(text),
            };
            self.state
                .storage
                .append_calibration_entry(self.id, &entry, &record)
                .await?;
            inner.record = record;
            inner.entries.push(entry);
        }
        self.publish().await;
        Ok(())
    }

    /// Rewrites the record (no history entry), e.g. a measurement starting.
    pub async fn update(
        &self,
        change: impl FnOnce(&mut CalibrationRecord),
    ) -> Result<(), StorageError> {
        let mut inner = self.inner.lock().await;
        let mut record = inner.record.clone();
        change(&mut record);
        self.state
            .storage
            .update_calibration(self.id, &record)
            .await?;
        inner.record = record;
        Ok(())
    }

    pub async fn record(&self) -> CalibrationRecord {
        self.inner.lock().await.record.clone()
    }

    pub async fn set_last_error(&self, error: Option<String>) {
        self.inner.lock().await.last_error = error;
    }

    pub async fn last_change(&self) -> Option<DateTime<Utc>> {
        self.inner.lock().await.last_change
    }

    pub async fn mark_change(&self, time: DateTime<Utc>) {
        self.inner.lock().await.last_change = Some(time);
    }
}

/// How often an active session's view goes out when nothing else announces it: the live checks
/// (transverse readings, the null) change with every frame, and observers follow them.
const TICK: std::time::Duration = std::time::Duration::from_secs(1);

/// Publishes the session's view once a second while it is active and idle (a busy action
/// publishes its own progress); ends when the session ends or leaves the registry.
pub fn spawn_ticker(session: Arc<ActiveSession>) {
    tokio::spawn(async move {
        loop {
            tokio::time::sleep(TICK).await;
            if session.state.calibrations.get(session.id).is_none() {
                return;
            }
            if session.busy().is_none() {
                session.publish().await;
            }
        }
    });
}

fn finish(record: &mut CalibrationRecord, status: CalibrationStatus, time: DateTime<Utc>) {
    record.status = status;
    record.finished = Some(time);
    record.pending = None;
}

/// The view of a session from its record (active or archived).
pub fn view_of(
    id: i64,
    record: &CalibrationRecord,
    entries: &[CalibrationEventView],
    busy: Option<BusyView>,
    last_error: Option<String>,
    observation: Option<taratura_shared::procedure::Observation>,
) -> CalibrationView {
    let procedure = &record.procedure;
    let checks = match (record.status, observation) {
        (CalibrationStatus::Active, Some(observation)) => procedure.check(&observation),
        _ => Vec::new(),
    };
    CalibrationView {
        id,
        status: record.status,
        instrument: record.instrument.clone(),
        operator: record.operator.clone(),
        started: record.started,
        finished: record.finished,
        note: record.note.clone(),
        step: procedure.current_step(),
        checks,
        results: procedure.results(),
        busy,
        last_error,
        coefficients_before: record.coefficients_before,
        coefficients_now: record.coefficients_now,
        dac_at_start: record.dac_at_start,
        restore_dac: record.restore_dac,
        events: entries.to_vec(),
        events_total: entries.len(),
        observatory: record.observatory.clone(),
    }
}
