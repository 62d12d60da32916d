//! The scalar calibration after part 2: on its step screen, the plan of positions (each face
//! down in a row, the headings in columns, the recorded ones ticked); below the wizard and in
//! the History page, the fit — the nine parameters with their standard uncertainties and 95 %
//! intervals (the fit's own coverage factor), the residual RMS before and after, n, the
//! condition number — the `.def` fields it would change, and that none of it is written.

use leptos::prelude::*;
use taratura_shared::api::CalibrationView;
use taratura_shared::procedure::{StepId, VectorResults as Results};
use taratura_shared::vector::{DefField, NoiseBasis, VectorFit, level_positions};

use super::session::Session;
use super::steps::{format_limit, level_position_words, position_words};
use crate::i18n::{t, tf};

/// Compass words of the headings of `k` per face (4: N, E, S, W).
fn heading_label(degrees: f64) -> String {
    let points = ["n", "ne", "e", "se", "s", "sw", "w", "nw"];
    let eighth = degrees / 45.0;
    if eighth.fract() == 0.0 && (0.0..8.0).contains(&eighth) {
        t(&format!(
            "calibrate.vector.compass.{}",
            points[eighth as usize]
        ))
    } else {
        format!("{}°", format_limit(degrees))
    }
}

/// The positions of the step's plan, on its screen. Reads the session from context.
#[component]
pub fn VectorPlan() -> impl IntoView {
    let session = Session::use_context();
    let plan = Memo::new(move |_| {
        session.view.with(|v| {
            let v = v.as_ref()?;
            let results = v.results.vector.as_ref()?;
            let recorded: Vec<u32> = results.positions.iter().map(|p| p.number).collect();
            let current = match v.step.id {
                StepId::VectorPosition { number } => Some(number),
                _ => None,
            };
            Some((results.orientations, recorded, current))
        })
    });
    move || {
        plan.get().map(|(orientations, recorded, current)| {
            let per_face = orientations / 6;
            let positions = level_positions(per_face);
            let headings: Vec<f64> = positions
                .iter()
                .take(per_face)
                .map(|p| p.heading_deg)
                .collect();
            let done = recorded.len();
            let rows = positions
                .chunks(per_face.max(1))
                .map(|face| {
                    let first = &face[0];
                    let face_words = tf(
                        if first.down.negative {
                            "calibrate.vector.face.up"
                        } else {
                            "calibrate.vector.face.down"
                        },
                        &[("axis", first.down.axis.name().into())],
                    );
                    let axis = first.heading_axis.name().to_string();
                    let cells = face
                        .iter()
                        .map(|p| {
                            let number = p.number as u32;
                            let state = if Some(number) == current {
                                "current"
                            } else if recorded.contains(&number) {
                                "done"
                            } else {
                                "todo"
                            };
                            let words = level_position_words(p);
                            view! {
                                <td class=format!("plan-cell {state}") data-number=number.to_string() title=words>
                                    {number}{(state == "done").then_some(" ✓")}
                                </td>
                            }
                        })
                        .collect_view();
                    view! {
                        <tr>
                            <th scope="row">{face_words}" · "{tf("calibrate.vector.plan.heading_axis", &[("axis", axis)])}</th>
                            {cells}
                        </tr>
                    }
                })
                .collect_view();
            view! {
                <section class="vector-plan" id="vector-plan">
                    <p class="vector-progress">
                        {tf("calibrate.vector.plan.progress", &[("done", done.to_string()), ("total", orientations.to_string())])}
                    </p>
                    <div class="table-scroll">
                        <table class="numbers plan">
                            <thead>
                                <tr>
                                    <th scope="col">{t("calibrate.vector.plan.face")}</th>
                                    {headings.into_iter().map(|h| view! { <th scope="col">{heading_label(h)}</th> }).collect_view()}
                                </tr>
                            </thead>
                            <tbody>{rows}</tbody>
                        </table>
                    </div>
                    <p class="not-written" id="vector-not-written">{t("calibrate.vector.not_written")}</p>
                </section>
            }
        })
    }
}

/// One parameter row: name, value, standard uncertainty, unit, decimals.
struct Row {
    name: String,
    value: f64,
    u: f64,
    unit: &'static str,
    decimals: usize,
}

fn rows(fit: &VectorFit) -> Vec<Row> {
    let mut rows = Vec::with_capacity(9);
    for (a, axis) in ["x", "y", "z"].into_iter().enumerate() {
        rows.push(Row {
            name: format!("s_{axis} − 1"),
            value: (fit.scale[a] - 1.0) * 1e6,
            u: fit.scale_std_error[a] * 1e6,
            unit: "ppm",
            decimals: 2,
        });
    }
    for (a, axis) in ["X", "Y", "Z"].into_iter().enumerate() {
        rows.push(Row {
            name: tf("calibrate.vector.offset", &[("axis", axis.into())]),
            value: fit.offset_nt[a],
            u: fit.offset_std_error_nt[a],
            unit: "nT",
            decimals: 4,
        });
    }
    for (a, angle) in ["xy", "xz", "yz"].into_iter().enumerate() {
        rows.push(Row {
            name: tf("calibrate.vector.angle", &[("angle", angle.into())]),
            value: fit.non_orthogonality_arcmin[a],
            u: fit.non_orthogonality_std_error_arcmin[a],
            unit: "′",
            decimals: 4,
        });
    }
    rows
}

/// A coefficient value in the `.def`'s scientific notation, short.
fn sci(value: Option<f64>) -> String {
    value.map_or_else(|| "—".into(), |v| format!("{v:.6e}"))
}

/// The scalar calibration's results, when it was planned.
#[component]
pub fn VectorResults(
    /// The session shown (the wizard's, or one from the history).
    #[prop(into)]
    view: Signal<Option<CalibrationView>>,
) -> impl IntoView {
    let results =
        Memo::new(move |_| view.with(|v| v.as_ref().and_then(|v| v.results.vector.clone())));
    // Built again when the language changes (the panel's words are read once per build).
    view! {
        {move || {
            let _ = crate::i18n::language();
            results.get().map(|r| view! { <VectorPanel results=r /> })
        }}
    }
}

#[component]
fn VectorPanel(results: Results) -> impl IntoView {
    let record = results.fit.clone();
    let fit = record.as_ref().and_then(|r| r.fit.clone());
    let refused = record.as_ref().and_then(|r| r.refused.clone());
    let def_fields: Vec<DefField> = record.map(|r| r.def_fields).unwrap_or_default();
    let recorded = results.positions.len();
    let total = results.orientations;
    let skipped = results.skipped;
    let inclination = results.inclination_deg;
    let summary = fit.clone().map(|f| {
        let k = f.coverage_factor_95;
        let basis = match f.noise {
            NoiseBasis::Stated => t("calibrate.vector.noise.stated"),
            NoiseBasis::APosteriori => t("calibrate.vector.noise.a_posteriori"),
        };
        let chi2 = f.chi2_per_dof.map_or_else(|| "—".into(), |c| format!("{c:.2}"));
        let parameter_rows = rows(&f)
            .into_iter()
            .map(|row| {
                let d = row.decimals;
                let (v, u) = (row.value, row.u);
                let low = v - k * u;
                let high = v + k * u;
                let name = row.name;
                let key = name.clone();
                view! {
                    <tr data-parameter=key>
                        <th scope="row">{name}</th>
                        <td class="value">{format!("{v:+.d$}")}</td>
                        <td>{format!("{u:.d$}")}</td>
                        <td>{format!("{low:+.d$} … {high:+.d$}")}</td>
                        <td class="unit">{row.unit}</td>
                    </tr>
                }
            })
            .collect_view();
        view! {
            <dl class="facts compact vector-facts">
                <dt>{t("calibrate.vector.n")}</dt><dd id="vector-n">{f.n}</dd>
                <dt>{t("calibrate.vector.rms_before")}</dt><dd>{format!("{:.3} nT", f.uncorrected_rms_nt)}</dd>
                <dt>{t("calibrate.vector.rms_after")}</dt><dd id="vector-rms">{format!("{:.4} nT", f.rms_residual_nt)}</dd>
                <dt>{t("calibrate.vector.condition")}</dt><dd id="vector-condition">{format!("{:.2}", f.condition_number)}</dd>
                <dt>{t("calibrate.vector.noise")}</dt><dd>{format!("{basis} · χ²/ν {chi2}")}</dd>
                <dt>{t("calibrate.vector.common_f")}</dt><dd>{format!("± {:.2} nT", f.common_f_uncertainty_nt)}</dd>
            </dl>
            <div class="table-scroll">
                <table class="numbers vector-parameters" id="vector-parameters">
                    <thead>
                        <tr>
                            <th scope="col">{t("calibrate.vector.parameter")}</th>
                            <th scope="col">{t("calibrate.vector.value")}</th>
                            <th scope="col">{t("calibrate.vector.u")}</th>
                            <th scope="col">{tf("calibrate.vector.interval", &[("k", format!("{k:.2}"))])}</th>
                            <th scope="col">{t("calibrate.vector.unit")}</th>
                        </tr>
                    </thead>
                    <tbody>{parameter_rows}</tbody>
                </table>
            </div>
            <p class="muted explain">{t("calibrate.vector.scale_note")}</p>
        }
    });
    let def_table = (!def_fields.is_empty()).then(|| {
        let lines = def_fields
            .into_iter()
            .map(|field| {
                let name = field.key.def_name();
                let meaning = t(if field.meaning_confirmed {
                    "calibrate.vector.def.known"
                } else {
                    "calibrate.vector.def.to_confirm"
                });
                view! {
                    <tr data-key=name class=if field.meaning_confirmed { "" } else { "unconfirmed" }>
                        <th scope="row">{name}</th>
                        <td>{sci(field.current)}</td>
                        <td>{sci(field.proposed)}</td>
                        <td>{format!("{:+.3e}", field.change)}</td>
                        <td>{format!("{:.1e}", field.std_uncertainty)}</td>
                        <td class="unit">{field.unit}</td>
                        <td class="meaning">{meaning}</td>
                    </tr>
                }
            })
            .collect_view();
        view! {
            <h4>{t("calibrate.vector.def.title")}</h4>
            <div class="table-scroll">
                <table class="numbers vector-def" id="vector-def">
                    <thead>
                        <tr>
                            <th scope="col">{t("calibrate.vector.def.field")}</th>
                            <th scope="col">{t("calibrate.vector.def.now")}</th>
                            <th scope="col">{t("calibrate.vector.def.would_be")}</th>
                            <th scope="col">{t("calibrate.write.change")}</th>
                            <th scope="col">{t("calibrate.vector.u")}</th>
                            <th scope="col">{t("calibrate.vector.unit")}</th>
                            <th scope="col">{t("calibrate.vector.def.meaning")}</th>
                        </tr>
                    </thead>
                    <tbody>{lines}</tbody>
                </table>
            </div>
        }
    });
    let position_rows = results
        .positions
        .iter()
        .map(|p| {
            let words = position_words(p.down, p.heading_axis, p.heading_deg);
            let after = p
                .residual_nt
                .map_or_else(|| "—".into(), |r| format!("{r:+.4}"));
            let direction = p
                .direction_error_deg
                .map_or_else(|| "—".into(), |d| format!("{d:.2}°"));
            view! {
                <tr>
                    <td>{p.number}</td>
                    <th scope="row" class="words">{words}</th>
                    <td>{format!("{:+.3}", p.uncorrected_residual_nt)}</td>
                    <td>{after}</td>
                    <td>{direction}</td>
                </tr>
            }
        })
        .collect_view();
    let status = if skipped {
        tf(
            "calibrate.vector.status_skipped",
            &[("done", recorded.to_string()), ("total", total.to_string())],
        )
    } else {
        tf(
            "calibrate.vector.status",
            &[("done", recorded.to_string()), ("total", total.to_string())],
        )
    };
    view! {
        <details class="results vector-results" id="vector-results" open=true>
            <summary><h3>{move || t("calibrate.vector.title")}</h3></summary>
            <p class="not-written" id="vector-results-not-written"><strong>{t("calibrate.vector.not_written")}</strong></p>
            <p>
                {status}
                {inclination.map(|i| format!(" {}", tf("calibrate.vector.inclination", &[("degrees", format!("{i:.2}"))])))}
            </p>
            {refused.map(|why| view! { <p class="bad" id="vector-refused">{tf("calibrate.vector.refused", &[("reason", why)])}</p> })}
            {(fit.is_none() && record_missing(recorded, total, skipped)).then(|| view! { <p class="muted">{t("calibrate.vector.no_fit_yet")}</p> })}
            {summary}
            {def_table}
            <details class="vector-positions">
                <summary>{tf("calibrate.vector.positions", &[("count", recorded.to_string())])}</summary>
                <div class="table-scroll">
                    <table class="numbers positions-list">
                        <thead>
                            <tr>
                                <th scope="col">"#"</th>
                                <th scope="col">{t("calibrate.vector.position_col")}</th>
                                <th scope="col">{t("calibrate.vector.residual_before")}</th>
                                <th scope="col">{t("calibrate.vector.residual_after")}</th>
                                <th scope="col">{t("calibrate.vector.direction")}</th>
                            </tr>
                        </thead>
                        <tbody>{position_rows}</tbody>
                    </table>
                </div>
            </details>
        </details>
    }
}

/// No fit because the set is not complete yet (not refused).
fn record_missing(recorded: usize, total: usize, skipped: bool) -> bool {
    !skipped && recorded < total
}
