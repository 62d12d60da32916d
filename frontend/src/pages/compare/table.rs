//! The core's statistics of one comparison, one row per compared pair: mean and standard
//! deviation of the difference, the scale ratio with its standard error in ppm, the offset,
//! the correlation and the fit RMS, and the verdict in words (a ratio these data cannot
//! resolve is said to be so, never shown as a precise number).

use leptos::prelude::*;
use taratura_shared::comparison::ComparisonReport;

use crate::i18n::t;
use taratura_shared::time_text::format_utc;

fn fixed(value: f64, decimals: usize) -> String {
    format!("{value:.decimals$}")
}

#[component]
pub fn StatisticsTable(side: &'static str, report: ComparisonReport) -> impl IntoView {
    let rows = report
        .elements
        .iter()
        .map(|e| {
            let s = &e.stats;
            let name = if e.reference_element == e.candidate_element {
                e.reference_element.clone()
            } else {
                format!("{} ↔ {}", e.candidate_element, e.reference_element)
            };
            let verdict_class = if s.resolvable { "verdict good" } else { "verdict warn" };
            let ratio = if s.resolvable {
                format!("{:.7}", s.scale_ratio)
            } else {
                t("compare.not_resolvable")
            };
            let ppm = if s.resolvable {
                format!(
                    "{:+.0} ± {:.0}",
                    s.scale_error_ppm(),
                    s.scale_ratio_std_error * 1e6
                )
            } else {
                format!("± {:.0}", s.scale_ratio_std_error * 1e6)
            };
            let correlation = s
                .correlation
                .map_or_else(|| "—".to_string(), |c| format!("{c:.6}"));
            view! {
                <tr data-element=e.candidate_element.clone() class="values">
                    <th scope="row">{name}</th>
                    <td class="num">{s.pairs.to_string()}</td>
                    <td class="num">{format!("{} ± {}", fixed(s.mean_difference, 2), fixed(s.mean_difference_std_error, 3))}</td>
                    <td class="num">{fixed(s.std_difference, 3)}</td>
                    <td class="num ratio">{ratio}</td>
                    <td class="num ppm">{ppm}</td>
                    <td class="num">{fixed(s.offset, 2)}</td>
                    <td class="num">{correlation}</td>
                    <td class="num">{fixed(s.fit_rms, 3)}</td>
                </tr>
                // The verdict in words, under its numbers, across the table: a sentence, not
                // a cell to squeeze.
                <tr class="verdict-row" data-verdict=e.candidate_element.clone()>
                    <td></td>
                    <td colspan="8" class=verdict_class>{s.verdict.clone()}</td>
                </tr>
            }
        })
        .collect_view();
    let skipped = report
        .skipped
        .iter()
        .map(|s| view! { <li>{format!("{}: {}", s.element, s.reason)}</li> })
        .collect_view();
    let span = match (report.start, report.end) {
        (Some(a), Some(b)) => format!(
            "{} – {} {}",
            format_utc(&a, "%Y-%m-%d %H:%M:%S"),
            format_utc(&b, "%Y-%m-%d %H:%M:%S"),
            t("common.ut")
        ),
        _ => String::new(),
    };
    let cadence_note = report
        .cadence_note
        .clone()
        .map(|note| view! { <p class="muted cadence-note">{note}</p> });
    view! {
        <p class="muted compare-span">{span}</p>
        {cadence_note}
        <div class="table-scroll">
            <table class="compare-stats" id=format!("{side}-stats")>
                <thead>
                    <tr>
                        <th scope="col">{move || t("compare.col.element")}</th>
                        <th scope="col">{move || t("compare.col.pairs")}</th>
                        <th scope="col">{move || t("compare.col.mean")}</th>
                        <th scope="col">{move || t("compare.col.std")}</th>
                        <th scope="col">{move || t("compare.col.ratio")}</th>
                        <th scope="col">{move || t("compare.col.ppm")}</th>
                        <th scope="col">{move || t("compare.col.offset")}</th>
                        <th scope="col">{move || t("compare.col.correlation")}</th>
                        <th scope="col">{move || t("compare.col.rms")}</th>
                    </tr>
                </thead>
                <tbody>{rows}</tbody>
            </table>
        </div>
        <ul class="muted skipped">{skipped}</ul>
    }
}
