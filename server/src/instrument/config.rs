//! Settings of the driver: how long to wait for what, and how to open the serial port.

use std::time::Duration;

use taratura_shared::protocol::{DateOrder, DecoderConfig};
pub use tokio_serial::{DataBits, FlowControl, Parity, StopBits};

/// Timings and protocol settings of one session with the instrument.
///
/// The defaults follow the firmware's pace: one frame a second, answers within a fraction of a
/// second. Tests shorten or (with a paused clock) keep them.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionConfig {
    /// Frame decoding (check-byte policy, plausibility limits).
    pub decoder: DecoderConfig,
    /// Order of the date bytes in the time commands (the sheet's, until confirmed on a device).
    pub date_order: DateOrder,
    /// How long to wait for an answer before sending the command again.
    pub answer_timeout: Duration,
    /// How many times a command is sent before giving up.
    pub attempts: u32,
    /// After "stop acquisition": the line counts as quiet after this long without a byte...
    pub quiet_period: Duration,
    /// ...or after this long in any case.
    pub quiet_max: Duration,
    /// After the line went quiet following a stop, no frame may arrive for this long (longer
    /// than the one-second frame period) for the stop to count as confirmed.
    pub stop_confirm: Duration,
    /// After "start acquisition" was answered, the first frame must arrive within this.
    pub frames_resume_timeout: Duration,
    /// While recording, no byte for this long is reported as a link problem (the port stays
    /// open; the instrument may have been stopped from its keypad or the cable pulled).
    pub silence_timeout: Duration,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            decoder: DecoderConfig::default(),
            date_order: DateOrder::default(),
            answer_timeout: Duration::from_millis(1500),
            attempts: 3,
            quiet_period: Duration::from_millis(300),
            quiet_max: Duration::from_millis(1500),
            stop_confirm: Duration::from_millis(1200),
            frames_resume_timeout: Duration::from_millis(2500),
            silence_timeout: Duration::from_secs(5),
        }
    }
}

/// Back-off of the link supervisor between attempts to open the port.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReconnectConfig {
    /// Wait before the first retry after a failure.
    pub initial: Duration,
    /// The wait doubles after each failed attempt up to this.
    pub max: Duration,
}

impl Default for ReconnectConfig {
    /// 100 ms doubling to 1 s: a port that comes back is reopened within about a second.
    fn default() -> Self {
        Self {
            initial: Duration::from_millis(100),
            max: Duration::from_secs(1),
        }
    }
}

/// The serial port of the instrument and how to talk to it.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialConfig {
    /// Device path, e.g. `/dev/ttyUSB0` or a simulator's pty.
    pub path: String,
    /// 57600 for the LEMI-025.
    pub baud: u32,
    /// 8 for the LEMI-025.
    pub data_bits: DataBits,
    /// None for the LEMI-025.
    pub parity: Parity,
    /// 1 for the LEMI-025.
    pub stop_bits: StopBits,
    /// None for the LEMI-025.
    pub flow_control: FlowControl,
    /// Lock the port against other programs (TIOCEXCL + flock). On by default: two programs
    /// sending commands to one instrument would corrupt each other's exchanges.
    pub exclusive: bool,
    /// Timings of each session on the port.
    pub session: SessionConfig,
    /// Back-off between attempts to (re)open the port.
    pub reconnect: ReconnectConfig,
}

impl SerialConfig {
    /// The LEMI-025 settings (57600 8N1, no flow control, exclusive) on `path`.
    pub fn new(path: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            baud: 57_600,
            data_bits: DataBits::Eight,
            parity: Parity::None,
            stop_bits: StopBits::One,
            flow_control: FlowControl::None,
            exclusive: true,
            session: SessionConfig::default(),
            reconnect: ReconnectConfig::default(),
        }
    }
}
