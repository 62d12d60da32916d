//! The instrument's state beside the readings: both links, acquisition, DAC codes, bias,
//! temperatures, supply, GPS, flash, frame counters and who holds control.

use leptos::prelude::*;
use taratura_shared::api::{LinkState, LiveFrame};

use super::format::ut_seconds;
use crate::i18n::{t, tf};
use crate::live::{FeedState, LiveFeed};

#[component]
pub fn InstrumentFacts() -> impl IntoView {
    let feed = LiveFeed::use_context();
    let frame = move || feed.last_frame.get();
    let status = move || feed.status.get();
    let ut = move || t("common.ut");
    let link = move || match status().map(|s| s.link) {
        Some(LinkState::Connected { since }) => (
            tf(
                "live.link.connected",
                &[("time", ut_seconds(since)), ("ut", ut())],
            ),
            "ok",
        ),
        Some(LinkState::Connecting { attempt }) => (
            tf("live.link.connecting", &[("attempt", attempt.to_string())]),
            "muted",
        ),
        Some(LinkState::Disconnected {
            since,
            reason,
            retry_in_ms,
        }) => (
            tf(
                "live.link.disconnected",
                &[
                    ("time", ut_seconds(since)),
                    ("ut", ut()),
                    ("reason", reason),
                    ("seconds", format!("{:.1}", retry_in_ms as f64 / 1000.0)),
                ],
            ),
            "bad",
        ),
        None => (t("live.link.unknown"), "muted"),
    };
    let stream = move || match feed.state.get() {
        FeedState::Open => (t("live.feed.open"), "ok"),
        FeedState::Connecting => (t("live.feed.connecting"), "muted"),
        FeedState::Closed(why) => (tf("live.feed.closed", &[("reason", why)]), "bad"),
    };
    let with_frame = move |show: fn(&LiveFrame) -> String| {
        move || frame().as_ref().map(show).unwrap_or_else(|| "—".into())
    };

    view! {
        <section class="panel" id="status">
            <h2>{move || t("live.facts.title")}</h2>
            <dl class="facts">
                <dt>{move || t("live.facts.feed")}</dt>
                <dd id="feed-state" class=move || stream().1>{move || stream().0}</dd>
                <dt>{move || t("live.facts.link")}</dt>
                <dd id="link-state" class=move || link().1>
                    <span class="port">{move || status().map(|s| s.port).unwrap_or_default()}</span>
                    " " {move || link().0}
                </dd>
                <dt>{move || t("live.facts.last_frame")}</dt>
                // When the server received it (its clock), from the frame itself: the status is
                // only sent when something in it changes.
                <dd id="last-frame">{move || match frame() {
                    Some(f) => format!("{} {}", ut_seconds(f.received_at), ut()),
                    None => "—".into(),
                }}</dd>
                <dt>{move || t("live.facts.acquisition")}</dt>
                <dd id="recording">{move || match status() {
                    Some(s) if s.recording => t("live.facts.recording"),
                    Some(_) => t("live.facts.stopped"),
                    None => "—".into(),
                }}</dd>
                <dt>{move || t("live.facts.dac")}</dt>
                <dd id="dac">{with_frame(|f| format!("{} / {} / {}", f.dac[0], f.dac[1], f.dac[2]))}</dd>
                <dt>{move || t("live.facts.bias")}</dt>
                <dd id="bias">{with_frame(|f| format!("{:.1} / {:.1} / {:.1} nT", f.bias_nt[0], f.bias_nt[1], f.bias_nt[2]))}</dd>
                <dt>{move || t("live.facts.temperatures")}</dt>
                <dd id="temperatures">{with_frame(|f| format!("{:.2} °C / {:.2} °C", f.temp_sensor_c, f.temp_electronics_c))}</dd>
                <dt>{move || t("live.facts.supply")}</dt>
                <dd id="supply">{with_frame(|f| format!("{:.1} V", f.supply_v))}</dd>
                <dt>{move || t("live.facts.gps")}</dt>
                <dd id="gps" class=move || match frame().map(|f| f.gps) { Some(g) if g == "A" => "ok", Some(_) => "bad", None => "" }>
                    {move || frame().map(|f| t(gps_key(&f.gps))).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>{move || t("live.facts.mode")}</dt>
                <dd id="mode">{move || frame().map(|f| format!("{} · {}", t(mode_key(f.mode)), tf("live.facts.flash_free", &[("percent", f.free_flash_percent.to_string())]))).unwrap_or_else(|| "—".into())}</dd>
                <dt>{move || t("live.facts.station")}</dt>
                <dd id="station">{with_frame(|f| f.station.to_string())}</dd>
                <dt>{move || t("live.facts.counters")}</dt>
                <dd id="counters">{with_frame(|f| format!("{} · {} · {} · {}", f.counters.frames, f.counters.resyncs, f.counters.skipped_bytes, f.counters.checksum_mismatches))}</dd>
                <dt>{move || t("live.facts.control")}</dt>
                <dd id="controller">{move || status().and_then(|s| s.controller).unwrap_or_else(|| t("live.facts.nobody"))}</dd>
                <Show when=move || { feed.missed.get() > 0 }>
                    <dt>{move || t("live.facts.missed")}</dt>
                    <dd class="bad">{move || tf("live.facts.missed_count", &[("count", feed.missed.get().to_string())])}</dd>
                </Show>
            </dl>
        </section>
    }
}

fn gps_key(letter: &str) -> &'static str {
    match letter {
        "A" => "live.gps.active",
        "P" => "live.gps.passive",
        "O" => "live.gps.no_antenna",
        "S" => "live.gps.shorted",
        _ => "live.gps.unknown",
    }
}

fn mode_key(mode: u8) -> &'static str {
    match mode {
        1 => "live.mode.flash",
        2 => "live.mode.pc",
        3 => "live.mode.both",
        _ => "live.mode.unknown",
    }
}
