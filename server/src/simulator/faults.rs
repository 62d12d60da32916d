//! Faults injected on demand into the instrument's byte stream, to exercise the driver's
//! resynchronisation, timeouts and reconnection. Durations are wall-clock seconds (the
//! driver's timeouts are wall-clock), whatever the simulation rate.

use serde::{Deserialize, Serialize};
use thiserror::Error;
use tokio::time::{Duration, Instant};

use super::rng::SimRng;

/// Faults beyond this many bytes are refused (a typing error, not a test).
const MAX_FAULT_BYTES: usize = 1_000_000;
/// Faults longer than this are refused (one day).
const MAX_FAULT_SECONDS: f64 = 86_400.0;

/// A fault to inject. JSON: `{"kind": "corrupt", "bytes": 10}`, `{"kind": "silent",
/// "seconds": 5}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Fault {
    /// The next `bytes` bytes the instrument sends are lost.
    Drop { bytes: usize },
    /// The next `bytes` bytes are corrupted (each XORed with a random non-zero mask).
    Corrupt { bytes: usize },
    /// `bytes` random bytes (line noise) are sent before the next output.
    Garbage { bytes: usize },
    /// The instrument sends nothing for `seconds` (frames and answers are lost) but still
    /// obeys commands.
    Silent { seconds: f64 },
    /// The cable is out for `seconds`: nothing is sent, everything received is lost, and so
    /// is a command received in part.
    Disconnect { seconds: f64 },
    /// The port disappears for `seconds` (on a pty: the pty is closed, its stable path
    /// removed, then a new pty appears behind the same path; the driver must reopen it).
    HangUp { seconds: f64 },
}

/// A fault that cannot be injected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FaultError {
    #[error("fault {kind}: bytes is {bytes}; at most {MAX_FAULT_BYTES}")]
    TooManyBytes { kind: &'static str, bytes: usize },
    #[error("fault {kind}: seconds is {seconds}; expected 0 to {MAX_FAULT_SECONDS}")]
    BadDuration { kind: &'static str, seconds: f64 },
}

impl Fault {
    /// Its `kind` name.
    pub const fn kind(&self) -> &'static str {
        match self {
            Fault::Drop { .. } => "drop",
            Fault::Corrupt { .. } => "corrupt",
            Fault::Garbage { .. } => "garbage",
            Fault::Silent { .. } => "silent",
            Fault::Disconnect { .. } => "disconnect",
            Fault::HangUp { .. } => "hang_up",
        }
    }

    fn validate(&self) -> Result<(), FaultError> {
        let kind = self.kind();
        match *self {
            Fault::Drop { bytes } | Fault::Corrupt { bytes } | Fault::Garbage { bytes } => {
                if bytes > MAX_FAULT_BYTES {
                    return Err(FaultError::TooManyBytes { kind, bytes });
                }
            }
            Fault::Silent { seconds }
            | Fault::Disconnect { seconds }
            | Fault::HangUp { seconds } => {
                if !(0.0..=MAX_FAULT_SECONDS).contains(&seconds) {
                    return Err(FaultError::BadDuration { kind, seconds });
                }
            }
        }
        Ok(())
    }
}

/// What the faults have done so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FaultCounters {
    /// Bytes lost to `drop`.
    pub dropped_bytes: u64,
    /// Bytes corrupted.
    pub corrupted_bytes: u64,
    /// Garbage bytes sent.
    pub garbage_bytes: u64,
    /// Bytes not sent while silent or disconnected.
    pub suppressed_bytes: u64,
    /// Received bytes lost while disconnected.
    pub lost_input_bytes: u64,
    /// Hang-ups performed.
    pub hang_ups: u64,
}

/// Faults pending or in progress, as reported by the control interface.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FaultStatus {
    pub drop_pending_bytes: usize,
    pub corrupt_pending_bytes: usize,
    pub garbage_pending_bytes: usize,
    /// Wall seconds of silence left.
    pub silent_for_s: f64,
    /// Wall seconds of disconnection left.
    pub disconnected_for_s: f64,
    /// A hang-up requested and not yet performed.
    pub hang_up_pending: bool,
    pub counters: FaultCounters,
}

/// The fault injector of one byte stream.
#[derive(Debug, Clone)]
pub struct FaultState {
    drop_remaining: usize,
    corrupt_remaining: usize,
    garbage_pending: usize,
    silent_until: Option<Instant>,
    disconnected_until: Option<Instant>,
    hang_up: Option<f64>,
    rng: SimRng,
    counters: FaultCounters,
}

impl FaultState {
    /// No fault; `rng` supplies garbage and corruption masks.
    pub fn new(rng: SimRng) -> Self {
        Self {
            drop_remaining: 0,
            corrupt_remaining: 0,
            garbage_pending: 0,
            silent_until: None,
            disconnected_until: None,
            hang_up: None,
            rng,
            counters: FaultCounters::default(),
        }
    }

    /// Arms a fault at wall time `now`. Byte faults add up; durations replace.
    pub fn inject(&mut self, fault: Fault, now: Instant) -> Result<(), FaultError> {
        fault.validate()?;
        let until = |seconds: f64| now + Duration::from_secs_f64(seconds);
        match fault {
            Fault::Drop { bytes } => self.drop_remaining += bytes,
            Fault::Corrupt { bytes } => self.corrupt_remaining += bytes,
            Fault::Garbage { bytes } => self.garbage_pending += bytes,
            Fault::Silent { seconds } => self.silent_until = Some(until(seconds)),
            Fault::Disconnect { seconds } => self.disconnected_until = Some(until(seconds)),
            Fault::HangUp { seconds } => self.hang_up = Some(seconds),
        }
        Ok(())
    }

    /// Whether input is received at `now` (not while disconnected); counts lost input.
    pub fn accepts_input(&mut self, bytes: usize, now: Instant) -> bool {
        if is_before(now, self.disconnected_until) {
            self.counters.lost_input_bytes += bytes as u64;
            false
        } else {
            true
        }
    }

    /// What actually goes on the line when the instrument sends `bytes` at `now`.
    pub fn shape_output(&mut self, bytes: &[u8], now: Instant) -> Vec<u8> {
        if is_before(now, self.silent_until) || is_before(now, self.disconnected_until) {
            self.counters.suppressed_bytes += bytes.len() as u64;
            return Vec::new();
        }
        let mut out = Vec::with_capacity(self.garbage_pending + bytes.len());
        for _ in 0..std::mem::take(&mut self.garbage_pending) {
            out.push(self.rng.byte());
            self.counters.garbage_bytes += 1;
        }
        for &byte in bytes {
            if self.drop_remaining > 0 {
                self.drop_remaining -= 1;
                self.counters.dropped_bytes += 1;
            } else if self.corrupt_remaining > 0 {
                self.corrupt_remaining -= 1;
                self.counters.corrupted_bytes += 1;
                out.push(byte ^ self.nonzero_mask());
            } else {
                out.push(byte);
            }
        }
        out
    }

    /// Takes a requested hang-up (its duration in seconds).
    pub fn take_hang_up(&mut self) -> Option<f64> {
        let seconds = self.hang_up.take()?;
        self.counters.hang_ups += 1;
        Some(seconds)
    }

    /// The pending faults and counters at `now`.
    pub fn status(&self, now: Instant) -> FaultStatus {
        let left = |until: Option<Instant>| {
            until.map_or(0.0, |until| {
                until.saturating_duration_since(now).as_secs_f64()
            })
        };
        FaultStatus {
            drop_pending_bytes: self.drop_remaining,
            corrupt_pending_bytes: self.corrupt_remaining,
            garbage_pending_bytes: self.garbage_pending,
            silent_for_s: left(self.silent_until),
            disconnected_for_s: left(self.disconnected_until),
            hang_up_pending: self.hang_up.is_some(),
            counters: self.counters,
        }
    }

    fn nonzero_mask(&mut self) -> u8 {
        loop {
            let mask = self.rng.byte();
            if mask != 0 {
                return mask;
            }
        }
    }
}

fn is_before(now: Instant, until: Option<Instant>) -> bool {
    until.is_some_and(|until| now < until)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> FaultState {
        FaultState::new(SimRng::new(3))
    }

    #[test]
    fn drop_then_corrupt_apply_to_the_next_bytes_only() {
        let now = Instant::now();
        let mut faults = state();
        faults.inject(Fault::Drop { bytes: 2 }, now).expect("valid");
        faults
            .inject(Fault::Corrupt { bytes: 3 }, now)
            .expect("valid");
        let input: Vec<u8> = (0..10).collect();
        let out = faults.shape_output(&input, now);
        assert_eq!(out.len(), 8);
        for (got, want) in out[..3].iter().zip(&input[2..5]) {
            assert_ne!(got, want);
        }
        assert_eq!(&out[3..], &input[5..]);
        assert_eq!(faults.shape_output(&input, now), input);
        let counters = faults.status(now).counters;
        assert_eq!((counters.dropped_bytes, counters.corrupted_bytes), (2, 3));
    }

    #[test]
    fn garbage_comes_before_the_output() {
        let now = Instant::now();
        let mut faults = state();
        faults
            .inject(Fault::Garbage { bytes: 5 }, now)
            .expect("valid");
        let out = faults.shape_output(b"L025", now);
        assert_eq!(out.len(), 9);
        assert_eq!(&out[5..], b"L025");
        assert_eq!(faults.status(now).counters.garbage_bytes, 5);
    }

    #[test]
    fn silence_and_disconnection_last_their_duration() {
        let now = Instant::now();
        let mut faults = state();
        faults
            .inject(Fault::Silent { seconds: 2.0 }, now)
            .expect("valid");
        assert!(faults.shape_output(b"abc", now).is_empty());
        assert!(faults.accepts_input(4, now));
        assert_eq!(
            faults.shape_output(b"abc", now + Duration::from_secs(2)),
            b"abc"
        );
        faults
            .inject(Fault::Disconnect { seconds: 1.0 }, now)
            .expect("valid");
        assert!(!faults.accepts_input(4, now));
        assert!(faults.shape_output(b"abc", now).is_empty());
        let status = faults.status(now);
        assert_eq!(status.disconnected_for_s, 1.0);
        assert_eq!(status.counters.suppressed_bytes, 6);
        assert_eq!(status.counters.lost_input_bytes, 4);
        assert!(faults.accepts_input(1, now + Duration::from_millis(1001)));
    }

    #[test]
    fn hang_up_is_taken_once() {
        let now = Instant::now();
        let mut faults = state();
        faults
            .inject(Fault::HangUp { seconds: 1.5 }, now)
            .expect("valid");
        assert!(faults.status(now).hang_up_pending);
        assert_eq!(faults.take_hang_up(), Some(1.5));
        assert_eq!(faults.take_hang_up(), None);
        assert_eq!(faults.status(now).counters.hang_ups, 1);
    }

    #[test]
    fn json_form_and_validation() {
        let fault: Fault =
            serde_json::from_str(r#"{"kind":"corrupt","bytes":10}"#).expect("valid JSON");
        assert_eq!(fault, Fault::Corrupt { bytes: 10 });
        let fault: Fault =
            serde_json::from_str(r#"{"kind":"hang_up","seconds":2.5}"#).expect("valid JSON");
        assert_eq!(fault, Fault::HangUp { seconds: 2.5 });
        assert!(serde_json::from_str::<Fault>(r#"{"kind":"melt"}"#).is_err());
        let err = state()
            .inject(Fault::Silent { seconds: -1.0 }, Instant::now())
            .expect_err("negative");
        assert_eq!(
            err.to_string(),
            "fault silent: seconds is -1; expected 0 to 86400"
        );
    }
}
