//! Feeding a recorder from the instrument's frame broadcast.

use std::sync::Arc;

use chrono::{DateTime, Utc};
use taratura_shared::api::RecordingStatus;
use taratura_shared::protocol::FRAME_LEN;
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::{broadcast, watch};
use tokio::task::JoinHandle;

use super::LemiBinRecorder;

/// A frame as the recorder needs it: the bytes as received and when.
pub trait RecordableFrame: Send + Sync + 'static {
    /// The 153 bytes exactly as received.
    fn raw(&self) -> &[u8; FRAME_LEN];
    /// When the last byte was received (UTC).
    fn received_at(&self) -> DateTime<Utc>;
}

/// The minimal [`RecordableFrame`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedFrame {
    pub raw: [u8; FRAME_LEN],
    pub received_at: DateTime<Utc>,
}

impl RecordableFrame for RecordedFrame {
    fn raw(&self) -> &[u8; FRAME_LEN] {
        &self.raw
    }

    fn received_at(&self) -> DateTime<Utc> {
        self.received_at
    }
}

/// What a recorder did before its broadcast closed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecorderSummary {
    /// Frames written.
    pub recorded: u64,
    /// Frames the recorder fell too far behind to receive: gaps in the recording.
    pub lost: u64,
    /// Frames that could not be written (disk full, folder gone, not a frame).
    pub failed: u64,
}

/// Records every frame of `frames` until the broadcast closes. Lost frames (the recorder fell
/// behind) and write failures are logged and counted, never fatal; file writes run on the
/// blocking pool.
///
/// What it does is published on `health` for the status API.
pub async fn run_recorder<F: RecordableFrame>(
    mut frames: broadcast::Receiver<Arc<F>>,
    mut recorder: LemiBinRecorder,
    health: watch::Sender<RecordingStatus>,
) -> RecorderSummary {
    let mut summary = RecorderSummary::default();
    let mut failing = false;
    loop {
        let frame = match frames.recv().await {
            Ok(frame) => frame,
            Err(RecvError::Lagged(missed)) => {
                summary.lost += missed;
                health.send_modify(|h| h.lost = summary.lost);
                tracing::warn!(
                    missed,
                    lost_total = summary.lost,
                    "recorder fell behind: {missed} frames missing from the recording (a gap)"
                );
                continue;
            }
            Err(RecvError::Closed) => break,
        };
        let write = tokio::task::spawn_blocking(move || {
            let result = recorder.record(frame.raw(), frame.received_at());
            (recorder, result)
        });
        let result;
        (recorder, result) = match write.await {
            Ok(done) => done,
            Err(err) => {
                // The recorder panicked and is gone with its task: nothing more can be written.
                tracing::error!(error = %err, "recorder task failed; recording stopped");
                summary.failed += 1;
                return summary;
            }
        };
        match &result {
            Ok(()) => health.send_modify(|h| {
                h.recorded = summary.recorded + 1;
                h.failing = false;
                h.file = recorder.current_path().map(|p| p.display().to_string());
            }),
            Err(err) => health.send_modify(|h| {
                h.failed = summary.failed + 1;
                h.failing = true;
                h.last_error = Some(err.to_string());
                h.last_error_at = Some(Utc::now());
            }),
        }
        match result {
            Ok(()) => {
                summary.recorded += 1;
                if failing {
                    tracing::info!("recording resumed");
                    failing = false;
                }
            }
            Err(err) => {
                summary.failed += 1;
                // Logged once per run of failures: a full disk would otherwise log every second.
                if !failing {
                    tracing::error!(error = %err, "cannot record frame; retrying with the next one");
                    failing = true;
                }
            }
        }
    }
    tracing::info!(?summary, "recording ended");
    summary
}

/// [`run_recorder`] as a task, with the receiver of its health.
pub fn spawn_recorder<F: RecordableFrame>(
    frames: broadcast::Receiver<Arc<F>>,
    recorder: LemiBinRecorder,
) -> (
    JoinHandle<RecorderSummary>,
    watch::Receiver<RecordingStatus>,
) {
    let (health, watcher) = watch::channel(RecordingStatus::default());
    (
        tokio::spawn(run_recorder(frames, recorder, health)),
        watcher,
    )
}
