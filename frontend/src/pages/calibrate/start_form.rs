//! Starting a session when none is active: a note, the site difference ΔF ± u between the
//! reference pillar and the sensor, whether to plan part 3 and the storm check, and whether to
//! put the DAC codes back at the end. The report's tolerances are the server's defaults.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{CalibrationView, StartCalibration, VectorCalibrationRequest};
use taratura_shared::procedure::SiteDifference;

use super::session::Session;
use crate::api::post_json;
use crate::i18n::t;
use crate::me::Me;

/// A number typed in a field, with `,` accepted as the decimal mark (Italian keyboards).
fn parse_number(text: &str) -> Option<f64> {
    let text = text.trim().replace(',', ".");
    if text.is_empty() {
        return None;
    }
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// The start form (operators), or a note that nothing is running (observers).
#[component]
pub fn StartForm() -> impl IntoView {
    let session = Session::use_context();
    let me = Me::use_context();
    let note = RwSignal::new(String::new());
    let delta_f = RwSignal::new(String::new());
    let delta_f_u = RwSignal::new(String::new());
    let comparison = RwSignal::new(true);
    let storm_check = RwSignal::new(true);
    let restore_dac = RwSignal::new(true);
    let vector = RwSignal::new(false);
    let orientations = RwSignal::new("24".to_string());
    let error = RwSignal::new(None::<String>);
    let sending = RwSignal::new(false);

    let submit = move |ev: leptos::ev::SubmitEvent| {
        ev.prevent_default();
        let site_difference = match (
            delta_f.get_untracked().trim().is_empty(),
            parse_number(&delta_f.get_untracked()),
            parse_number(&delta_f_u.get_untracked()),
        ) {
            (true, _, _) => None,
            (false, Some(delta_f_nt), u) if u.is_none_or(|u| u >= 0.0) => Some(SiteDifference {
                delta_f_nt,
                u_nt: u.unwrap_or(0.0),
            }),
            _ => {
                error.set(Some(t("calibrate.start.bad_delta_f")));
                return;
            }
        };
        let note_text = note.get_untracked().trim().to_string();
        let body = StartCalibration {
            note: (!note_text.is_empty()).then_some(note_text),
            site_difference,
            comparison: Some(comparison.get_untracked()),
            check_field_before_start: Some(storm_check.get_untracked()),
            restore_dac: Some(restore_dac.get_untracked()),
            vector_calibration: vector.get_untracked().then(|| VectorCalibrationRequest {
                orientations: orientations.get_untracked().parse().unwrap_or(24),
            }),
            ..StartCalibration::default()
        };
        sending.set(true);
        error.set(None);
        spawn_local(async move {
            match post_json::<_, CalibrationView>("/api/calibrations", &body).await {
                Ok(view) => session.accept(view),
                Err(message) => error.set(Some(message)),
            }
            sending.set(false);
        });
    };

    view! {
        <section class="panel start" id="start">
            <h2 id="step-title" data-step="none">{move || t("calibrate.start.title")}</h2>
            <Show when=move || me.is_operator()
                fallback=move || view! { <p class="muted" id="no-session">{move || t("calibrate.start.none_running")}</p> }>
                <p>{move || t("calibrate.start.intro")}</p>
                <form id="start-form" on:submit=submit>
                    <label class="field wide">
                        <span>{move || t("calibrate.start.note")}</span>
                        <input id="start-note" type="text" bind:value=note
                            placeholder=move || t("calibrate.start.note_placeholder") />
                    </label>
                    <fieldset class="site-difference">
                        <legend>{move || t("calibrate.start.delta_f")}</legend>
                        <label class="field">
                            <span>"ΔF (nT)"</span>
                            <input id="start-delta-f" type="text" inputmode="decimal" bind:value=delta_f placeholder="0.0" />
                        </label>
                        <label class="field">
                            <span>"u(ΔF) (nT)"</span>
                            <input id="start-delta-f-u" type="text" inputmode="decimal" bind:value=delta_f_u placeholder="0.0" />
                        </label>
                        <p class="muted hint">{move || t("calibrate.start.delta_f_hint")}</p>
                    </fieldset>
                    <label class="check">
                        <input id="start-comparison" type="checkbox" bind:checked=comparison />
                        <span>{move || t("calibrate.start.comparison")}</span>
                    </label>
                    <label class="check">
                        <input id="start-storm-check" type="checkbox" bind:checked=storm_check />
                        <span>{move || t("calibrate.start.storm_check")}</span>
                    </label>
                    <fieldset class="vector-option">
                        <label class="check">
                            <input id="start-vector" type="checkbox" bind:checked=vector />
                            <span>{move || t("calibrate.start.vector")}</span>
                        </label>
                        <label class="field inline">
                            <span>{move || t("calibrate.start.vector_orientations")}</span>
                            <select id="start-vector-orientations" disabled=move || !vector.get()
                                on:change=move |ev| orientations.set(event_target_value(&ev))
                                prop:value=move || orientations.get()>
                                {["12", "24", "48"].into_iter().map(|n| view! {
                                    <option value=n>{move || crate::i18n::tf("calibrate.start.vector_count", &[("count", n.into())])}</option>
                                }).collect_view()}
                            </select>
                        </label>
                        <p class="muted hint">{move || t("calibrate.start.vector_hint")}</p>
                    </fieldset>
                    <label class="check">
                        <input id="start-restore-dac" type="checkbox" bind:checked=restore_dac />
                        <span>{move || t("calibrate.start.restore_dac")}</span>
                    </label>
                    <div class="action">
                        <button type="submit" class="primary big" id="start-calibration" data-action="start"
                            disabled=move || sending.get()>{move || t("calibrate.start.button")}</button>
                        {move || error.get().map(|e| view! { <p class="action-error bad" role="alert" data-for="start">{e}</p> })}
                    </div>
                </form>
            </Show>
        </section>
    }
}
