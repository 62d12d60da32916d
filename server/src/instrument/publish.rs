//! What the driver makes known: the instrument status (a watch) and every frame (a
//! broadcast). One place applies frames, stops and link changes to the status, so the session
//! and the link supervisor tell the same story.

use std::sync::Arc;

use chrono::{DateTime, Utc};
use taratura_shared::api::instrument::DataGap;
use taratura_shared::api::{FrameCounters, InstrumentStatus, LinkState};
use taratura_shared::coefficients::Coefficients;
use taratura_shared::protocol::command::COEFFICIENTS2_LEN;
use taratura_shared::protocol::{AcquisitionMode, DataFrame, DecoderStats, FRAME_LEN, GpsStatus};
use tokio::sync::{broadcast, watch};

use super::ReceivedFrame;

/// Frames a slow receiver may fall behind before it loses the oldest (about 17 minutes of
/// stream): that receiver's loss, never a reason to hold up the serial task.
pub const FRAME_CHANNEL_CAPACITY: usize = 1024;

/// Gaps kept in the status; older ones are dropped (a flapping cable must not grow it forever).
pub const MAX_GAPS: usize = 1000;

/// The status watch and the frame broadcast of one instrument.
#[derive(Debug)]
pub(crate) struct Published {
    status: watch::Sender<InstrumentStatus>,
    frames: broadcast::Sender<Arc<ReceivedFrame>>,
}

impl Published {
    /// Nothing known yet about the instrument on `port`.
    pub(crate) fn new(port: impl Into<String>) -> Self {
        let (frames, _) = broadcast::channel(FRAME_CHANNEL_CAPACITY);
        Self {
            status: watch::Sender::new(InstrumentStatus::new(port)),
            frames,
        }
    }

    pub(crate) fn subscribe_frames(&self) -> broadcast::Receiver<Arc<ReceivedFrame>> {
        self.frames.subscribe()
    }

    pub(crate) fn subscribe_status(&self) -> watch::Receiver<InstrumentStatus> {
        self.status.subscribe()
    }

    pub(crate) fn status(&self) -> InstrumentStatus {
        self.status.borrow().clone()
    }

    pub(crate) fn port(&self) -> String {
        self.status.borrow().port.clone()
    }

    /// Whether frames are believed to stream.
    pub(crate) fn recording(&self) -> bool {
        self.status.borrow().recording
    }

    /// Why commands cannot be sent now, from the link state.
    pub(crate) fn not_connected_reason(&self) -> String {
        match &self.status.borrow().link {
            LinkState::Disconnected { reason, .. } => reason.clone(),
            LinkState::Connecting { attempt } => format!("opening the port, attempt {attempt}"),
            LinkState::Connected { .. } => "the session has ended".to_string(),
        }
    }

    /// Publishes a received frame: status first (so a receiver of the frame that looks at the
    /// status sees it), then the broadcast. Receivers are notified of status changes only
    /// for changes that matter (link, recording, DAC, GPS, mode, station, gaps), not for the
    /// per-frame counters and temperatures, which are still updated for `status()`.
    pub(crate) fn frame(&self, raw: [u8; FRAME_LEN], frame: DataFrame, stats: DecoderStats) {
        let received_at = Utc::now();
        self.status.send_if_modified(|s| {
            let gps = gps_letter(frame.gps);
            let mut notable = !s.recording
                || s.dac != Some(frame.dac_codes)
                || s.gps.as_deref() != Some(gps)
                || s.mode != Some(frame.mode.byte())
                || s.station != Some(frame.station);
            if !matches!(s.link, LinkState::Connected { .. }) {
                s.link = LinkState::Connected { since: received_at };
                notable = true;
            }
            if let Some(gap) = s.gaps.last_mut().filter(|gap| gap.to.is_none()) {
                gap.to = Some(received_at);
                notable = true;
            }
            s.recording = true;
            s.dac = Some(frame.dac_codes);
            if s.gps.as_deref() != Some(gps) {
                s.gps = Some(gps.to_string());
            }
            s.mode = Some(frame.mode.byte());
            s.supply_v = Some(frame.supply_v());
            s.temp_sensor_c = Some(frame.temp_sensor_c());
            s.temp_electronics_c = Some(frame.temp_electronics_c());
            s.station = Some(frame.station);
            s.last_frame_at = Some(received_at);
            s.counters = FrameCounters::from(&stats);
            notable
        });
        // No receiver is fine: nobody is watching the stream right now.
        let _ = self.frames.send(Arc::new(ReceivedFrame {
            raw,
            frame,
            received_at,
            stats,
        }));
    }

    pub(crate) fn set_link(&self, link: LinkState) {
        self.status.send_modify(|s| s.link = link);
    }

    /// The session ended: acquisition can no longer be seen, a gap starts at the last frame.
    pub(crate) fn link_lost(&self, reason: &str, retry_in_ms: u64) {
        let now = Utc::now();
        self.status.send_modify(|s| {
            if s.recording {
                open_gap(s, format!("link lost: {reason}"));
            }
            s.recording = false;
            s.link = LinkState::Disconnected {
                since: now,
                reason: reason.to_string(),
                retry_in_ms,
            };
        });
    }

    /// No byte for too long while recording: a link problem, though the port is still open.
    pub(crate) fn silent(&self, reason: &str) {
        let now = Utc::now();
        self.status.send_modify(|s| {
            open_gap(s, reason.to_string());
            s.recording = false;
            s.link = LinkState::Disconnected {
                since: now,
                reason: reason.to_string(),
                retry_in_ms: 0,
            };
        });
    }

    /// Acquisition was stopped on purpose (`reason` says for what).
    pub(crate) fn stopped(&self, reason: &str) {
        self.status.send_modify(|s| {
            open_gap(s, reason.to_string());
            s.recording = false;
        });
    }

    /// The instrument confirmed that acquisition started.
    pub(crate) fn started(&self) {
        self.status
            .send_if_modified(|s| !std::mem::replace(&mut s.recording, true));
    }

    pub(crate) fn set_coefficients(&self, block: [f32; COEFFICIENTS2_LEN]) {
        let coefficients = Coefficients::from_protocol_block(block);
        self.status
            .send_modify(|s| s.coefficients = Some(coefficients));
    }

    /// The instrument's set is no longer known (a write was sent but not read back): shown
    /// as unknown rather than as the old set, and read afresh before the next write.
    pub(crate) fn forget_coefficients(&self) {
        self.status
            .send_if_modified(|s| s.coefficients.take().is_some());
    }

    pub(crate) fn set_recorder_status(&self, mode: AcquisitionMode, supply_v: f64) {
        self.status.send_modify(|s| {
            s.mode = Some(mode.byte());
            s.supply_v = Some(supply_v);
        });
    }

    pub(crate) fn set_counters(&self, stats: &DecoderStats) {
        let counters = FrameCounters::from(stats);
        self.status
            .send_if_modified(|s| std::mem::replace(&mut s.counters, counters) != counters);
    }

    pub(crate) fn set_controller(&self, controller: Option<String>) {
        self.status.send_modify(|s| s.controller = controller);
    }
}

/// Starts a gap at the last frame, unless one is already open or no frame was ever received.
fn open_gap(status: &mut InstrumentStatus, reason: String) {
    if status.gaps.last().is_some_and(|gap| gap.to.is_none()) {
        return;
    }
    let Some(from) = status.last_frame_at else {
        return;
    };
    push_gap(&mut status.gaps, from, reason);
}

fn push_gap(gaps: &mut Vec<DataGap>, from: DateTime<Utc>, reason: String) {
    if gaps.len() >= MAX_GAPS {
        gaps.remove(0);
    }
    gaps.push(DataGap {
        from,
        to: None,
        reason,
    });
}

/// The GPS letter as the status shows it (the same letters as the live frames).
fn gps_letter(gps: GpsStatus) -> &'static str {
    match gps {
        GpsStatus::Active => "A",
        GpsStatus::Passive => "P",
        GpsStatus::NoAntenna => "O",
        GpsStatus::ShortedAntenna => "S",
    }
}
