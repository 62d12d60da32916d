//! The LEMI-025 driver: the serial link, the stream of frames, and commands under the
//! firmware's rules.
//!
//! - [`codec`]: frames and answers in, commands out (`tokio_util` codec).
//! - `session`: one open line — reads, publishes, runs commands one at a time.
//! - `procedure`: the firmware's rules per command (stop → command → start, retries).
//! - [`link`]: opening the port, and reopening it with back-off when it fails.
//! - [`InstrumentHandle`]: what the rest of the server uses.
//!
//! Policy (backups before a write, the 1 % rule, audit, who may command) is not here: the
//! commands API builds it on [`InstrumentHandle::execute`].

pub mod codec;
mod command;
mod config;
mod error;
mod handle;
pub mod link;
mod procedure;
mod publish;
mod reply;
mod session;

#[cfg(test)]
pub(crate) mod tests;

use chrono::{DateTime, Utc};
use taratura_shared::protocol::{DataFrame, DecoderStats, FRAME_LEN};

pub use codec::{Incoming, LemiCodec};
pub use command::{DriverCommand, DriverReply};
pub use config::{
    DataBits, FlowControl, Parity, ReconnectConfig, SerialConfig, SessionConfig, StopBits,
};
pub use error::{InstrumentError, Restart, Step};
pub use handle::InstrumentHandle;
pub use link::{spawn_on_io, spawn_serial};
pub use publish::{FRAME_CHANNEL_CAPACITY, MAX_GAPS};
pub use session::SessionEnd;

/// A frame as received, for the live stream and the recorder.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceivedFrame {
    /// The 153 bytes exactly as received (what LemiBin records).
    pub raw: [u8; FRAME_LEN],
    /// The decoded frame.
    pub frame: DataFrame,
    /// When its last byte was decoded by the server.
    pub received_at: DateTime<Utc>,
    /// Decoder statistics up to and including this frame, cumulative since the driver started.
    pub stats: DecoderStats,
}
