//! The backups the server took before every coefficient write (`GET
//! /api/coefficients/snapshots`), newest first, each exportable as `.def` and — for the
//! operator holding control — restorable through the same diff and confirmation as any write.

use chrono::{DateTime, Utc};
use leptos::prelude::*;
use serde::Deserialize;
use taratura_shared::coefficients::Coefficients;

use super::def_file::download_def;
use super::editor::Origin;
use super::write_dialog::Proposal;
use crate::api::Fetched;
use crate::i18n::{t, tf};
use taratura_shared::time_text::format_utc;

/// One backup as the server lists it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Snapshot {
    pub id: i64,
    pub instrument: String,
    pub time: DateTime<Utc>,
    pub user: String,
    pub reason: String,
    pub coefficients: Coefficients,
}

#[component]
pub fn Snapshots(
    /// Bumped after a write: the list then has one more.
    refresh: RwSignal<u32>,
    #[prop(into)] can_restore: Signal<bool>,
    proposal: RwSignal<Option<Proposal>>,
) -> impl IntoView {
    let list = Fetched::<Vec<Snapshot>>::new(move || {
        refresh.track();
        "/api/coefficients/snapshots".into()
    });
    let error = RwSignal::new(None::<String>);
    view! {
        <section class="panel" id="snapshots">
            <h2>{move || t("coefficients.snapshots.title")}</h2>
            <p class="muted">{move || t("coefficients.snapshots.note")}</p>
            {move || error.get().map(|e| view! { <p class="bad">{e}</p> })}
            <Suspense fallback=move || view! { <p class="muted">{t("coefficients.loading")}</p> }>
                {move || Suspend::new(async move {
                    match list.answer().await {
                        Ok(snapshots) if snapshots.is_empty() => view! {
                            <p class="muted" id="no-snapshots">{t("coefficients.snapshots.none")}</p>
                        }.into_any(),
                        Ok(snapshots) => view! {
                            <table class="snapshots">
                                <thead><tr>
                                    <th>"#"</th>
                                    <th>{t("coefficients.snapshots.time")}</th>
                                    <th>{t("coefficients.snapshots.user")}</th>
                                    <th>{t("coefficients.snapshots.reason")}</th>
                                    <th></th>
                                </tr></thead>
                                <tbody>
                                    {snapshots.into_iter().map(|s| row(s, can_restore, proposal, error)).collect_view()}
                                </tbody>
                            </table>
                        }.into_any(),
                        Err(message) => view! { <p class="bad">{message}</p> }.into_any(),
                    }
                })}
            </Suspense>
        </section>
    }
}

fn row(
    s: Snapshot,
    can_restore: Signal<bool>,
    proposal: RwSignal<Option<Proposal>>,
    error: RwSignal<Option<String>>,
) -> impl IntoView {
    let coefficients = s.coefficients;
    let id = s.id;
    let file = format!(
        "{}_backup{}.def",
        s.instrument.replace(['/', ' '], "_"),
        s.id
    );
    let export = move |_| {
        if let Err(e) = download_def(&coefficients, &file) {
            error.set(Some(tf("coefficients.export_failed", &[("message", e)])));
        }
    };
    let restore = move |_| {
        proposal.set(Some(Proposal {
            coefficients,
            origin: Origin::Snapshot(id),
        }));
    };
    view! {
        <tr id=format!("snapshot-{id}")>
            <td class="muted">{id}</td>
            <td class="mono">{format!("{} {}", format_utc(&s.time, "%Y-%m-%d %H:%M:%S"), t("common.ut"))}</td>
            <td>{s.user.clone()}</td>
            <td>{s.reason.clone()}</td>
            <td class="actions">
                <button on:click=export>{t("coefficients.snapshots.export")}</button>
                <Show when=move || can_restore.get()>
                    <button class="restore" on:click=restore>{t("coefficients.snapshots.restore")}</button>
                </Show>
            </td>
        </tr>
    }
}
