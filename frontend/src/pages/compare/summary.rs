//! Before and after side by side: per element, what the calibration changed in the scale
//! ratio and the mean difference (the report's section 4 in one table).

use leptos::prelude::*;
use taratura_shared::comparison::{ComparisonReport, ElementComparison};

use crate::i18n::t;

fn ratio_text(e: &ElementComparison) -> String {
    let s = &e.stats;
    if s.resolvable {
        format!(
            "{:+.0} ± {:.0} ppm",
            s.scale_error_ppm(),
            s.scale_ratio_std_error * 1e6
        )
    } else {
        format!(
            "{} (± {:.0} ppm)",
            t("compare.not_resolvable"),
            s.scale_ratio_std_error * 1e6
        )
    }
}

fn cells(report: &Option<ComparisonReport>, element: &str) -> (String, String) {
    report
        .as_ref()
        .and_then(|r| r.elements.iter().find(|e| e.candidate_element == element))
        .map_or_else(
            || ("—".to_string(), "—".to_string()),
            |e| {
                (
                    ratio_text(e),
                    format!(
                        "{:.2} ± {:.3} nT",
                        e.stats.mean_difference, e.stats.std_difference
                    ),
                )
            },
        )
}

/// Shown once at least one side has a result.
#[component]
pub fn BeforeAfter(
    before: RwSignal<Option<ComparisonReport>>,
    after: RwSignal<Option<ComparisonReport>>,
) -> impl IntoView {
    move || {
        let (b, a) = (before.get(), after.get());
        if b.is_none() && a.is_none() {
            return None;
        }
        // The candidate's elements, in the order the first report lists them.
        let mut elements: Vec<String> = Vec::new();
        for report in [&b, &a].into_iter().flatten() {
            for e in &report.elements {
                if !elements.contains(&e.candidate_element) {
                    elements.push(e.candidate_element.clone());
                }
            }
        }
        let rows = elements
            .into_iter()
            .map(|element| {
                let (b_ratio, b_mean) = cells(&b, &element);
                let (a_ratio, a_mean) = cells(&a, &element);
                view! {
                    <tr data-element=element.clone()>
                        <th scope="row">{element.clone()}</th>
                        <td class="num before-ratio">{b_ratio}</td>
                        <td class="num">{b_mean}</td>
                        <td class="num after-ratio">{a_ratio}</td>
                        <td class="num">{a_mean}</td>
                    </tr>
                }
            })
            .collect_view();
        Some(view! {
            <section class="panel" id="before-after">
                <h2>{t("compare.summary.title")}</h2>
                <div class="table-scroll">
                    <table class="compare-summary">
                        <thead>
                            <tr>
                                <th rowspan="2" scope="col">{t("compare.col.element")}</th>
                                <th colspan="2" scope="colgroup">{t("compare.before")}</th>
                                <th colspan="2" scope="colgroup">{t("compare.after")}</th>
                            </tr>
                            <tr>
                                <th scope="col">{t("compare.col.ppm")}</th>
                                <th scope="col">{t("compare.summary.mean_std")}</th>
                                <th scope="col">{t("compare.col.ppm")}</th>
                                <th scope="col">{t("compare.summary.mean_std")}</th>
                            </tr>
                        </thead>
                        <tbody>{rows}</tbody>
                    </table>
                </div>
            </section>
        })
    }
}
