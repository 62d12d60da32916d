//! A banner above every page that nobody can miss when a link is broken: browser ↔ server (the
//! live WebSocket; the page reconnects by itself, see `live.rs`) and server ↔ instrument
//! (`InstrumentStatus.link`, and frames that stop coming while the link claims to be up).
//! Nothing is shown while both are fine.

use leptos::prelude::*;
use taratura_shared::api::{InstrumentStatus, LinkState, UserInfo};

use crate::api::Fetched;
use crate::i18n::{t, tf};
use crate::live::{FeedState, LiveFeed};
use taratura_shared::time_text::format_utc;

/// Frames come every second (faster with a fast simulator): this long without one while the
/// instrument is said to be connected and acquiring is a broken stream.
const SILENCE_ALARM_MS: f64 = 5_000.0;

/// What the banner says, and how loudly.
#[derive(Debug, Clone, PartialEq)]
enum Alarm {
    /// Red: data are not reaching this page.
    Broken(String),
    /// Amber: a known, expected state (opening the port, acquisition stopped).
    Notice(String),
}

#[component]
pub fn LinkBanner() -> impl IntoView {
    let feed = LiveFeed::use_context();
    let me = Fetched::<UserInfo>::new(|| "/api/me".into());
    let logged_in = move || me.get().is_some_and(|r| r.is_ok());
    let was_open = RwSignal::new(false);
    let now_ms = RwSignal::new(js_sys::Date::now());
    let last_frame_seen = RwSignal::new(None::<f64>);

    Effect::new(move |_| {
        if feed.state.get() == FeedState::Open {
            was_open.set(true);
        }
    });
    Effect::new(move |_| {
        if feed.last_frame.with(Option::is_some) {
            last_frame_seen.set(Some(js_sys::Date::now()));
        }
    });
    // The silence alarm needs a clock that ticks without new data.
    if let Ok(tick) = set_interval_with_handle(
        move || now_ms.set(js_sys::Date::now()),
        std::time::Duration::from_millis(1000),
    ) {
        on_cleanup(move || tick.clear());
    }

    let alarm = move || -> Option<Alarm> {
        if !logged_in() {
            return None;
        }
        match feed.state.get() {
            FeedState::Open => {}
            FeedState::Closed(reason) => {
                return Some(Alarm::Broken(tf(
                    "live.banner.browser_lost",
                    &[("reason", reason)],
                )));
            }
            FeedState::Connecting if was_open.get() => {
                return Some(Alarm::Broken(t("live.banner.browser_reconnecting")));
            }
            FeedState::Connecting => return None,
        }
        let status = feed.status.get()?;
        instrument_alarm(&status, last_frame_seen.get(), now_ms.get())
    };

    view! {
        {move || alarm().map(|alarm| {
            let (class, text) = match alarm {
                Alarm::Broken(text) => ("link-banner broken", text),
                Alarm::Notice(text) => ("link-banner notice", text),
            };
            view! { <div class=class id="link-banner" role="alert">{text}</div> }
        })}
    }
}

fn instrument_alarm(status: &InstrumentStatus, last_seen: Option<f64>, now: f64) -> Option<Alarm> {
    let ut = t("common.ut");
    match &status.link {
        LinkState::Disconnected {
            since,
            reason,
            retry_in_ms,
        } => Some(Alarm::Broken(tf(
            "live.banner.instrument_lost",
            &[
                // The reason names the port already.
                ("time", format_utc(since, "%H:%M:%S")),
                ("ut", ut),
                ("reason", reason.clone()),
                (
                    "seconds",
                    format!("{:.0}", (*retry_in_ms as f64 / 1000.0).ceil()),
                ),
            ],
        ))),
        LinkState::Connecting { attempt } if *attempt > 0 => Some(Alarm::Broken(tf(
            "live.banner.instrument_reconnecting",
            &[
                ("port", status.port.clone()),
                ("attempt", attempt.to_string()),
            ],
        ))),
        LinkState::Connecting { .. } => Some(Alarm::Notice(tf(
            "live.banner.instrument_opening",
            &[("port", status.port.clone())],
        ))),
        LinkState::Connected { .. } if !status.recording => {
            Some(Alarm::Notice(t("live.banner.not_acquiring")))
        }
        LinkState::Connected { .. } => {
            let silent_ms = now - last_seen?;
            (silent_ms > SILENCE_ALARM_MS).then(|| {
                Alarm::Broken(tf(
                    "live.banner.instrument_silent",
                    &[
                        ("seconds", format!("{:.0}", silent_ms / 1000.0)),
                        (
                            "time",
                            status
                                .last_frame_at
                                .map(|t| format_utc(&t, "%H:%M:%S"))
                                .unwrap_or_else(|| "—".into()),
                        ),
                        ("ut", ut),
                    ],
                ))
            })
        }
    }
}
