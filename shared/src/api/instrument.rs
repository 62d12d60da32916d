//! The instrument's state as the server knows it.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use crate::coefficients::Coefficients;
use crate::lean_de::tagged_enum;
use crate::protocol::DecoderStats;

tagged_enum! {
    /// State of the serial link to the instrument.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "state", rename_all = "snake_case")]
    pub enum LinkState {
        /// Opening the port (at start-up, or again after a failure).
        Connecting { attempt: u32 },
        /// The port is open and frames arrive.
        Connected { since: DateTime<Utc> },
        /// The port failed or disappeared; the server retries by itself after `retry_in_ms`.
        Disconnected {
            since: DateTime<Utc>,
            reason: String,
            retry_in_ms: u64,
        },
    }
}

/// Frame statistics of the stream decoder since the server started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FrameCounters {
    pub frames: u64,
    pub skipped_bytes: u64,
    pub resyncs: u64,
    pub checksum_mismatches: u64,
}

impl From<&DecoderStats> for FrameCounters {
    fn from(s: &DecoderStats) -> Self {
        FrameCounters {
            frames: s.frames,
            skipped_bytes: s.skipped_bytes,
            resyncs: s.resyncs,
            checksum_mismatches: s.checksum_mismatches,
        }
    }
}

/// A period without frames (port lost, instrument silent), recorded so that no one mistakes
/// it for data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DataGap {
    pub from: DateTime<Utc>,
    pub to: Option<DateTime<Utc>>,
    pub reason: String,
}

/// Everything the server knows about the instrument right now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InstrumentStatus {
    /// Serial port path, e.g. `/dev/ttyUSB0` or a simulator's pty.
    pub port: String,
    pub link: LinkState,
    /// The instrument is streaming frames (after start, before stop).
    pub recording: bool,
    /// Compensation DAC codes from the latest frame.
    pub dac: Option<[i16; 3]>,
    /// The coefficients last read from (or written to and verified on) the instrument.
    pub coefficients: Option<Coefficients>,
    pub gps: Option<String>,
    pub mode: Option<u8>,
    pub supply_v: Option<f64>,
    pub temp_sensor_c: Option<f64>,
    pub temp_electronics_c: Option<f64>,
    pub station: Option<u8>,
    pub last_frame_at: Option<DateTime<Utc>>,
    pub counters: FrameCounters,
    /// Gaps in the stream since the server started, oldest first.
    pub gaps: Vec<DataGap>,
    /// The operator who holds control of the instrument, if any.
    pub controller: Option<String>,
}

impl InstrumentStatus {
    /// The state before anything is known about the instrument on `port`.
    pub fn new(port: impl Into<String>) -> Self {
        InstrumentStatus {
            port: port.into(),
            link: LinkState::Connecting { attempt: 0 },
            recording: false,
            dac: None,
            coefficients: None,
            gps: None,
            mode: None,
            supply_v: None,
            temp_sensor_c: None,
            temp_electronics_c: None,
            station: None,
            last_frame_at: None,
            counters: FrameCounters::default(),
            gaps: Vec::new(),
            controller: None,
        }
    }
}
