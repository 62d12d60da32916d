//! The in-memory ring of recent reference readings that every source feeds and every reference
//! window is computed from.

use std::collections::VecDeque;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use chrono::{DateTime, TimeDelta, Utc};
use taratura_shared::api::ReferenceReading;
use taratura_shared::math::MathError;
use taratura_shared::math::window::{Sample, WindowStats, reference_window};
use tokio::sync::broadcast;

use super::journal::{ReferenceJournal, Restored};

/// How long readings are kept, counted back from the newest one.
pub const DEFAULT_RETENTION: TimeDelta = TimeDelta::hours(48);
/// At most this many readings are kept, whatever their times: 48 h at 2 Hz, plus an uploaded
/// one-second IAGA-2002 day. About 40 bytes each.
pub const DEFAULT_MAX_READINGS: usize = 48 * 3600 * 2 + 86_400;
/// How far after the clock a reading may be: a reference clock a little fast, a time typed to
/// the next minute. Beyond, it is a wrong date (a typo, an unset clock), and storing it would
/// push every real reading out of the retention.
pub const MAX_AHEAD: TimeDelta = TimeDelta::minutes(2);
/// Readings a slow subscriber may fall behind before it is told it lagged.
const BROADCAST_CAPACITY: usize = 1024;

/// Recent readings of the reference magnetometer, sorted by time, from all sources (serial
/// GSM-90/GSM-19, uploaded IAGA-2002 files, manual entries).
///
/// Readings older than the retention before the newest reading are dropped, as are the oldest
/// beyond the maximum count. A reading with the same time and source as a stored one replaces
/// it (uploading a file twice does not count its readings twice). Shared between tasks in an
/// `Arc`; every method takes `&self`.
pub struct ReferenceStore {
    readings: Mutex<VecDeque<ReferenceReading>>,
    retention: TimeDelta,
    max_readings: usize,
    live: broadcast::Sender<ReferenceReading>,
    /// What "now" is for the readings: the wall clock, or the simulation's virtual clock.
    clock: Clock,
    /// Where live readings are written as they arrive, when the server has a data folder.
    journal: Mutex<Option<ReferenceJournal>>,
    /// The journal's last write failed (said once, not at every reading).
    journal_failing: AtomicBool,
}

/// A source of the current time.
pub type Clock = Arc<dyn Fn() -> DateTime<Utc> + Send + Sync>;

/// Why a reading was not stored.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReadingRefused {
    #[error(
        "reading at {time} is later than the clock ({now}) by more than {ahead_s} s: check its \
         date and the reference magnetometer's clock",
        ahead_s = MAX_AHEAD.num_seconds()
    )]
    InFuture {
        time: DateTime<Utc>,
        now: DateTime<Utc>,
    },
    #[error("reading at {time} is older than the readings kept (from {oldest})")]
    TooOld {
        time: DateTime<Utc>,
        oldest: DateTime<Utc>,
    },
}

impl Default for ReferenceStore {
    fn default() -> Self {
        Self::new(DEFAULT_RETENTION, DEFAULT_MAX_READINGS)
    }
}

impl fmt::Debug for ReferenceStore {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ReferenceStore")
            .field("readings", &self.len())
            .field("retention", &self.retention)
            .field("max_readings", &self.max_readings)
            .finish()
    }
}

impl ReferenceStore {
    /// A store keeping readings for `retention` before the newest, and at most `max_readings`
    /// (at least one).
    pub fn new(retention: TimeDelta, max_readings: usize) -> Self {
        Self {
            readings: Mutex::new(VecDeque::new()),
            retention,
            max_readings: max_readings.max(1),
            live: broadcast::channel(BROADCAST_CAPACITY).0,
            clock: Arc::new(Utc::now),
            journal: Mutex::new(None),
            journal_failing: AtomicBool::new(false),
        }
    }

    /// The same store writing every live reading to `journal`, with the readings the journal
    /// already holds from the retention before the clock put back first (a restart after a
    /// crash). Returns the lines that could not be read back, to be reported.
    pub fn with_journal(self, journal: ReferenceJournal) -> std::io::Result<(Self, Restored)> {
        let since = (self.clock)() - self.retention;
        let restored = journal.restore(since)?;
        if let Err(refused) = self.extend(restored.readings.iter().cloned()) {
            // A journal from a clock that has since gone back (a simulation started afresh):
            // its readings are not this instrument's time, and are not put back.
            tracing::warn!(error = %refused, "the reference journal's readings were not restored");
        }
        *self.journal.lock().unwrap_or_else(PoisonError::into_inner) = Some(journal);
        Ok((self, restored))
    }

    /// Writes a live reading to the journal, if there is one; a failure is logged (once until
    /// it works again) and loses nothing in memory.
    fn journal(&self, reading: &ReferenceReading) {
        let mut journal = self.journal.lock().unwrap_or_else(PoisonError::into_inner);
        let Some(journal) = journal.as_mut() else {
            return;
        };
        match journal.append(reading, self.retention) {
            Ok(()) => {
                if self.journal_failing.swap(false, Ordering::Relaxed) {
                    tracing::info!("the reference journal is written again");
                }
            }
            Err(err) => {
                if !self.journal_failing.swap(true, Ordering::Relaxed) {
                    tracing::error!(error = %err, "cannot write the reference journal: a crash now \
                        would lose the reference readings since");
                }
            }
        }
    }

    /// The same store judging "the future" by `clock` (the simulation's virtual time, or a
    /// fixed time in tests).
    pub fn with_clock(mut self, clock: Clock) -> Self {
        self.clock = clock;
        self
    }

    /// Refuses a time more than [`MAX_AHEAD`] after the clock.
    fn check_not_ahead(&self, time: DateTime<Utc>) -> Result<(), ReadingRefused> {
        let now = (self.clock)();
        if time > now + MAX_AHEAD {
            Err(ReadingRefused::InFuture { time, now })
        } else {
            Ok(())
        }
    }

    fn lock(&self) -> MutexGuard<'_, VecDeque<ReferenceReading>> {
        // The readings stay sorted across every operation, so a panic elsewhere while the lock
        // was held leaves nothing half-done worth refusing.
        self.readings.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Stores a live reading (serial line, manual entry) and sends it to the subscribers,
    /// unless it is later than the clock allows or already too old to keep.
    pub fn push(&self, reading: ReferenceReading) -> Result<(), ReadingRefused> {
        self.check_not_ahead(reading.time)?;
        let (kept, oldest) = {
            let mut readings = self.lock();
            let index = readings.partition_point(|r| r.time <= reading.time);
            // Equal times sit just before `index`.
            let duplicate = readings
                .range(..index)
                .rev()
                .take_while(|r| r.time == reading.time)
                .position(|r| r.source == reading.source)
                .map(|back| index - 1 - back);
            match duplicate {
                Some(at) => readings[at] = reading.clone(),
                None => readings.insert(index, reading.clone()),
            }
            let oldest_kept = self.prune(&mut readings);
            (
                oldest_kept.is_some_and(|oldest| reading.time >= oldest),
                oldest_kept,
            )
        };
        if !kept {
            return Err(ReadingRefused::TooOld {
                time: reading.time,
                oldest: oldest.unwrap_or(reading.time),
            });
        }
        self.journal(&reading);
        // No subscriber is not an error: nobody is watching.
        let _ = self.live.send(reading);
        Ok(())
    }

    /// Stores a batch of readings (an uploaded file) in one merge; they are not sent to the
    /// subscribers (they are history, not live). Returns how many of them are kept after
    /// dropping what is beyond the retention. A batch reaching later than the clock allows is
    /// refused whole: it is the wrong file or a wrong date, and nothing of it is stored.
    pub fn extend(
        &self,
        batch: impl IntoIterator<Item = ReferenceReading>,
    ) -> Result<usize, ReadingRefused> {
        let mut batch: Vec<ReferenceReading> = batch.into_iter().collect();
        if let Some(latest) = batch.iter().map(|r| r.time).max() {
            self.check_not_ahead(latest)?;
        } else {
            return Ok(0);
        }
        // Stable: of duplicates within the batch, the last one wins below.
        batch.sort_by_key(|r| r.time);
        let mut readings = self.lock();
        let mut merged: VecDeque<(ReferenceReading, bool)> =
            VecDeque::with_capacity(readings.len() + batch.len());
        let mut old = readings.drain(..).peekable();
        for new in batch {
            while let Some(r) = old.next_if(|r| r.time < new.time) {
                merged.push_back((r, false));
            }
            // Stored readings at the same time from another source stay; from the same source
            // they are replaced.
            while let Some(r) = old.next_if(|r| r.time == new.time) {
                if r.source != new.source {
                    merged.push_back((r, false));
                }
            }
            // An earlier reading of the batch at the same time and source: the later wins.
            let same = merged
                .iter()
                .rev()
                .take_while(|(r, _)| r.time == new.time)
                .position(|(r, _)| r.source == new.source);
            if let Some(back) = same {
                merged.remove(merged.len() - 1 - back);
            }
            merged.push_back((new, true));
        }
        merged.extend(old.map(|r| (r, false)));
        let cutoff = merged
            .back()
            .map(|(newest, _)| newest.time - self.retention);
        while let Some((front, _)) = merged.front() {
            let too_old = cutoff.is_some_and(|cutoff| front.time < cutoff);
            if !too_old && merged.len() <= self.max_readings {
                break;
            }
            merged.pop_front();
        }
        let kept = merged.iter().filter(|(_, from_batch)| *from_batch).count();
        *readings = merged.into_iter().map(|(r, _)| r).collect();
        Ok(kept)
    }

    /// The oldest reading kept, if any.
    pub fn oldest(&self) -> Option<DateTime<Utc>> {
        self.lock().front().map(|r| r.time)
    }

    /// Drops what is beyond the retention or the count; returns the oldest time kept.
    fn prune(&self, readings: &mut VecDeque<ReferenceReading>) -> Option<DateTime<Utc>> {
        let newest = readings.back()?.time;
        let cutoff = newest - self.retention;
        while let Some(front) = readings.front() {
            if front.time >= cutoff && readings.len() <= self.max_readings {
                break;
            }
            readings.pop_front();
        }
        readings.front().map(|r| r.time)
    }

    /// The `n` most recent readings, oldest first.
    pub fn recent(&self, n: usize) -> Vec<ReferenceReading> {
        let readings = self.lock();
        let skip = readings.len().saturating_sub(n);
        readings.range(skip..).cloned().collect()
    }

    /// The readings' total fields in `[from, to]`, as samples for the calibration math.
    pub fn samples(&self, from: DateTime<Utc>, to: DateTime<Utc>) -> Vec<Sample> {
        let readings = self.lock();
        let start = readings.partition_point(|r| r.time < from);
        let end = readings.partition_point(|r| r.time <= to).max(start);
        readings
            .range(start..end)
            .map(|r| Sample::new(r.time, r.f_nt))
            .collect()
    }

    /// Statistics of F over `[from, to]` (the reference window of a record); an error if the
    /// interval is reversed or holds no reading.
    pub fn window(&self, from: DateTime<Utc>, to: DateTime<Utc>) -> Result<WindowStats, MathError> {
        reference_window(&self.samples(from, to), from, to, 1)
    }

    /// The mean F over `[from, to]` (nT).
    pub fn window_mean(&self, from: DateTime<Utc>, to: DateTime<Utc>) -> Result<f64, MathError> {
        self.window(from, to).map(|stats| stats.mean_nt)
    }

    /// Live readings from now on, as [`Self::push`] stores them.
    pub fn subscribe(&self) -> broadcast::Receiver<ReferenceReading> {
        self.live.subscribe()
    }

    /// Number of readings stored.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// Whether no reading is stored.
    pub fn is_empty(&self) -> bool {
        self.lock().is_empty()
    }
}

#[cfg(test)]
#[path = "store_tests.rs"]
mod tests;
