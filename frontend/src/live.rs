//! The live feed: one WebSocket to `/api/live` per page, shared by every component through a
//! Leptos context. Reconnects by itself with back-off, so a server restart or a network hiccup
//! on the observatory LAN heals without a reload.

use std::collections::VecDeque;

use futures::StreamExt;
use gloo_net::websocket::Message;
use gloo_net::websocket::futures::WebSocket;
use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{
    CalibrationView, InstrumentStatus, LiveFrame, LiveMessage, LiveSample, ReferenceReading,
};
use taratura_shared::plot::{ReferenceHistory, SampleHistory};

/// Samples kept for the plots: one minute at 10 Hz.
pub const SAMPLES_KEPT: usize = 600;
/// Reference readings kept: ten minutes at 1 Hz.
pub const REFERENCE_KEPT: usize = 600;

/// Whether the page currently receives the live stream.
#[derive(Debug, Clone, PartialEq)]
pub enum FeedState {
    Connecting,
    Open,
    /// Closed; retrying. The text says why.
    Closed(String),
}

/// Everything the live stream has told this page, as signals.
#[derive(Clone, Copy)]
pub struct LiveFeed {
    pub state: RwSignal<FeedState>,
    pub status: RwSignal<Option<InstrumentStatus>>,
    pub last_frame: RwSignal<Option<LiveFrame>>,
    pub samples: RwSignal<VecDeque<LiveSample>>,
    pub reference: RwSignal<VecDeque<ReferenceReading>>,
    /// Messages this page missed because it was too slow (the server says so).
    pub missed: RwSignal<u64>,
    /// The last 24 h of samples for the long plots (bounded: see `taratura_shared::plot`).
    /// Not a signal: it is large, and the plots redraw on [`LiveFeed::history_revision`].
    pub history: StoredValue<SampleHistory>,
    /// The last 24 h of reference readings, likewise.
    pub reference_history: StoredValue<ReferenceHistory>,
    /// Bumped whenever `history` or `reference_history` changes.
    pub history_revision: RwSignal<u64>,
    /// The latest view of a calibration session the server published (or the Calibrate page
    /// fetched): every browser follows the same server-side session.
    pub calibration: RwSignal<Option<CalibrationView>>,
}

impl LiveFeed {
    /// Creates the feed, starts the connection and provides it as context.
    pub fn provide() -> LiveFeed {
        let feed = LiveFeed {
            state: RwSignal::new(FeedState::Connecting),
            status: RwSignal::new(None),
            last_frame: RwSignal::new(None),
            samples: RwSignal::new(VecDeque::with_capacity(SAMPLES_KEPT)),
            reference: RwSignal::new(VecDeque::with_capacity(REFERENCE_KEPT)),
            missed: RwSignal::new(0),
            history: StoredValue::new(SampleHistory::new()),
            reference_history: StoredValue::new(ReferenceHistory::new()),
            history_revision: RwSignal::new(0),
            calibration: RwSignal::new(None),
        };
        provide_context(feed);
        spawn_local(feed.run());
        feed
    }

    pub fn use_context() -> LiveFeed {
        expect_context::<LiveFeed>()
    }

    async fn run(self) {
        let mut delay_ms = 500u32;
        loop {
            self.state.set(FeedState::Connecting);
            match WebSocket::open(&live_url()) {
                Ok(mut ws) => {
                    while let Some(message) = ws.next().await {
                        match message {
                            Ok(Message::Text(text)) => {
                                delay_ms = 500;
                                self.state.set(FeedState::Open);
                                self.apply(&text);
                            }
                            Ok(Message::Bytes(_)) => {}
                            Err(e) => {
                                self.state.set(FeedState::Closed(e.to_string()));
                                break;
                            }
                        }
                    }
                    if self.state.get_untracked() == FeedState::Open {
                        self.state
                            .set(FeedState::Closed("the server closed the stream".into()));
                    }
                }
                Err(e) => self.state.set(FeedState::Closed(format!("{e:?}"))),
            }
            gloo_timers_sleep(delay_ms).await;
            delay_ms = (delay_ms * 2).min(5_000);
        }
    }

    fn apply(&self, text: &str) {
        let Ok(message) = crate::api::decode::<LiveMessage>(text) else {
            leptos::logging::warn!("unreadable live message: {text}");
            return;
        };
        match message {
            LiveMessage::Frame(frame) => {
                self.samples.update(|s| {
                    for sample in &frame.samples {
                        if s.len() == SAMPLES_KEPT {
                            s.pop_front();
                        }
                        s.push_back(*sample);
                    }
                });
                self.history.update_value(|h| {
                    for sample in &frame.samples {
                        h.push(
                            sample.time.timestamp_millis(),
                            sample.variation_nt,
                            sample.field_nt,
                        );
                    }
                });
                self.history_revision.update(|r| *r += 1);
                self.last_frame.set(Some(frame));
            }
            LiveMessage::Reference(reading) => {
                self.reference_history
                    .update_value(|h| h.push(reading.time.timestamp_millis(), reading.f_nt));
                self.history_revision.update(|r| *r += 1);
                self.reference.update(|r| {
                    if r.len() == REFERENCE_KEPT {
                        r.pop_front();
                    }
                    r.push_back(reading);
                });
            }
            LiveMessage::Status(status) => self.status.set(Some(*status)),
            LiveMessage::Lagged { missed } => self.missed.update(|m| *m += missed),
            LiveMessage::Calibration(view) => self.calibration.set(Some(*view)),
        }
    }
}

fn live_url() -> String {
    let location = window().location();
    let scheme = if location.protocol().as_deref() == Ok("https:") {
        "wss"
    } else {
        "ws"
    };
    let host = location.host().unwrap_or_else(|_| "127.0.0.1:8025".into());
    format!("{scheme}://{host}/api/live")
}

/// Waits without blocking the page.
async fn gloo_timers_sleep(ms: u32) {
    let (tx, rx) = futures::channel::oneshot::channel::<()>();
    set_timeout(
        move || {
            let _ = tx.send(());
        },
        std::time::Duration::from_millis(u64::from(ms)),
    );
    let _ = rx.await;
}
