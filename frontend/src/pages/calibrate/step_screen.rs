//! One screen per step: what to do in plain words, the live gauges, the progress of a long
//! action and the step's buttons. The parent re-creates it when the step changes.

use leptos::prelude::*;
use taratura_shared::procedure::StepId;

use super::actions::ActionBar;
use super::busy::BusyPanel;
use super::comparison_form::ComparisonForm;
use super::gauges::LiveGauges;
use super::session::Session;
use super::steps::{instruction, level_position_words, part_name, tag, title};
use super::vector_results::VectorPlan;
use super::write_diff::WriteDiff;
use crate::i18n::{t, tf};
use crate::me::Me;

/// The screen of step `id`. Reads the session from context.
#[component]
pub fn StepScreen(
    /// The step shown.
    id: StepId,
) -> impl IntoView {
    let session = Session::use_context();
    let me = Me::use_context();
    let (axis, position) = match id {
        StepId::Align { axis, position } | StepId::Null { axis, position } => (
            Some(axis.name().to_lowercase()),
            Some(position.name().to_string()),
        ),
        StepId::ReferenceField { axis } | StepId::K2Measure { axis, .. } => {
            (Some(axis.name().to_lowercase()), None)
        }
        // The position's number, for tests and styles.
        StepId::VectorPosition { number } => (None, Some(number.to_string())),
        _ => (None, None),
    };
    let step = Memo::new(move |_| session.view.with(|v| v.as_ref().map(|v| v.step.clone())));
    let abort_reason = Memo::new(move |_| {
        session.view.with(|v| {
            v.as_ref()
                .and_then(|v| v.results.aborted.as_ref().map(|a| a.reason.clone()))
        })
    });
    let total = Memo::new(move |_| {
        session.view.with(|v| {
            v.as_ref()
                .and_then(|v| v.results.vector.as_ref().map(|r| r.orientations))
        })
    });
    let plain = move || {
        step.with(|s| {
            s.as_ref()
                .map(|s| instruction(s, abort_reason.get().as_deref(), total.get()))
                .unwrap_or_default()
        })
    };
    let server_text = move || {
        step.with(|s| {
            s.as_ref()
                .map(|s| s.instruction.clone())
                .unwrap_or_default()
        })
    };
    let hint = move || {
        step.with(|s| {
            let s = s.as_ref()?;
            if let Some(null) = s.suggested_null {
                let StepId::Null { axis, .. } = s.id else {
                    return None;
                };
                return Some(tf(
                    "calibrate.null.suggestion",
                    &[
                        ("axis", axis.name().into()),
                        ("dac", null.dac.to_string()),
                        ("change", format!("{:+}", null.change_codes)),
                        ("reading", format!("{:+.2}", null.predicted_reading_nt)),
                    ],
                ));
            }
            if let Some(position) = &s.vector_position {
                return Some(level_position_words(position));
            }
            s.k2_plan.map(|p| {
                tf(
                    "calibrate.k2.plan",
                    &[
                        ("dac0", p.dac0.to_string()),
                        ("plus", p.dac_plus.to_string()),
                        ("minus", p.dac_minus.to_string()),
                        ("bplus", format!("{:+.0}", p.predicted_plus_nt)),
                        ("bminus", format!("{:+.0}", p.predicted_minus_nt)),
                    ],
                )
            })
        })
    };
    let is_write = matches!(id, StepId::WriteK1 | StepId::WriteK2 { .. });
    let is_end = matches!(id, StepId::Done | StepId::Aborted);
    let is_comparison = matches!(id, StepId::Comparison);
    let is_vector = matches!(id, StepId::VectorPosition { .. });
    let close = move |_| {
        if let Some(id) = session.view.with_untracked(|v| v.as_ref().map(|v| v.id)) {
            session.dismissed.set(Some(id));
        }
    };

    view! {
        <section class=format!("panel step step-{}", tag(&id)) id="step">
            <p class="part">{move || part_name(id.part())}</p>
            <h2 id="step-title" data-step=tag(&id) data-axis=axis data-position=position>{move || title(&id)}</h2>
            <p class="instruction" id="step-instruction">{plain}</p>
            {move || hint().map(|h| view! { <p class="hint" id="step-hint">{h}</p> })}
            <details class="server-instruction">
                <summary>{move || t("calibrate.server_instruction")}</summary>
                <p lang="en">{server_text}</p>
            </details>
            {is_vector.then(|| view! { <VectorPlan /> })}
            <LiveGauges />
            {is_write.then(|| view! {
                <div class="write-preview">
                    <h3>{move || t("calibrate.write.preview")}</h3>
                    <WriteDiff />
                </div>
            })}
            <BusyPanel />
            <Show when=move || is_comparison && me.is_operator() && session.active.get()>
                <ComparisonForm />
            </Show>
            <Show when=move || me.is_operator() && session.active.get()>
                <ActionBar step=id />
            </Show>
            <Show when=move || is_end && me.is_operator()>
                <div class="action">
                    <button class="primary" data-action="new-session" on:click=close>{move || t("calibrate.new_session")}</button>
                </div>
            </Show>
        </section>
    }
}
