//! The instrument at a glance: link, acquisition, DAC codes, GPS, supply, temperatures, frame
//! counters and who holds control.

use leptos::prelude::*;
use taratura_shared::api::LinkState;

use crate::live::{FeedState, LiveFeed};

/// Reads the live feed from context. No props.
#[component]
pub fn StatusPanel() -> impl IntoView {
    let feed = LiveFeed::use_context();
    let link = move || match feed.status.get().map(|s| s.link) {
        Some(LinkState::Connected { since }) => (
            format!("connected since {}", since.format("%H:%M:%S UT")),
            "ok",
        ),
        Some(LinkState::Connecting { attempt }) => {
            (format!("connecting (attempt {attempt})"), "muted")
        }
        Some(LinkState::Disconnected {
            reason,
            retry_in_ms,
            ..
        }) => (
            format!("disconnected: {reason} — retrying in {retry_in_ms} ms"),
            "bad",
        ),
        None => ("no status yet".to_string(), "muted"),
    };
    let stream = move || match feed.state.get() {
        FeedState::Open => ("receiving".to_string(), "ok"),
        FeedState::Connecting => ("connecting…".to_string(), "muted"),
        FeedState::Closed(why) => (format!("interrupted ({why}); reconnecting"), "bad"),
    };
    let frame = move || feed.last_frame.get();
    let status = move || feed.status.get();

    view! {
        <section class="panel" id="status">
            <h2>"Instrument"</h2>
            <dl class="facts">
                <dt>"Live stream"</dt>
                <dd id="feed-state" class=move || stream().1>{move || stream().0}</dd>
                <dt>"Serial link"</dt>
                <dd id="link-state" class=move || link().1>
                    {move || status().map(|s| s.port).unwrap_or_default()} " " {move || link().0}
                </dd>
                <dt>"Acquisition"</dt>
                <dd id="recording">{move || match status() {
                    Some(s) if s.recording => "recording",
                    Some(_) => "stopped",
                    None => "—",
                }}</dd>
                <dt>"DAC X / Y / Z"</dt>
                <dd id="dac">{move || frame().map(|f| format!("{} / {} / {}", f.dac[0], f.dac[1], f.dac[2])).unwrap_or("—".into())}</dd>
                <dt>"GPS · supply"</dt>
                <dd>{move || frame().map(|f| format!("{} · {:.1} V", gps_text(&f.gps), f.supply_v)).unwrap_or("—".into())}</dd>
                <dt>"Temperature sensor / electronics"</dt>
                <dd>{move || frame().map(|f| format!("{:.2} °C / {:.2} °C", f.temp_sensor_c, f.temp_electronics_c)).unwrap_or("—".into())}</dd>
                <dt>"Frames · resyncs · skipped bytes"</dt>
                <dd id="counters">{move || frame().map(|f| format!("{} · {} · {}", f.counters.frames, f.counters.resyncs, f.counters.skipped_bytes)).unwrap_or("—".into())}</dd>
                <dt>"Control"</dt>
                <dd id="controller">{move || status().and_then(|s| s.controller).unwrap_or("nobody".into())}</dd>
                <Show when=move || { feed.missed.get() > 0 }>
                    <dt>"Missed by this page"</dt>
                    <dd class="bad">{move || feed.missed.get()} " messages (the page was too slow)"</dd>
                </Show>
            </dl>
        </section>
    }
}

fn gps_text(letter: &str) -> &'static str {
    match letter {
        "A" => "GPS active",
        "P" => "GPS passive (no fix)",
        "O" => "no GPS antenna",
        "S" => "GPS antenna cable shorted",
        _ => "GPS state unknown",
    }
}
