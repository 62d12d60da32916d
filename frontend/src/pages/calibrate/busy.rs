//! A long action in progress (a reading window, a K sequence, a write): a progress bar, what it
//! is doing, the settling countdown and the time left. Times are instrument seconds — the
//! simulator may run faster than the wall clock, and the session only knows the instrument's.

use leptos::prelude::*;

use super::session::Session;
use crate::i18n::{t, tf};
use taratura_shared::time_text::format_utc;

/// The action's name in words.
fn action_words(action: &str) -> String {
    match action {
        "record" | "null" | "write" | "confirm" | "prepare" | "restore" => {
            t(&format!("calibrate.busy.action.{action}"))
        }
        other => other.to_string(),
    }
}

/// Seconds as "1 min 05 s" or "12 s".
pub fn duration_words(seconds: f64) -> String {
    let s = seconds.max(0.0).ceil() as u64;
    if s >= 60 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{s} s")
    }
}

/// Shown while the session is busy. Reads the session from context.
#[component]
pub fn BusyPanel() -> impl IntoView {
    let session = Session::use_context();
    let busy = session.busy;
    let percent = move || {
        busy.with(|b| {
            b.as_ref()
                .map_or(0.0, |b| b.progress.clamp(0.0, 1.0) * 100.0)
        })
    };
    view! {
        <Show when=move || busy.with(Option::is_some)>
            <section class="busy" id="busy" role="status">
                <div class="busy-head">
                    <span class="busy-action">{move || busy.with(|b| b.as_ref().map(|b| action_words(&b.action)).unwrap_or_default())}</span>
                    <span class="busy-percent">{move || format!("{:.0} %", percent())}</span>
                </div>
                // An SVG bar: its length is an attribute, not a style, so the page's
                // Content-Security-Policy needs no inline styles (docs/security.md).
                <svg class="progress" id="busy-progress" role="progressbar" aria-valuemin="0" aria-valuemax="100"
                    aria-valuenow=move || format!("{:.0}", percent())
                    viewBox="0 0 100 1" preserveAspectRatio="none">
                    <rect class="progress-fill" x="0" y="0" height="1" width=move || format!("{:.1}", percent())></rect>
                </svg>
                <div class="busy-phase" id="busy-phase">{move || busy.with(|b| b.as_ref().map(|b| b.phase.clone()).unwrap_or_default())}</div>
                <dl class="busy-times">
                    <Show when=move || busy.with(|b| b.as_ref().is_some_and(|b| b.settling_remaining_s > 0.0))>
                        <dt>{move || t("calibrate.busy.settling")}</dt>
                        <dd id="busy-settling">{move || busy.with(|b| b.as_ref().map(|b| duration_words(b.settling_remaining_s)).unwrap_or_default())}</dd>
                    </Show>
                    <dt>{move || t("calibrate.busy.remaining")}</dt>
                    <dd id="busy-remaining">{move || busy.with(|b| b.as_ref().map(|b| duration_words(b.remaining_s)).unwrap_or_default())}</dd>
                    <dt>{move || t("calibrate.busy.started_by")}</dt>
                    <dd>{move || busy.with(|b| b.as_ref().map(|b| tf("calibrate.busy.by", &[("user", b.user.clone()), ("time", format_utc(&b.started, "%H:%M:%S"))])).unwrap_or_default())}</dd>
                </dl>
                <p class="muted busy-note">{move || t("calibrate.busy.note")}</p>
            </section>
        </Show>
    }
}
