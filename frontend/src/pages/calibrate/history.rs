//! The session's history, newest first, folded away by default: who did what and when (UT),
//! and the server's own notes (DACs set, restarts, writes).

use leptos::prelude::*;
use taratura_shared::api::{CalibrationEventView, CalibrationView};
use taratura_shared::procedure::{Event, Outcome};

use super::steps::short_name;
use crate::i18n::{t, tf};
use taratura_shared::time_text::format_utc;

/// What an entry says, in the page's language where it is a procedure event.
fn describe(entry: &CalibrationEventView) -> String {
    let outcome = match &entry.outcome {
        Some(Outcome::Advanced { completed, .. }) => tf(
            "calibrate.history.completed",
            &[("step", short_name(completed))],
        ),
        Some(Outcome::Rewound { remeasure, .. }) => tf(
            "calibrate.history.rewound",
            &[("step", short_name(remeasure))],
        ),
        Some(Outcome::Aborted) => t("calibrate.history.aborted"),
        Some(Outcome::Observed { .. }) | None => String::new(),
    };
    let event = entry
        .event
        .as_ref()
        .map(|e| t(&format!("calibrate.event.{}", e.kind())));
    let reason = match &entry.event {
        Some(Event::Abort { reason, .. }) => Some(reason.clone()),
        _ => None,
    };
    [event, Some(outcome), reason, entry.note.clone()]
        .into_iter()
        .flatten()
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(" — ")
}

/// The collapsible history of a session.
#[component]
pub fn SessionHistory(
    /// The session shown (the wizard's, or one from the history).
    #[prop(into)]
    view: Signal<Option<CalibrationView>>,
) -> impl IntoView {
    let entries = Memo::new(move |_| {
        view.with(|v| {
            v.as_ref()
                .map(|v| {
                    v.events
                        .iter()
                        .filter(|e| !matches!(e.event, Some(Event::Observation(_))))
                        .cloned()
                        .collect::<Vec<_>>()
                })
                .unwrap_or_default()
        })
    });
    view! {
        <details class="history" id="history">
            <summary>{move || tf("calibrate.history.title", &[("count", entries.with(Vec::len).to_string())])}</summary>
            <ol class="history-list" reversed>
                {move || entries.get().into_iter().rev().map(|e| {
                    let text = describe(&e);
                    view! {
                        <li>
                            <time datetime=e.time.to_rfc3339()>{format_utc(&e.time, "%Y-%m-%d %H:%M:%S")} " " {t("common.ut")}</time>
                            <span class="who">{e.user.clone()}</span>
                            <span class="what">{text}</span>
                        </li>
                    }
                }).collect_view()}
            </ol>
        </details>
    }
}
