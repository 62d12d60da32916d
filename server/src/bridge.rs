//! Carries what the instrument and the reference magnetometer produce to the browsers: every
//! frame, every status change, every reference reading, onto the live stream.

use std::sync::Arc;

use taratura_shared::api::{LiveFrame, LiveMessage};
use taratura_shared::protocol::DEFAULT_TIME_SHIFT;
use tokio::sync::broadcast::error::RecvError;
use tokio::task::JoinHandle;

use crate::AppState;

/// Starts the forwarding tasks; they end with the server.
pub fn spawn(state: Arc<AppState>) -> Vec<JoinHandle<()>> {
    let mut tasks = vec![tokio::spawn(forward_reference(state.clone()))];
    if state.instrument.is_some() {
        tasks.push(tokio::spawn(forward_frames(state.clone())));
        tasks.push(tokio::spawn(forward_status(state)));
    }
    tasks
}

async fn forward_frames(state: Arc<AppState>) {
    let Some(instrument) = state.instrument.clone() else {
        return;
    };
    let mut frames = instrument.frames();
    loop {
        match frames.recv().await {
            Ok(received) => {
                state.set_latest_frame(received.clone());
                match LiveFrame::from_frame(
                    &received.frame,
                    DEFAULT_TIME_SHIFT,
                    received.received_at,
                    &received.stats,
                ) {
                    Some(frame) => {
                        state.live.publish(&LiveMessage::Frame(frame));
                    }
                    None => tracing::warn!("a frame with an impossible GPS time was not streamed"),
                }
            }
            Err(RecvError::Lagged(missed)) => {
                tracing::warn!(missed, "the live stream fell behind the instrument")
            }
            Err(RecvError::Closed) => return,
        }
    }
}

async fn forward_status(state: Arc<AppState>) {
    let Some(instrument) = state.instrument.clone() else {
        return;
    };
    let mut changes = instrument.status_changes();
    loop {
        let status = changes.borrow_and_update().clone();
        state.live.publish(&LiveMessage::Status(Box::new(status)));
        if changes.changed().await.is_err() {
            return;
        }
    }
}

async fn forward_reference(state: Arc<AppState>) {
    let mut readings = state.reference.subscribe();
    loop {
        match readings.recv().await {
            Ok(reading) => {
                state.live.publish(&LiveMessage::Reference(reading));
            }
            Err(RecvError::Lagged(missed)) => {
                tracing::warn!(
                    missed,
                    "the live stream fell behind the reference magnetometer"
                )
            }
            Err(RecvError::Closed) => return,
        }
    }
}
