//! A session's full record: who, where, when, every step's entry, the K1 results with their
//! inputs and the K2 iterations (the wizard's own panels), with its certificate and its JSON.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{CalibrationStatus, CalibrationView};

use crate::api::{Fetched, get_text};
use crate::i18n::{t, tf};
use crate::pages::calibrate::results::{K1Results, K2Results, SessionHistory, VectorResults};
use crate::pages::coefficients::download_text;
use taratura_shared::time_text::format_utc;

/// The record of session `id`.
#[component]
pub fn SessionRecord(
    /// The session's id on this server.
    id: i64,
) -> impl IntoView {
    let loaded = Fetched::<CalibrationView>::new(move || format!("/api/calibrations/{id}"));
    let view_signal = Signal::derive(move || loaded.get().and_then(Result::ok));
    let export_error = RwSignal::new(None::<String>);
    let export = move |_| {
        spawn_local(async move {
            let result = match get_text(&format!("/api/calibrations/{id}/export")).await {
                Ok(json) => download_text(&json, &format!("taratura-session-{id}.json")),
                Err(e) => Err(e),
            };
            export_error.set(result.err());
        });
    };
    let head = move || {
        loaded.get().map(|answer| match answer {
            Ok(v) => {
                let status = match v.status {
                    CalibrationStatus::Active => t("history.status.active"),
                    CalibrationStatus::Done => t("history.status.done"),
                    CalibrationStatus::Aborted => t("history.status.aborted"),
                };
                let finished = v
                    .finished
                    .map_or("—".to_string(), |f| format_utc(&f, "%Y-%m-%d %H:%M:%S"));
                view! {
                    <dl class="session-facts">
                        <dt>{t("history.fact.status")}</dt><dd>{status}</dd>
                        <dt>{t("history.fact.operator")}</dt><dd>{v.operator.clone()}</dd>
                        <dt>{t("history.fact.observatory")}</dt>
                        <dd>{v.observatory.clone().unwrap_or_else(|| "—".into())}</dd>
                        <dt>{t("history.fact.started")}</dt>
                        <dd>{format!("{} {}", format_utc(&v.started, "%Y-%m-%d %H:%M:%S"), t("common.ut"))}</dd>
                        <dt>{t("history.fact.finished")}</dt><dd>{finished}</dd>
                        <dt>{t("history.fact.entries")}</dt><dd>{v.events_total.max(v.events.len())}</dd>
                    </dl>
                    {v.note.clone().map(|n| view! { <p class="muted">{n}</p> })}
                }
                .into_any()
            }
            Err(e) => view! {
                <p class="bad" role="alert">{tf("history.error.session", &[("reason", e)])}</p>
            }
            .into_any(),
        })
    };
    view! {
        <section class="panel session-record" id="session-record" data-session=id.to_string()>
            <h2>{move || tf("history.session_title", &[("id", id.to_string())])}</h2>
            <div class="record-actions">
                <a class="button" id="certificate-link" href=format!("/api/calibrations/{id}/certificate")
                    target="_blank" rel="noopener">{move || t("history.certificate")}</a>
                <button type="button" id="export-session" on:click=export>{move || t("history.export_json")}</button>
            </div>
            {move || export_error.get().map(|e| view! { <p class="bad" role="alert">{e}</p> })}
            <Suspense fallback=move || view! { <p class="muted">{t("history.loading")}</p> }>
                {head}
            </Suspense>
            <K1Results view=view_signal />
            <K2Results view=view_signal />
            <VectorResults view=view_signal />
            <SessionHistory view=view_signal />
        </section>
    }
}
