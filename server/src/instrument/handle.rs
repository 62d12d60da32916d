//! The clonable handle everyone else uses: frames, status, commands.

use std::sync::Arc;

use taratura_shared::api::InstrumentStatus;
use tokio::sync::{broadcast, mpsc, oneshot, watch};
use tokio::time::Instant;

use super::ReceivedFrame;
use super::command::{DriverCommand, DriverReply};
use super::error::InstrumentError;
use super::publish::Published;

/// Commands waiting for the session; more callers wait in `execute`.
pub(crate) const COMMAND_QUEUE: usize = 16;

/// A queued command and where its result goes.
#[derive(Debug)]
pub(crate) struct Request {
    pub command: DriverCommand,
    pub issued_at: Instant,
    pub reply: oneshot::Sender<Result<DriverReply, InstrumentError>>,
}

/// Access to one instrument. Cheap to clone; when the last clone is dropped the driver task
/// ends (and closes the port).
#[derive(Debug, Clone)]
pub struct InstrumentHandle {
    published: Arc<Published>,
    requests: mpsc::Sender<Request>,
}

impl InstrumentHandle {
    pub(crate) fn new(published: Arc<Published>, requests: mpsc::Sender<Request>) -> Self {
        Self {
            published,
            requests,
        }
    }

    /// Every frame from now on. A receiver that falls more than
    /// [`FRAME_CHANNEL_CAPACITY`](super::FRAME_CHANNEL_CAPACITY) frames behind gets
    /// `RecvError::Lagged` and loses the oldest; the serial task never waits for it.
    pub fn frames(&self) -> broadcast::Receiver<Arc<ReceivedFrame>> {
        self.published.subscribe_frames()
    }

    /// The status now.
    pub fn status(&self) -> InstrumentStatus {
        self.published.status()
    }

    /// The status, woken on changes that matter (link, recording, DAC codes, coefficients,
    /// GPS, mode, station, gaps, controller); counters and temperatures are current whenever
    /// it is read but do not wake it every frame.
    pub fn status_changes(&self) -> watch::Receiver<InstrumentStatus> {
        self.published.subscribe_status()
    }

    /// Runs a command, after the ones queued before it. Fails fast with
    /// [`InstrumentError::NotConnected`] while the port is down.
    pub async fn execute(&self, command: DriverCommand) -> Result<DriverReply, InstrumentError> {
        let (reply, result) = oneshot::channel();
        let request = Request {
            command,
            issued_at: Instant::now(),
            reply,
        };
        self.requests
            .send(request)
            .await
            .map_err(|_| InstrumentError::DriverStopped)?;
        result.await.map_err(|_| InstrumentError::DriverStopped)?
    }

    /// Shows who holds control of the instrument (who may command it is decided elsewhere).
    pub fn set_controller(&self, controller: Option<String>) {
        self.published.set_controller(controller);
    }

    /// The port path (or label) of the instrument.
    pub fn port(&self) -> String {
        self.published.port()
    }
}

/// Answers queued commands with [`InstrumentError::NotConnected`] until `until` (forever if
/// `None`). Returns false when every handle is gone.
pub(crate) async fn reject_while_disconnected(
    requests: &mut mpsc::Receiver<Request>,
    published: &Published,
    until: Option<Instant>,
) -> bool {
    loop {
        let request = match until {
            Some(until) => match tokio::time::timeout_at(until, requests.recv()).await {
                Ok(request) => request,
                Err(_elapsed) => return true,
            },
            None => requests.recv().await,
        };
        let Some(request) = request else {
            return false;
        };
        let _ = request.reply.send(Err(InstrumentError::NotConnected {
            port: published.port(),
            reason: published.not_connected_reason(),
        }));
    }
}
