//! Part 1 per axis: the report's K1 beside the refined one, the inputs they came from (DAC
//! codes, reference fields, null residuals, ΔF, transverse readings, UT times) and the
//! standard uncertainty — enough for a colleague to check the number by hand.

use leptos::prelude::*;
use taratura_shared::Axis;
use taratura_shared::api::CalibrationView;
use taratura_shared::math::k1::{K1Correction, K1Result};
use taratura_shared::procedure::Position;

use super::records::{NulledPosition, nulled};
use crate::i18n::{t, tf};
use taratura_shared::time_text::format_utc;

/// What one axis' card shows.
#[derive(Debug, Clone, PartialEq)]
struct K1Card {
    axis: Axis,
    result: K1Result,
    positions: [Option<NulledPosition>; 2],
}

/// `Ft` of each position: the field along the axis plus what the refinements took off.
fn reference_fields(r: &K1Result) -> [f64; 2] {
    let mut f = r.field_along_axis_nt;
    for c in &r.corrections {
        match c {
            K1Correction::Misalignment { loss1_nt, loss2_nt } => {
                f[0] += loss1_nt;
                f[1] += loss2_nt;
            }
            K1Correction::SiteDifference { delta_f_nt } => {
                f[0] += delta_f_nt;
                f[1] += delta_f_nt;
            }
            K1Correction::NullResidual { .. } => {}
        }
    }
    f
}

fn residuals(r: &K1Result) -> Option<[f64; 2]> {
    r.corrections.iter().find_map(|c| match c {
        K1Correction::NullResidual { r1_nt, r2_nt } => Some([*r1_nt, *r2_nt]),
        _ => None,
    })
}

fn delta_f(r: &K1Result) -> Option<f64> {
    r.corrections.iter().find_map(|c| match c {
        K1Correction::SiteDifference { delta_f_nt } => Some(*delta_f_nt),
        _ => None,
    })
}

/// Part 1 results of every axis computed so far.
#[component]
pub fn K1Results(
    /// The session shown (the wizard's, or one from the history).
    #[prop(into)]
    view: Signal<Option<CalibrationView>>,
) -> impl IntoView {
    let cards = Memo::new(move |_| {
        view.with(|v| {
            let Some(v) = v else { return Vec::new() };
            Axis::ALL
                .into_iter()
                .filter_map(|axis| {
                    v.results.k1.get(axis).clone().map(|result| K1Card {
                        axis,
                        result,
                        positions: [
                            nulled(v, axis, Position::Parallel),
                            nulled(v, axis, Position::Antiparallel),
                        ],
                    })
                })
                .collect::<Vec<_>>()
        })
    });
    // Open while part 1 runs and at the end; folded away in part 2 and after, where K2 and the
    // scalar calibration matter.
    let open = move || {
        view.with(|v| {
            v.as_ref().is_none_or(|v| {
                !matches!(
                    v.step.id.part(),
                    taratura_shared::procedure::Part::K2
                        | taratura_shared::procedure::Part::Vector
                        | taratura_shared::procedure::Part::Comparison
                ) || v.status != taratura_shared::api::CalibrationStatus::Active
            })
        })
    };
    view! {
        <Show when=move || cards.with(|c| !c.is_empty())>
            <details class="results k1-results" id="k1-results" open=open>
                <summary><h3>{move || t("calibrate.k1.title")}</h3></summary>
                <div class="cards">
                    {move || cards.get().into_iter().map(|card| view! { <K1AxisCard card=card /> }).collect_view()}
                </div>
            </details>
        </Show>
    }
}

#[component]
fn K1AxisCard(
    /// The axis' result and its recorded positions.
    card: K1Card,
) -> impl IntoView {
    let axis = card.axis;
    let k1 = card.result.k1;
    let lower = axis.name().to_lowercase();
    let card_for_rows = card.clone();
    view! {
        <article class="card" id=format!("k1-{lower}") data-axis=lower.clone()>
            <h4>{move || tf("calibrate.k1.axis", &[("axis", axis.name().into())])}</h4>
            <p class="headline">
                <span class="label">{move || t("calibrate.k1.refined_short")}</span>
                <span class="big-number" id=format!("k1-{lower}-refined")>{format!("{k1:.7}")}</span>
                <span class="unit">{move || t("calibrate.unit.nt_per_code")}</span>
            </p>
            // Closures, so that the labels follow the language switch.
            <dl class="facts compact">
                {move || summary_rows(&card_for_rows).into_iter().map(|(k, v)| view! { <dt>{k}</dt><dd>{v}</dd> }).collect_view()}
            </dl>
            <div class="table-scroll">
                <table class="numbers positions">
                    <thead>
                        <tr>
                            <th scope="col"></th>
                            <th scope="col">{move || t("calibrate.position.parallel")}</th>
                            <th scope="col">{move || t("calibrate.position.antiparallel")}</th>
                        </tr>
                    </thead>
                    <tbody>
                        {move || position_rows(&card).into_iter().map(|(k, a, b)| view! {
                            <tr><th scope="row">{k}</th><td>{a}</td><td>{b}</td></tr>
                        }).collect_view()}
                    </tbody>
                </table>
            </div>
        </article>
    }
}

/// K1 both ways, their difference, the uncertainty and ΔF.
fn summary_rows(card: &K1Card) -> Vec<(String, String)> {
    let r = &card.result;
    vec![
        (t("calibrate.k1.report"), format!("{:.7}", r.k1_report)),
        (t("calibrate.k1.refined"), format!("{:.7}", r.k1)),
        (
            t("calibrate.k1.difference"),
            format!("{:+.1} ppm", r.refined_minus_report_ppm),
        ),
        (
            t("calibrate.k1.uncertainty"),
            format!(
                "{:.7} · {:.1} ppm",
                r.uncertainty.combined_nt_per_code, r.uncertainty.combined_ppm
            ),
        ),
        (
            t("calibrate.k1.delta_f"),
            delta_f(r).map_or("—".into(), |d| format!("{d:+.2}")),
        ),
    ]
}

/// The inputs per position: (label, parallel, antiparallel).
fn position_rows(card: &K1Card) -> Vec<(String, String, String)> {
    let K1Card {
        axis,
        result: r,
        positions,
    } = card;
    let axis = *axis;
    let f = reference_fields(r);
    let res = residuals(r);
    let each = |pick: &dyn Fn(&NulledPosition) -> String| {
        [&positions[0], &positions[1]].map(|p| p.as_ref().map_or("—".into(), pick))
    };
    let [dac1, dac2] = each(&|p| p.dac[axis.index()].to_string());
    let [time1, time2] = each(&|p| format_utc(&p.time, "%H:%M:%S"));
    let [a, b] = axis.transverse();
    let [a1, a2] = each(&|p| format!("{:+.1}", p.reading_nt[a.index()]));
    let [b1, b2] = each(&|p| format!("{:+.1}", p.reading_nt[b.index()]));
    let (r1, r2) = res.map_or(("—".into(), "—".into()), |[x, y]| {
        (format!("{x:+.3}"), format!("{y:+.3}"))
    });
    vec![
        (t("calibrate.k1.dac"), dac1, dac2),
        (
            t("calibrate.k1.ft"),
            format!("{:.2}", f[0]),
            format!("{:.2}", f[1]),
        ),
        (t("calibrate.k1.residuals"), r1, r2),
        (
            tf("calibrate.k1.transverse", &[("axis", a.name().into())]),
            a1,
            a2,
        ),
        (
            tf("calibrate.k1.transverse", &[("axis", b.name().into())]),
            b1,
            b2,
        ),
        (t("calibrate.k1.times"), time1, time2),
    ]
}
