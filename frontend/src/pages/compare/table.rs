//! The core's statistics of one comparison, one row per compared pair: mean and standard
//! deviation of the difference, the scale ratio with its standard error in ppm, the offset,
//! the correlation and the fit RMS, the clock offset found from the data, and the verdict in
//! words (a ratio or a shift these data cannot resolve is said to be so, never shown as a
//! precise number).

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
            // The clock offset: a number with its error where the data resolve it, the error
            // alone where they do not, a dash where none could be estimated.
            let shift = match (s.time_shift_s, s.time_shift_std_error_s) {
                (Some(shift), Some(error)) if s.time_shift_resolvable => {
                    // No "−0.00": a shift that rounds to zero is shown as zero.
                    let shift = if shift.abs() < 0.005 { 0.0 } else { shift };
                    format!("{shift:+.2} ± {error:.2}")
                }
                (Some(_), Some(error)) => format!("± {error:.2}"),
                _ => "—".to_string(),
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
                    <td class="num shift">{shift}</td>
                </tr>
                // The verdict in words, under its numbers, across the table: a sentence, not
                // a cell to squeeze. Where the table scrolls sideways (a tablet), the sentence
                // stays in view and wraps at the visible width (compare.css).
                <tr class="verdict-row" data-verdict=e.candidate_element.clone()>
                    <td colspan="10" class=verdict_class>
                        <div class="verdict-text">{s.verdict.clone()}</div>
                    </td>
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
                        <th scope="col">{move || t("compare.col.shift")}</th>
                    </tr>
                </thead>
                <tbody>{rows}</tbody>
            </table>
        </div>
        <ul class="muted skipped">{skipped}</ul>
    }
}
