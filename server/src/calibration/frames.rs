//! The instrument's stream as a calibration session reads it: 10 Hz samples on the
//! instrument's own (GPS) clock, reading windows after a settling time, and the moment a DAC
//! change shows in the frames.
//!
//! Every time here is instrument time. A real LEMI-025 runs in real time; the simulator may run
//! faster, and then seconds of settling pass faster too — as they should, since the session can
//! only know what the instrument tells it.

use std::sync::Arc;

use chrono::{DateTime, TimeDelta, Utc};
use taratura_shared::math::window::{Sample, WindowStats};
use taratura_shared::procedure::Observation;
use taratura_shared::protocol::DEFAULT_TIME_SHIFT;
use tokio::sync::broadcast::{self, error::RecvError};

use crate::instrument::{InstrumentHandle, ReceivedFrame};

/// How long to wait for the next frame before calling the link silent (wall time).
pub const FRAME_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// One decoded second: its samples' times, readings and the DAC codes.
#[derive(Debug, Clone)]
pub struct Second {
    /// The time of the frame's first sample.
    pub time: DateTime<Utc>,
    pub samples: Vec<(DateTime<Utc>, [f64; 3])>,
    pub dac: [i16; 3],
}

impl Second {
    fn of(received: &ReceivedFrame) -> Option<Second> {
        let samples = received.frame.samples(DEFAULT_TIME_SHIFT).ok()?;
        let first = samples.first()?.time;
        Some(Second {
            time: first,
            samples: samples.iter().map(|s| (s.time, s.variation_nt)).collect(),
            dac: received.frame.dac_codes,
        })
    }

    /// The time just after the frame's last sample.
    pub fn end(&self) -> DateTime<Utc> {
        self.samples
            .last()
            .map_or(self.time, |(t, _)| *t + TimeDelta::milliseconds(100))
    }

    /// The mean of the second's readings, as a procedure observation.
    pub fn observation(&self) -> Observation {
        let n = self.samples.len().max(1) as f64;
        let mut sum = [0.0; 3];
        for (_, r) in &self.samples {
            for (s, v) in sum.iter_mut().zip(r) {
                *s += v;
            }
        }
        Observation {
            time: self.time,
            dac: self.dac.map(i32::from),
            reading_nt: sum.map(|s| s / n),
        }
    }
}

/// The latest frame as an observation (for live checks), if it decodes.
pub fn observation_of(frame: &ReceivedFrame) -> Option<Observation> {
    Second::of(frame).map(|s| s.observation())
}

/// Why a window could not be read.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    #[error(
        "no data from the instrument for {0:?}: is acquisition running and the cable plugged in?"
    )]
    Silent(std::time::Duration),
    #[error("the instrument link closed")]
    Closed,
    #[error(
        "DAC codes changed during the reading window (from {from:?} to {to:?}): somebody else \
         set them; measure again"
    )]
    DacChanged { from: [i16; 3], to: [i16; 3] },
    #[error(
        "the DAC codes {wanted:?} did not show in the frames within 15 s (they show {shown:?}): \
         the command was lost or the instrument refused it"
    )]
    DacNotApplied { wanted: [i16; 3], shown: [i16; 3] },
}

/// A session's subscription to the frames.
pub struct FrameTap {
    frames: broadcast::Receiver<Arc<ReceivedFrame>>,
}

impl FrameTap {
    pub fn new(instrument: &InstrumentHandle) -> Self {
        FrameTap {
            frames: instrument.frames(),
        }
    }

    /// The next decodable second.
    pub async fn next(&mut self) -> Result<Second, StreamError> {
        loop {
            let received = tokio::time::timeout(FRAME_TIMEOUT, self.frames.recv())
                .await
                .map_err(|_| StreamError::Silent(FRAME_TIMEOUT))?;
            match received {
                Ok(frame) => {
                    if let Some(second) = Second::of(&frame) {
                        return Ok(second);
                    }
                }
                // Falling behind loses frames, not correctness: windows are cut by time.
                Err(RecvError::Lagged(_)) => continue,
                Err(RecvError::Closed) => return Err(StreamError::Closed),
            }
        }
    }

    /// Waits for a frame whose DAC codes are `dac` (after a DAC command); returns it: its time
    /// is when the change took effect, from which the settling time counts.
    pub async fn until_dac(&mut self, dac: [i16; 3]) -> Result<Second, StreamError> {
        // The firmware applies a DAC code within a frame or two, but the command's round trip
        // is wall time: with the simulator many times faster than real time, or a loaded
        // machine, many frames pass first. Give it what a real instrument would need, counted
        // in wall time, and check the last frame too.
        let deadline = tokio::time::Instant::now() + DAC_TIMEOUT;
        let mut last = self.next().await?;
        loop {
            if last.dac == dac {
                return Ok(last);
            }
            if tokio::time::Instant::now() >= deadline {
                return Err(StreamError::DacNotApplied {
                    wanted: dac,
                    shown: last.dac,
                });
            }
            last = self.next().await?;
        }
    }
}

/// How long a DAC command may take to show in the frames (wall time).
pub const DAC_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(15);

/// Statistics of one axis' samples, with their names.
pub fn axis_windows(
    samples: &[(DateTime<Utc>, [f64; 3])],
) -> Result<[WindowStats; 3], taratura_shared::math::MathError> {
    let names = ["reading window X", "reading window Y", "reading window Z"];
    let mut out = Vec::with_capacity(3);
    for (i, name) in names.into_iter().enumerate() {
        let axis: Vec<Sample> = samples.iter().map(|(t, r)| Sample::new(*t, r[i])).collect();
        out.push(WindowStats::from_samples(name, &axis)?);
    }
    match <[WindowStats; 3]>::try_from(out) {
        Ok(windows) => Ok(windows),
        Err(_) => Err(taratura_shared::math::MathError::TooFewSamples {
            name: "reading window",
            count: 0,
            in_interval: 0,
            settling: 0,
            required: 1,
        }),
    }
}

/// The middle of a window: the UT time a record is dated with.
pub fn midpoint(first: DateTime<Utc>, last: DateTime<Utc>) -> DateTime<Utc> {
    first + (last - first) / 2
}
