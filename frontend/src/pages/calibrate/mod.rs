//! The Calibrate page: the server's calibration session as a wizard, one screen per step, for
//! the operator at the sensor mount and for colleagues watching from their own browsers; and,
//! in simulate mode, the simulator's controls beside it.
//!
//! Everything shown is server state (the session view, its live updates): a reload, a second
//! browser or a closed laptop lose nothing.

mod actions;
mod busy;
mod comparison_form;
mod gauges;
mod history;
mod k1_results;
mod k2_plot;
mod k2_results;

/// The wizard's result panels, shown again for a finished session on the History page.
pub(crate) mod results {
    pub(crate) use super::history::SessionHistory;
    pub(crate) use super::k1_results::K1Results;
    pub(crate) use super::k2_results::K2Results;
    pub(crate) use super::vector_results::VectorResults;
}
mod live_checks;
mod records;
mod session;
mod simulator_panel;
mod start_form;
mod step_screen;
mod steps;
mod vector_results;
mod write_diff;

use leptos::prelude::*;

use crate::i18n::{t, tf};
use crate::live::{FeedState, LiveFeed};
use history::SessionHistory;
use k1_results::K1Results;
use k2_results::K2Results;
use session::Session;
use simulator_panel::SimulatorPanel;
use start_form::StartForm;
use step_screen::StepScreen;
use steps::tag;
use taratura_shared::time_text::format_utc;
use vector_results::VectorResults;

/// The guided calibration procedure. No props.
#[component]
pub fn Calibrate() -> impl IntoView {
    let session = Session::provide();
    let has_view = move || session.view.with(Option::is_some);
    view! {
        <div class="calibrate">
            <div class="calibrate-main">
                <FeedWarning />
                {move || session.load_error.get().map(|e| view! {
                    <p class="bad load-error" role="alert">{tf("calibrate.error.load", &[("error", e)])}</p>
                })}
                <Show when=move || session.loaded.get() || has_view()
                    fallback=move || view! { <p class="muted">{move || t("calibrate.loading")}</p> }>
                    <Show when=has_view fallback=StartForm>
                        <Wizard />
                    </Show>
                </Show>
            </div>
            <SimulatorPanel />
        </div>
    }
}

/// The live stream is what keeps this page current: say so when it is interrupted.
#[component]
fn FeedWarning() -> impl IntoView {
    let feed = LiveFeed::use_context();
    view! {
        {move || match feed.state.get() {
            FeedState::Closed(why) => Some(view! {
                <p class="bad feed-warning" role="alert">{tf("calibrate.feed_interrupted", &[("why", why)])}</p>
            }),
            _ => None,
        }}
    }
}

/// The instrument as it identified itself, in the page's language.
fn instrument_words(i: &taratura_shared::api::InstrumentIdentity) -> String {
    let mut words = i.model.clone();
    if let Some(serial) = i.serial_number {
        words.push_str(&format!(" #{serial}"));
    }
    if let Some(station) = i.station {
        words.push(' ');
        words.push_str(&tf(
            "calibrate.session.station",
            &[("station", station.to_string())],
        ));
    }
    if i.serial_number.is_none() && i.station.is_none() {
        words.push(' ');
        words.push_str(&tf("calibrate.session.port", &[("port", i.port.clone())]));
    }
    words
}

/// The session: its heading, the current step's screen, results and history.
#[component]
fn Wizard() -> impl IntoView {
    let session = Session::use_context();
    let head = move || {
        session.view.with(|v| {
            v.as_ref().map(|v| {
                tf(
                    "calibrate.session.head",
                    &[
                        ("id", v.id.to_string()),
                        ("instrument", instrument_words(&v.instrument)),
                        ("operator", v.operator.clone()),
                        ("started", format_utc(&v.started, "%Y-%m-%d %H:%M")),
                    ],
                )
            })
        })
    };
    let note = move || {
        session
            .view
            .with(|v| v.as_ref().and_then(|v| v.note.clone()))
    };
    view! {
        <div class="wizard" id="wizard"
            data-busy=move || (session.busy.with(Option::is_some) || session.sending.get()).to_string()
            data-step=move || session.step.get().map(|s| tag(&s)).unwrap_or("none")>
            <p class="session-head" id="session-head">{head}</p>
            {move || note().map(|n| view! { <p class="session-note muted">{n}</p> })}
            {move || session.step.get().map(|id| view! { <StepScreen id=id /> })}
            <K1Results view=session.view />
            <K2Results view=session.view />
            <VectorResults view=session.view />
            <SessionHistory view=session.view />
        </div>
    }
}
