//! Writing a set to the instrument: the diff against what it holds (shared diff, ppm / %), the
//! shared plausibility check, a confirmation, then `write_coefficients`. When the server
//! refuses a change over 1 % (or an implausible value) the dialog shows its words and offers
//! the explicit large-change confirmation; nothing else ever sets `allow_large_change`.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{CommandOutcome, CommandRequest, InstrumentCommand, WriteOrigin};
use taratura_shared::coefficients::Coefficients;

use super::editor::{Origin, as_stored, relative_text, show_value};
use crate::api::post_json;
use crate::i18n::{t, tf};

/// The server's limit without confirmation, mirrored to warn before sending.
const LARGE_CHANGE: f64 = 0.01;

/// A set offered for writing, and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Proposal {
    pub coefficients: Coefficients,
    pub origin: Origin,
}

#[derive(Debug, Clone, PartialEq)]
enum Phase {
    Review,
    Writing,
    /// The server refused because of the 1 % rule or plausibility: may be confirmed.
    NeedsConfirmation(String),
    Failed(String),
    Written {
        backup_id: i64,
    },
}

#[component]
pub fn WriteDialog(
    proposal: RwSignal<Option<Proposal>>,
    instrument: Memo<Option<Coefficients>>,
    /// Called with the verified read-back after a successful write.
    on_written: Callback<Coefficients>,
) -> impl IntoView {
    let phase = RwSignal::new(Phase::Review);
    // A new proposal starts a new review.
    Effect::new(move |_| {
        if proposal.with(Option::is_some) {
            phase.set(Phase::Review);
        }
    });
    let close = move || proposal.set(None);
    let send = move |allow_large_change: bool| {
        let Some(p) = proposal.get_untracked() else {
            return;
        };
        phase.set(Phase::Writing);
        let request = CommandRequest {
            command: InstrumentCommand::WriteCoefficients {
                coefficients: p.coefficients,
                allow_large_change,
                origin: Some(write_origin(&p.origin)),
            },
            note: Some(origin_note(&p.origin)),
        };
        spawn_local(async move {
            match post_json::<_, CommandOutcome>("/api/instrument/commands", &request).await {
                Ok(CommandOutcome::CoefficientsWritten {
                    backup_id,
                    read_back,
                    ..
                }) => {
                    phase.set(Phase::Written { backup_id });
                    on_written.run(read_back);
                }
                Ok(other) => phase.set(Phase::Failed(format!("{other:?}"))),
                // The server's words; its refusals name `allow_large_change` when a
                // confirmation would let the write through.
                Err(message) if !allow_large_change && message.contains("allow_large_change") => {
                    phase.set(Phase::NeedsConfirmation(message));
                }
                Err(message) => phase.set(Phase::Failed(message)),
            }
        });
    };

    move || {
        let p = proposal.get()?;
        let held = instrument.get();
        let stored = as_stored(&p.coefficients);
        let changes = held.map(|h| h.diff(&stored)).unwrap_or_default();
        let large: Vec<String> = changes
            .iter()
            .filter(|c| c.exceeds(LARGE_CHANGE))
            .map(|c| c.key.def_name().to_string())
            .collect();
        let implausible: Vec<String> = stored
            .check_plausible()
            .iter()
            .map(|i| format!("{} = {}", i.key.def_name(), show_value(i.value)))
            .collect();
        let nothing_to_do = held.is_some() && changes.is_empty();
        Some(view! {
            <div class="modal-backdrop">
                <div class="modal" role="dialog" aria-modal="true" id="write-dialog" aria-labelledby="write-dialog-title">
                    <h2 id="write-dialog-title">{t("coefficients.write.title")}</h2>
                    <p class="muted">{origin_text(&p.origin)}</p>
                    {held.is_none().then(|| view! { <p class="bad">{t("coefficients.write.no_instrument_set")}</p> })}
                    {nothing_to_do.then(|| view! { <p id="write-nothing">{t("coefficients.write.nothing")}</p> })}
                    {(!changes.is_empty()).then(|| view! {
                        <table class="diff" id="write-diff">
                            <thead><tr>
                                <th>{t("coefficients.col.name")}</th>
                                <th class="num">{t("coefficients.col.instrument")}</th>
                                <th class="num">{t("coefficients.col.new")}</th>
                                <th class="num">{t("coefficients.col.change")}</th>
                            </tr></thead>
                            <tbody>
                                {changes.iter().map(|c| view! {
                                    <tr class:large=c.exceeds(LARGE_CHANGE)>
                                        <td><strong>{c.key.def_name()}</strong></td>
                                        <td class="num mono">{show_value(c.old)}</td>
                                        <td class="num mono">{show_value(c.new)}</td>
                                        <td class="num mono">{relative_text(c).unwrap_or_else(|| t("coefficients.change.from_zero_short"))}</td>
                                    </tr>
                                }).collect_view()}
                            </tbody>
                        </table>
                    })}
                    {(!large.is_empty()).then(|| view! {
                        <p class="warning">{tf("coefficients.write.large", &[("keys", large.join(", "))])}</p>
                    })}
                    {(!implausible.is_empty()).then(|| view! {
                        <p class="warning">{tf("coefficients.write.implausible", &[("list", implausible.join(", "))])}</p>
                    })}
                    <p class="muted">{t("coefficients.write.procedure")}</p>
                    {move || match phase.get() {
                        Phase::Review => view! {
                            <div class="actions">
                                <button on:click=move |_| close()>{t("coefficients.cancel")}</button>
                                <button class="primary" id="confirm-write" disabled=nothing_to_do
                                    on:click=move |_| send(false)>{t("coefficients.write.confirm")}</button>
                            </div>
                        }.into_any(),
                        Phase::Writing => view! {
                            <p class="muted" id="write-progress">{t("coefficients.write.writing")}</p>
                        }.into_any(),
                        Phase::NeedsConfirmation(message) => view! {
                            <div class="server-refusal" id="write-refused">
                                <p class="bad">{tf("coefficients.write.refused", &[("message", message)])}</p>
                                <div class="actions">
                                    <button on:click=move |_| close()>{t("coefficients.cancel")}</button>
                                    <button class="danger" id="confirm-large-change"
                                        on:click=move |_| send(true)>{t("coefficients.write.confirm_large")}</button>
                                </div>
                            </div>
                        }.into_any(),
                        Phase::Failed(message) => view! {
                            <div id="write-failed">
                                <p class="bad">{tf("coefficients.write.failed", &[("message", message)])}</p>
                                <div class="actions"><button on:click=move |_| close()>{t("coefficients.close")}</button></div>
                            </div>
                        }.into_any(),
                        Phase::Written { backup_id } => view! {
                            <div id="write-done">
                                <p class="ok">{tf("coefficients.write.done", &[("backup", backup_id.to_string())])}</p>
                                <div class="actions"><button id="close-write" on:click=move |_| close()>{t("coefficients.close")}</button></div>
                            </div>
                        }.into_any(),
                    }}
                </div>
            </div>
        })
    }
}

fn origin_text(origin: &Origin) -> String {
    match origin {
        Origin::Instrument => t("coefficients.origin.instrument"),
        Origin::File(name) => tf("coefficients.origin.file", &[("file", name.clone())]),
        Origin::Snapshot(id) => tf("coefficients.origin.snapshot", &[("id", id.to_string())]),
        Origin::Edited => t("coefficients.origin.edited"),
    }
}

/// The audit trail's note: where the written set came from (kept in English, like the rest of
/// the audit trail).
/// What the instrument's history records the written set as.
fn write_origin(origin: &Origin) -> WriteOrigin {
    match origin {
        Origin::File(name) => WriteOrigin::Import {
            file: Some(name.clone()),
        },
        Origin::Snapshot(id) => WriteOrigin::Restore { backup: *id },
        // The instrument's own set written back, or a set edited here: typed by a person.
        Origin::Instrument | Origin::Edited => WriteOrigin::Edit,
    }
}

fn origin_note(origin: &Origin) -> String {
    match origin {
        Origin::Instrument => "Coefficients page: the instrument's own set".into(),
        Origin::File(name) => format!("Coefficients page: imported from {name}"),
        Origin::Snapshot(id) => format!("Coefficients page: restore of backup {id}"),
        Origin::Edited => "Coefficients page: edited by hand".into(),
    }
}
