//! The broadcast point of the live stream.

use std::sync::Arc;

use taratura_shared::api::LiveMessage;
use tokio::sync::broadcast;

/// Messages kept for a slow client before it starts losing its oldest ones: 512 messages is
/// over 8 minutes of frames at 1 Hz, and 50 s at the simulator's 10 Hz.
pub const DEFAULT_CAPACITY: usize = 512;

/// Serialises each message once (not once per client) and hands it to every subscriber.
#[derive(Debug, Clone)]
pub struct LiveHub {
    tx: broadcast::Sender<Arc<str>>,
}

impl Default for LiveHub {
    fn default() -> Self {
        Self::new(DEFAULT_CAPACITY)
    }
}

impl LiveHub {
    pub fn new(capacity: usize) -> Self {
        let (tx, _) = broadcast::channel(capacity.max(1));
        LiveHub { tx }
    }

    /// Sends `message` to every connected client; never waits. Returns how many clients it
    /// reached.
    pub fn publish(&self, message: &LiveMessage) -> usize {
        match serde_json::to_string(message) {
            Ok(json) => self.tx.send(Arc::from(json)).unwrap_or(0),
            Err(err) => {
                tracing::error!(error = %err, "live message not serialisable");
                0
            }
        }
    }

    pub fn subscribe(&self) -> broadcast::Receiver<Arc<str>> {
        self.tx.subscribe()
    }

    /// Clients connected right now.
    pub fn clients(&self) -> usize {
        self.tx.receiver_count()
    }
}
