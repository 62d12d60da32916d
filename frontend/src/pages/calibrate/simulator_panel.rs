//! The simulator's controls, for training: the operator's hands on the simulated sensor mount
//! (presets, the brass screws' fine tilts), a magnetic storm and link faults. Shown only when
//! the server runs the simulator (`GET /api/simulator/state` answers) and only to operators.
//! The wizard never moves the sensor itself, and nothing here shows the simulator's truth. A
//! scalar-calibration position is set as the hands would set it on a level plate with a
//! meridian mark: the position's magnetic frame turned by the site's declination, which the
//! panel (the hands, not the session) reads from the simulator.

use leptos::prelude::*;
use leptos::task::spawn_local;
use serde_json::{Value, json};
use taratura_shared::Axis;

use taratura_shared::procedure::StepId;

use super::session::Session;
use super::steps::level_position_words;
use crate::api::{get_json, post_json};
use crate::i18n::{Lang, language, t, tf};
use crate::me::Me;

/// The presets of `POST /api/simulator/orientation`, with their label keys.
const PRESETS: [(&str, &str); 7] = [
    ("x_parallel", "calibrate.sim.preset.x_parallel"),
    ("x_antiparallel", "calibrate.sim.preset.x_antiparallel"),
    ("y_parallel", "calibrate.sim.preset.y_parallel"),
    ("y_antiparallel", "calibrate.sim.preset.y_antiparallel"),
    ("z_parallel", "calibrate.sim.preset.z_parallel"),
    ("z_antiparallel", "calibrate.sim.preset.z_antiparallel"),
    ("meridian", "calibrate.sim.preset.meridian"),
];

/// Fine tilts of a brass screw, arc-minutes.
const TILTS: [f64; 4] = [-5.0, -1.0, 1.0, 5.0];

/// Faults and the amount each is injected with (bytes or seconds).
const FAULTS: [(&str, &str, u32); 6] = [
    ("drop", "bytes", 60),
    ("corrupt", "bytes", 10),
    ("garbage", "bytes", 40),
    ("silent", "seconds", 5),
    ("disconnect", "seconds", 5),
    ("hang_up", "seconds", 3),
];

/// The panel. No props.
#[component]
pub fn SimulatorPanel() -> impl IntoView {
    let me = Me::use_context();
    let session = Session::use_context();
    let available = RwSignal::new(false);
    spawn_local(async move {
        if get_json::<Value>("/api/simulator/state").await.is_ok() {
            available.set(true);
        }
    });
    let message = RwSignal::new(None::<(bool, String)>);
    // A message stays in the language it was written in: a switch of language clears it.
    Effect::new(move |previous: Option<Lang>| {
        let now = language();
        if previous.is_some_and(|p| p != now) {
            message.set(None);
        }
        now
    });
    let fault = RwSignal::new("corrupt".to_string());
    let post = move |path: &'static str, body: Value, done: String| {
        // Cleared first: the message that follows is this request's answer.
        message.set(None);
        spawn_local(async move {
            let result = post_json::<_, Value>(&format!("/api/simulator/{path}"), &body).await;
            message.set(Some(match result {
                Ok(_) => (
                    true,
                    crate::i18n::tf("calibrate.sim.done", &[("what", done)]),
                ),
                Err(e) => (false, e),
            }));
        });
    };

    // The position the wizard names now, if it is a scalar-calibration step.
    let level = Memo::new(move |_| {
        session.view.with(|v| {
            v.as_ref().and_then(|v| match v.step.id {
                StepId::VectorPosition { .. } => v.step.vector_position.clone(),
                _ => None,
            })
        })
    });
    let set_level = move |_| {
        let Some(position) = level.get_untracked() else {
            return;
        };
        message.set(None);
        let words = level_position_words(&position);
        spawn_local(async move {
            let result = async {
                let truth = get_json::<Value>("/api/simulator/truth").await?;
                let declination = truth["site"]["declination_deg"]
                    .as_f64()
                    .ok_or_else(|| "the simulator gives no declination".to_string())?;
                let matrix = position.body_to_ned(declination);
                post_json::<_, Value>("/api/simulator/orientation", &json!({ "matrix": matrix }))
                    .await
            }
            .await;
            message.set(Some(match result {
                Ok(_) => (true, tf("calibrate.sim.done", &[("what", words)])),
                Err(e) => (false, e),
            }));
        });
    };

    view! {
        <Show when=move || available.get() && me.is_operator()>
            <aside class="panel simulator" id="simulator-panel" aria-labelledby="simulator-title">
                <h2 id="simulator-title">{move || t("calibrate.sim.title")}</h2>
                <p class="muted">{move || t("calibrate.sim.intro")}</p>
                <h3>{move || t("calibrate.sim.presets")}</h3>
                <div class="button-grid presets">
                    {PRESETS.into_iter().map(|(preset, key)| view! {
                        <button class="secondary" data-preset=preset
                            on:click=move |_| post("orientation", json!({"preset": preset}), t(key))>
                            {move || t(key)}
                        </button>
                    }).collect_view()}
                </div>
                <Show when=move || level.with(Option::is_some)>
                    <h3>{move || t("calibrate.sim.level")}</h3>
                    <div class="button-row">
                        <button class="secondary" data-sim="vector-position" on:click=set_level>
                            {move || level.with(|p| p.as_ref().map(|p| tf("calibrate.sim.level_set", &[
                                ("number", p.number.to_string()),
                                ("position", level_position_words(p)),
                            ])).unwrap_or_default())}
                        </button>
                    </div>
                </Show>
                <h3>{move || t("calibrate.sim.tilts")}</h3>
                <table class="tilts">
                    <tbody>
                        {Axis::ALL.into_iter().map(|axis| {
                            let about = axis.name().to_lowercase();
                            view! {
                                <tr>
                                    <th scope="row">{move || crate::i18n::tf("calibrate.sim.about", &[("axis", axis.name().into())])}</th>
                                    {TILTS.into_iter().map(|arcmin| {
                                        let about = about.clone();
                                        let label = format!("{arcmin:+.0}′");
                                        let data = format!("{about}:{arcmin:+.0}");
                                        view! {
                                            <td><button class="secondary small" data-tilt=data
                                                on:click=move |_| post("tilt", json!({"about": about, "arcmin": arcmin}),
                                                    format!("{} {label}", axis.name()))>{label.clone()}</button></td>
                                        }
                                    }).collect_view()}
                                </tr>
                            }
                        }).collect_view()}
                    </tbody>
                </table>
                <h3>{move || t("calibrate.sim.storm")}</h3>
                <div class="button-row">
                    <button class="secondary" data-sim="storm-on"
                        on:click=move |_| post("storm", json!({"on": true}), t("calibrate.sim.storm_started"))>
                        {move || t("calibrate.sim.storm_start")}
                    </button>
                    <button class="secondary" data-sim="storm-off"
                        on:click=move |_| post("storm", json!({"on": false}), t("calibrate.sim.storm_stopped"))>
                        {move || t("calibrate.sim.storm_stop")}
                    </button>
                </div>
                <h3>{move || t("calibrate.sim.faults")}</h3>
                <div class="button-row">
                    <label>
                        <span class="sr-only">{move || t("calibrate.sim.fault_kind")}</span>
                        <select id="sim-fault" on:change=move |ev| fault.set(event_target_value(&ev))>
                            {FAULTS.into_iter().map(|(kind, unit, amount)| view! {
                                <option value=kind selected=kind == "corrupt">
                                    {move || format!("{} ({amount} {})", t(&format!("calibrate.sim.fault.{kind}")), t(&format!("calibrate.sim.unit.{unit}")))}
                                </option>
                            }).collect_view()}
                        </select>
                    </label>
                    <button class="secondary" data-sim="fault" on:click=move |_| {
                        let kind = fault.get_untracked();
                        if let Some((kind, unit, amount)) = FAULTS.into_iter().find(|f| f.0 == kind) {
                            let mut body = json!({"kind": kind});
                            body[unit] = json!(amount);
                            post("fault", body, t(&format!("calibrate.sim.fault.{kind}")));
                        }
                    }>{move || t("calibrate.sim.inject")}</button>
                </div>
                {move || message.get().map(|(ok, text)| view! {
                    <p class=if ok { "sim-message ok" } else { "sim-message bad" } id="sim-message" role="status">{text}</p>
                })}
            </aside>
        </Show>
    }
}
