//! Part 2 per axis: the 45° plot of the last measurement, K (plain, as the report computes it,
//! and drift-corrected, the one used) against |K − 1| ≤ tolerance, and every iteration.

use leptos::prelude::*;
use taratura_shared::Axis;
use taratura_shared::api::CalibrationView;
use taratura_shared::math::k2::K2Iteration;

use super::k2_plot::K2Plot;
use super::write_diff::coefficient_text;
use crate::i18n::{t, tf};

/// `(K − 1)·10⁶`.
fn ppm(k: f64) -> f64 {
    (k - 1.0) * 1e6
}

/// Part 2 results of every axis measured so far.
#[component]
pub fn K2Results(
    /// The session shown (the wizard's, or one from the history).
    #[prop(into)]
    view: Signal<Option<CalibrationView>>,
) -> impl IntoView {
    let axes = Memo::new(move |_| {
        view.with(|v| {
            let Some(v) = v else { return Vec::new() };
            Axis::ALL
                .into_iter()
                .filter_map(|axis| {
                    let r = v.results.k2.get(axis);
                    (!r.iterations.is_empty()).then(|| (axis, r.iterations.clone(), r.converged))
                })
                .collect::<Vec<_>>()
        })
    });
    view! {
        <Show when=move || axes.with(|a| !a.is_empty())>
            <details class="results k2-results" id="k2-results" open=true>
                <summary><h3>{move || t("calibrate.k2.title")}</h3></summary>
                <div class="cards">
                    {move || axes.get().into_iter().map(|(axis, iterations, converged)| view! {
                        <K2AxisCard axis=axis iterations=iterations converged=converged />
                    }).collect_view()}
                </div>
            </details>
        </Show>
    }
}

#[component]
fn K2AxisCard(
    axis: Axis,
    /// Every K measurement of the axis, in order.
    iterations: Vec<K2Iteration>,
    /// The last one is within tolerance.
    converged: bool,
) -> impl IntoView {
    let lower = axis.name().to_lowercase();
    let last = iterations.last().cloned();
    let plot = last
        .as_ref()
        .and_then(|m| m.line.clone())
        .map(|line| view! { <K2Plot line=line id=format!("k2-plot-{lower}") /> });
    let summary = last.map(|m| {
        let tolerance_ppm = m.k_tolerance * 1e6;
        view! {
            <dl class="facts compact k-values">
                <dt>{move || t("calibrate.k2.k")}</dt>
                <dd class=if m.within_tolerance { "ok" } else { "bad" } id=format!("k2-{lower}-k")>
                    {format!("{:.6} ({:+.0} ppm)", m.k, ppm(m.k))}
                </dd>
                <dt>{move || t("calibrate.k2.k_plain")}</dt>
                <dd>{format!("{:.6} ({:+.0} ppm)", m.k_plain, ppm(m.k_plain))}</dd>
                <dt>{move || t("calibrate.k2.tolerance")}</dt>
                <dd>{format!("|K − 1| ≤ {tolerance_ppm:.0} ppm")}</dd>
                <dt>{move || t("calibrate.k2.drift")}</dt>
                <dd>{m.drift.as_ref().map_or("—".into(), |d| format!("{:+.3} / {:+.3} nT", d.drift_plus_nt, d.drift_minus_nt))}</dd>
            </dl>
        }
    });
    let rows = iterations
        .into_iter()
        .map(|m| {
            view! {
                <tr class=if m.within_tolerance { "ok-row" } else { "" }>
                    <td>{m.iteration}</td>
                    <td>{format!("{:.6}", m.k)}</td>
                    <td>{format!("{:.6}", m.k_plain)}</td>
                    <td>{coefficient_text(m.k2_old)}</td>
                    <td>{coefficient_text(m.k2_new)}</td>
                    <td class=if m.within_tolerance { "ok" } else { "bad" }>
                        {move || t(if m.within_tolerance { "common.yes" } else { "common.no" })}
                    </td>
                </tr>
            }
        })
        .collect_view();
    view! {
        <article class="card k2-card" id=format!("k2-{lower}") data-axis=lower.clone()>
            <h4>
                {move || tf("calibrate.k2.axis", &[("axis", axis.name().into())])}
                " "
                <span class=if converged { "badge ok" } else { "badge bad" }>
                    {move || t(if converged { "calibrate.k2.converged" } else { "calibrate.k2.not_converged" })}
                </span>
            </h4>
            {plot}
            {summary}
            <div class="table-scroll">
                <table class="numbers iterations">
                    <thead>
                        <tr>
                            <th scope="col">{move || t("calibrate.k2.iteration")}</th>
                            <th scope="col">"K"</th>
                            <th scope="col">{move || t("calibrate.k2.k_plain_short")}</th>
                            <th scope="col">{move || t("calibrate.k2.k2_old")}</th>
                            <th scope="col">{move || t("calibrate.k2.k2_new")}</th>
                            <th scope="col">{move || t("calibrate.k2.within")}</th>
                        </tr>
                    </thead>
                    <tbody>{rows}</tbody>
                </table>
            </div>
        </article>
    }
}
