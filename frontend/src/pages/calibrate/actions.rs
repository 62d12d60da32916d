//! The buttons of the current step — only those it takes — with the server's answer in words
//! beside the button that failed; Re-measure and Abort for every active step. Rendered only for
//! operators: observers see no command buttons at all.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::CalibrationAction;
use taratura_shared::procedure::StepId;

use super::records::completed_steps;
use super::session::Session;
use super::steps::short_name;
use super::write_diff::WriteDiff;
use crate::components::ConfirmDialog;
use crate::i18n::t;

/// The server's refusal says this when the instrument's coefficients changed under the
/// session (see `server/src/calibration/write.rs`): the operator may write over them.
const CHANGED_MARK: &str = "confirm_changed";

/// A failure and the button it belongs to.
#[derive(Debug, Clone, PartialEq)]
struct Failure {
    action: &'static str,
    message: String,
}

/// The main buttons of a step: (data-action, label key, the action).
fn step_buttons(step: &StepId) -> Vec<(&'static str, &'static str, Option<CalibrationAction>)> {
    match step {
        StepId::Align { .. } | StepId::K2Orient => vec![(
            "confirm",
            "calibrate.action.confirm",
            Some(CalibrationAction::Confirm {}),
        )],
        StepId::Null { .. } => vec![
            (
                "null",
                "calibrate.action.null",
                Some(CalibrationAction::Null {}),
            ),
            (
                "record",
                "calibrate.action.record",
                Some(CalibrationAction::Record {}),
            ),
        ],
        StepId::FieldStability
        | StepId::ReferenceField { .. }
        | StepId::K2Baseline { .. }
        | StepId::K2Measure { .. } => vec![(
            "record",
            "calibrate.action.record",
            Some(CalibrationAction::Record {}),
        )],
        // A write asks first: the dialog sends it.
        StepId::WriteK1 | StepId::WriteK2 { .. } => {
            vec![("write", "calibrate.action.write", None)]
        }
        StepId::VectorPosition { .. } => vec![
            (
                "record",
                "calibrate.action.record_position",
                Some(CalibrationAction::Record {}),
            ),
            (
                "skip",
                "calibrate.action.skip_vector",
                Some(CalibrationAction::Skip {}),
            ),
        ],
        StepId::Comparison => vec![(
            "skip",
            "calibrate.action.skip",
            Some(CalibrationAction::Skip {}),
        )],
        StepId::Done | StepId::Aborted => Vec::new(),
    }
}

/// The action bar of the current step. Reads the session from context; the parent re-creates
/// it when the step changes, which also clears old errors.
#[component]
pub fn ActionBar(
    /// The step the buttons are for.
    step: StepId,
) -> impl IntoView {
    let session = Session::use_context();
    let failure = RwSignal::new(None::<Failure>);
    let sending = session.sending;
    let disabled = move || sending.get() || session.busy.with(Option::is_some);
    let writing = RwSignal::new(None::<bool>); // Some(confirm_changed) while the dialog is open
    let aborting = RwSignal::new(false);
    let abort_reason = RwSignal::new(String::new());
    let remeasure_choice = RwSignal::new(String::new());
    let changed_conflict = RwSignal::new(false);

    let send = move |name: &'static str, action: CalibrationAction| {
        sending.set(true);
        failure.set(None);
        spawn_local(async move {
            let result = session.act(action).await;
            sending.set(false);
            if let Err(message) = result {
                if name == "write" && message.contains(CHANGED_MARK) {
                    changed_conflict.set(true);
                }
                failure.set(Some(Failure {
                    action: name,
                    message,
                }));
            }
        });
    };
    let error_for = move |name: &'static str| {
        move || {
            failure.get().filter(|f| f.action == name).map(|f| {
                view! { <p class="action-error bad" role="alert" data-for=name>{f.message}</p> }
            })
        }
    };

    // Skipping the scalar calibration's remaining positions is the lesser choice of its step.
    let lesser = |name: &str| name == "skip" && matches!(step, StepId::VectorPosition { .. });
    let main_buttons = step_buttons(&step)
        .into_iter()
        .map(|(name, label, action)| {
            let click = move |_| match &action {
                Some(action) => send(name, action.clone()),
                None => writing.set(Some(false)),
            };
            let class = if lesser(name) {
                "secondary big"
            } else {
                "primary big"
            };
            view! {
                <div class="action">
                    <button class=class data-action=name disabled=disabled on:click=click>
                        {move || t(label)}
                    </button>
                    {error_for(name)}
                </div>
            }
        })
        .collect_view();

    let remeasurable = Memo::new(move |_| {
        session
            .view
            .with(|v| v.as_ref().map(completed_steps).unwrap_or_default())
    });
    let remeasure = move |_| {
        let choice = remeasure_choice.get_untracked();
        let picked = remeasurable
            .get_untracked()
            .into_iter()
            .find(|s| serde_json::to_string(s).ok().as_deref() == Some(choice.as_str()));
        match picked {
            Some(step) => send("remeasure", CalibrationAction::Remeasure { step }),
            None => failure.set(Some(Failure {
                action: "remeasure",
                message: t("calibrate.error.pick_step"),
            })),
        }
    };

    view! {
        <section class="actions" id="actions">
            <div class="main-actions">
                {main_buttons}
                <Show when=move || changed_conflict.get()>
                    <div class="action">
                        <button class="danger big" data-action="write-anyway" disabled=disabled
                            on:click=move |_| writing.set(Some(true))>
                            {move || t("calibrate.action.write_anyway")}
                        </button>
                    </div>
                </Show>
            </div>
            {move || session.view.with(|v| v.as_ref().and_then(|v| v.last_error.clone())).map(|e| view! {
                <p class="bad last-error" id="last-error" role="alert">
                    <strong>{t("calibrate.error.last")}</strong> " " {e}
                </p>
            })}
            <div class="side-actions">
                <Show when=move || remeasurable.with(|r| !r.is_empty())>
                    <div class="action remeasure">
                        <label>
                            <span>{move || t("calibrate.remeasure.label")}</span>
                            <select id="remeasure-step" on:change=move |ev| remeasure_choice.set(event_target_value(&ev))
                                prop:value=move || remeasure_choice.get()>
                                <option value="">{move || t("calibrate.remeasure.pick")}</option>
                                {move || remeasurable.get().into_iter().map(|s| {
                                    let value = serde_json::to_string(&s).unwrap_or_default();
                                    view! { <option value=value>{short_name(&s)}</option> }
                                }).collect_view()}
                            </select>
                        </label>
                        <button class="secondary" data-action="remeasure" disabled=disabled on:click=remeasure>
                            {move || t("calibrate.action.remeasure")}
                        </button>
                        {error_for("remeasure")}
                    </div>
                </Show>
                <div class="action abort">
                    // Abort stays enabled while busy: it is how a stuck measurement is stopped.
                    <button class="danger" data-action="abort" disabled=move || sending.get()
                        on:click=move |_| aborting.set(true)>
                        {move || t("calibrate.action.abort")}
                    </button>
                    {error_for("abort")}
                </div>
            </div>
            <Show when=move || writing.get().is_some()>
                <ConfirmDialog
                    id="write-dialog"
                    title=Signal::derive(move || t(if writing.get() == Some(true) { "calibrate.write.title_anyway" } else { "calibrate.write.title" }))
                    confirm_label=Signal::derive(move || t(if writing.get() == Some(true) { "calibrate.action.write_anyway" } else { "calibrate.action.write" }))
                    on_confirm=Callback::new(move |_| {
                        let confirm_changed = writing.get_untracked() == Some(true);
                        writing.set(None);
                        if confirm_changed {
                            changed_conflict.set(false);
                        }
                        send("write", CalibrationAction::Write { confirm_changed });
                    })
                    on_cancel=Callback::new(move |_| writing.set(None))
                >
                    <p>{move || t("calibrate.write.question")}</p>
                    <WriteDiff />
                    <Show when=move || writing.get() == Some(true)>
                        <p class="bad">{move || t("calibrate.write.anyway_warning")}</p>
                    </Show>
                </ConfirmDialog>
            </Show>
            <Show when=move || aborting.get()>
                <ConfirmDialog
                    id="abort-dialog"
                    title=Signal::derive(move || t("calibrate.abort.title"))
                    confirm_label=Signal::derive(move || t("calibrate.action.abort"))
                    on_confirm=Callback::new(move |_| {
                        aborting.set(false);
                        let reason = abort_reason.get_untracked().trim().to_string();
                        send("abort", CalibrationAction::Abort { reason: (!reason.is_empty()).then_some(reason) });
                    })
                    on_cancel=Callback::new(move |_| aborting.set(false))
                >
                    <p>{move || t("calibrate.abort.question")}</p>
                    <label class="field">
                        <span>{move || t("calibrate.abort.reason")}</span>
                        <textarea id="abort-reason" rows="3" bind:value=abort_reason></textarea>
                    </label>
                </ConfirmDialog>
            </Show>
        </section>
    }
}
