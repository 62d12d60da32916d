//! The reference magnetometer on a serial line: read its lines, store its readings, never stop.
//!
//! A bad line is counted and logged, never fatal. If the port cannot be opened, or fails or
//! closes while being read, the task waits (doubling the wait from
//! [`ReferenceSerialConfig::reconnect_min`] up to [`ReferenceSerialConfig::reconnect_max`])
//! and opens it again.

use std::future::Future;
use std::io;
use std::sync::Arc;
use std::time::Duration;

use chrono::{DateTime, Utc};
use futures::StreamExt;
use serde::Serialize;
use taratura_shared::api::ReferenceReading;
use taratura_shared::reference::{
    ReferenceInstrument, ReferenceLineError, parse_reference_line, parse_reference_line_from,
};
use tokio::io::AsyncRead;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tokio_serial::SerialPortBuilderExt;
use tokio_util::codec::FramedRead;

use super::line_codec::{BoundedLineCodec, ReceivedLine};
use super::store::ReferenceStore;

/// Bad lines logged at warning level before the log is thinned out (a wrong baud rate makes
/// every line bad).
const BAD_LINES_LOGGED: u64 = 10;
/// After that, one warning per this many bad lines.
const BAD_LINES_LOG_EVERY: u64 = 1000;

/// Where and how to read the reference magnetometer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReferenceSerialConfig {
    /// Serial device, e.g. `/dev/ttyUSB1`.
    pub path: String,
    /// 115200 for the GSM-90 and GSM-19. 8 data bits, no parity, 1 stop bit, no flow control.
    pub baud_rate: u32,
    /// The instrument on the line; `None` recognises each line's layout (see
    /// [`taratura_shared::reference`]) and takes the instrument its shape suggests.
    pub instrument: Option<ReferenceInstrument>,
    /// Longest line accepted (bytes); real lines are about 30.
    pub max_line_len: usize,
    /// First wait before opening the port again.
    pub reconnect_min: Duration,
    /// Longest wait between attempts.
    pub reconnect_max: Duration,
}

impl ReferenceSerialConfig {
    /// The defaults for a GSM-90/GSM-19 on `path`: 115200 baud, layout recognised per line.
    pub fn new(path: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            baud_rate: 115_200,
            instrument: None,
            max_line_len: 256,
            reconnect_min: Duration::from_millis(500),
            reconnect_max: Duration::from_secs(10),
        }
    }
}

/// What the reader has seen so far.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct ReferenceSerialStats {
    /// Whether the port is open now.
    pub connected: bool,
    /// Times the port was opened.
    pub opens: u64,
    /// Non-empty lines received.
    pub lines: u64,
    /// Readings stored.
    pub readings: u64,
    /// Lines that could not be read (or were too long).
    pub bad_lines: u64,
    /// The last failure to open or read the port.
    pub last_error: Option<String>,
}

/// The running reader task.
#[derive(Debug)]
pub struct ReferenceSerialHandle {
    stats: watch::Receiver<ReferenceSerialStats>,
    task: JoinHandle<()>,
}

impl ReferenceSerialHandle {
    /// A snapshot of the counters.
    pub fn stats(&self) -> ReferenceSerialStats {
        self.stats.borrow().clone()
    }

    /// The counters, to wait for changes.
    pub fn stats_changes(&self) -> watch::Receiver<ReferenceSerialStats> {
        self.stats.clone()
    }

    /// Stops the task and closes the port. Dropping the handle does not stop it.
    pub fn stop(&self) {
        self.task.abort();
    }
}

/// The reading a line gives: its time resolved against `received_at` (the receiving clock,
/// UTC), its source the configured instrument, else the one its shape suggests.
pub fn reading_from_line(
    line: &str,
    instrument: Option<ReferenceInstrument>,
    received_at: DateTime<Utc>,
) -> Result<ReferenceReading, ReferenceLineError> {
    let parsed = match instrument {
        Some(instrument) => parse_reference_line_from(line, instrument)?,
        None => parse_reference_line(line)?,
    };
    let instrument = instrument.unwrap_or_else(|| parsed.likely_instrument());
    Ok(ReferenceReading {
        time: parsed.time.resolve(received_at),
        f_nt: parsed.f_nt,
        quality: parsed.quality,
        source: instrument.source(),
    })
}

/// Starts reading the magnetometer on `config.path` into `store`. Needs a Tokio runtime.
pub fn spawn_reference_serial(
    config: ReferenceSerialConfig,
    store: Arc<ReferenceStore>,
) -> ReferenceSerialHandle {
    let path = config.path.clone();
    let baud_rate = config.baud_rate;
    let open = move || {
        let port = tokio_serial::new(&path, baud_rate)
            .data_bits(tokio_serial::DataBits::Eight)
            .parity(tokio_serial::Parity::None)
            .stop_bits(tokio_serial::StopBits::One)
            .flow_control(tokio_serial::FlowControl::None)
            .open_native_async()
            .map_err(io::Error::from);
        async move { port }
    };
    spawn_with_opener(config, store, open)
}

/// [`spawn_reference_serial`] over any byte source `open` yields (tests use in-memory pipes).
pub(crate) fn spawn_with_opener<Open, Opening, Io>(
    config: ReferenceSerialConfig,
    store: Arc<ReferenceStore>,
    open: Open,
) -> ReferenceSerialHandle
where
    Open: FnMut() -> Opening + Send + 'static,
    Opening: Future<Output = io::Result<Io>> + Send + 'static,
    Io: AsyncRead + Send + Unpin + 'static,
{
    let (stats_tx, stats) = watch::channel(ReferenceSerialStats::default());
    let task = tokio::spawn(supervise(config, store, open, stats_tx));
    ReferenceSerialHandle { stats, task }
}

async fn supervise<Open, Opening, Io>(
    config: ReferenceSerialConfig,
    store: Arc<ReferenceStore>,
    mut open: Open,
    stats: watch::Sender<ReferenceSerialStats>,
) where
    Open: FnMut() -> Opening,
    Opening: Future<Output = io::Result<Io>>,
    Io: AsyncRead + Unpin,
{
    let path = config.path.as_str();
    let mut wait = config.reconnect_min;
    loop {
        match open().await {
            Ok(port) => {
                tracing::info!(
                    path,
                    baud = config.baud_rate,
                    "reference magnetometer port open"
                );
                stats.send_modify(|s| {
                    s.connected = true;
                    s.opens += 1;
                });
                let (ended, got_lines) = read_lines(port, &config, &store, &stats).await;
                let reason = match ended {
                    Ok(()) => "port closed".to_string(),
                    Err(err) => err.to_string(),
                };
                tracing::warn!(path, %reason, retry_in = ?wait, "reference magnetometer port lost");
                stats.send_modify(|s| {
                    s.connected = false;
                    s.last_error = Some(reason);
                });
                if got_lines {
                    wait = config.reconnect_min;
                }
            }
            Err(err) => {
                tracing::warn!(path, error = %err, retry_in = ?wait, "cannot open the reference magnetometer port");
                stats.send_modify(|s| s.last_error = Some(format!("cannot open {path}: {err}")));
            }
        }
        tokio::time::sleep(wait).await;
        wait = (wait * 2).min(config.reconnect_max);
    }
}

/// Reads lines until the port ends or fails; says how, and whether any line came.
async fn read_lines<Io: AsyncRead + Unpin>(
    port: Io,
    config: &ReferenceSerialConfig,
    store: &ReferenceStore,
    stats: &watch::Sender<ReferenceSerialStats>,
) -> (io::Result<()>, bool) {
    let mut lines = FramedRead::new(port, BoundedLineCodec::new(config.max_line_len));
    let mut got_lines = false;
    while let Some(item) = lines.next().await {
        let received_at = Utc::now();
        got_lines = true;
        let result = match item {
            Ok(ReceivedLine::Line(line)) => {
                reading_from_line(&line, config.instrument, received_at)
                    .map_err(|err| format!("{err} in line {line:?}"))
            }
            Ok(ReceivedLine::TooLong { dropped }) => Err(format!(
                "line longer than {} bytes ({dropped} dropped)",
                config.max_line_len
            )),
            Err(err) => return (Err(err), got_lines),
        };
        // A reading the store refuses (a wrong date, older than what is kept) is a bad line
        // like any other: counted and said, not counted as a reading.
        let result =
            result.and_then(|reading| store.push(reading).map_err(|refused| refused.to_string()));
        match result {
            Ok(()) => {
                stats.send_modify(|s| {
                    s.lines += 1;
                    s.readings += 1;
                });
            }
            Err(message) => {
                let mut bad_lines = 0;
                stats.send_modify(|s| {
                    s.lines += 1;
                    s.bad_lines += 1;
                    bad_lines = s.bad_lines;
                });
                if bad_lines <= BAD_LINES_LOGGED || bad_lines % BAD_LINES_LOG_EVERY == 0 {
                    tracing::warn!(path = %config.path, bad_lines, "bad reference line: {message}");
                } else {
                    tracing::debug!(path = %config.path, bad_lines, "bad reference line: {message}");
                }
            }
        }
    }
    (Ok(()), got_lines)
}

#[cfg(test)]
#[path = "serial_tests.rs"]
mod tests;
