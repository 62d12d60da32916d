//! The link supervisor: opens the serial port, runs a session, and when the port fails or
//! disappears records the gap, says so in the status, and reopens it by itself with back-off.

use std::sync::Arc;
use std::time::Duration;

use chrono::Utc;
use taratura_shared::api::LinkState;
use tokio::io::{AsyncRead, AsyncWrite};
use tokio::sync::mpsc;
use tokio::time::Instant;
use tokio_serial::{SerialPortBuilderExt, SerialStream};

use super::codec::LemiCodec;
use super::config::{SerialConfig, SessionConfig};
use super::handle::{COMMAND_QUEUE, InstrumentHandle, Request, reject_while_disconnected};
use super::publish::Published;
use super::session::{SessionEnd, run_session};

/// Starts the driver of the instrument on a serial port. Returns at once; the port is opened
/// (and reopened after failures) by a background task, which ends when the last handle is
/// dropped. Needs a Tokio runtime.
pub fn spawn_serial(config: SerialConfig) -> InstrumentHandle {
    let published = Arc::new(Published::new(config.path.clone()));
    let (sender, requests) = mpsc::channel(COMMAND_QUEUE);
    tokio::spawn(supervise(config, Arc::clone(&published), requests));
    InstrumentHandle::new(published, sender)
}

/// Starts the driver over an already open line (tests, simulators): one session, no
/// reconnection. When the line ends the status says why and commands fail with
/// `NotConnected`. `label` stands for the port path in the status and messages.
pub fn spawn_on_io<T>(io: T, label: impl Into<String>, config: SessionConfig) -> InstrumentHandle
where
    T: AsyncRead + AsyncWrite + Unpin + Send + 'static,
{
    let published = Arc::new(Published::new(label));
    let (sender, mut requests) = mpsc::channel(COMMAND_QUEUE);
    let task_published = Arc::clone(&published);
    published.set_link(LinkState::Connected { since: Utc::now() });
    tokio::spawn(async move {
        let published = task_published;
        let mut codec = LemiCodec::new(config.decoder, config.date_order);
        let end = run_session(io, &mut codec, &published, &mut requests, &config).await;
        if end == SessionEnd::HandlesDropped {
            return;
        }
        published.link_lost(&format!("{}: {end}", published.port()), 0);
        reject_while_disconnected(&mut requests, &published, None).await;
    });
    InstrumentHandle::new(published, sender)
}

async fn supervise(
    config: SerialConfig,
    published: Arc<Published>,
    mut requests: mpsc::Receiver<Request>,
) {
    let mut codec = LemiCodec::new(config.session.decoder, config.session.date_order);
    let mut backoff = config.reconnect.initial;
    let mut attempt = 0;
    loop {
        attempt += 1;
        published.set_link(LinkState::Connecting { attempt });
        let reason = match open(&config) {
            Ok(port) => {
                tracing::info!(port = %config.path, "instrument port open");
                published.set_link(LinkState::Connected { since: Utc::now() });
                attempt = 0;
                backoff = config.reconnect.initial;
                let end =
                    run_session(port, &mut codec, &published, &mut requests, &config.session).await;
                if end == SessionEnd::HandlesDropped {
                    return;
                }
                format!("{}: {end}", config.path)
            }
            Err(error) => format!("cannot open {}: {error}", config.path),
        };
        // Once per outage at warning level: a port absent for hours must not flood the log.
        if attempt <= 1 {
            tracing::warn!(%reason, retry_in_ms = millis(backoff), "instrument link down");
        } else {
            tracing::debug!(%reason, retry_in_ms = millis(backoff), "instrument link still down");
        }
        published.link_lost(&reason, millis(backoff));
        let retry_at = Instant::now() + backoff;
        if !reject_while_disconnected(&mut requests, &published, Some(retry_at)).await {
            return;
        }
        backoff = (backoff * 2).min(config.reconnect.max);
    }
}

fn open(config: &SerialConfig) -> tokio_serial::Result<SerialStream> {
    tokio_serial::new(&config.path, config.baud)
        .data_bits(config.data_bits)
        .parity(config.parity)
        .stop_bits(config.stop_bits)
        .flow_control(config.flow_control)
        .exclusive(config.exclusive)
        .open_native_async()
}

fn millis(duration: Duration) -> u64 {
    u64::try_from(duration.as_millis()).unwrap_or(u64::MAX)
}
