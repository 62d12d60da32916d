//! The difference between two coefficient sets of an instrument, coefficient by coefficient,
//! in ppm (the shared core's `diff`).

use leptos::prelude::*;
use taratura_shared::api::CoefficientSetView;
use taratura_shared::coefficients::{CoefficientKey, format_vendor_number};

use crate::i18n::{t, tf};
use taratura_shared::time_text::format_utc;

/// The 20 coefficients of set A and set B and their relative difference.
#[component]
pub fn SetDifference(
    /// The earlier choice (column A).
    a: CoefficientSetView,
    /// The later choice (column B).
    b: CoefficientSetView,
) -> impl IntoView {
    let changes = a.coefficients.diff(&b.coefficients);
    let title = tf(
        "history.diff_title",
        &[
            ("a", format_utc(&a.time, "%Y-%m-%d %H:%M")),
            ("b", format_utc(&b.time, "%Y-%m-%d %H:%M")),
        ],
    );
    let rows = CoefficientKey::ALL
        .into_iter()
        .map(|key| {
            let change = changes.iter().find(|c| c.key == key);
            let text = match change {
                None => "—".to_string(),
                Some(c) => match c.relative_change {
                    Some(r) => format!("{:+.1} ppm", r * 1e6),
                    None => format!("{:+e}", c.new - c.old),
                },
            };
            let value = |v: f64| format_vendor_number(v).unwrap_or_else(|| v.to_string());
            view! {
                <tr data-key=key.def_name() class:changed=change.is_some()>
                    <th scope="row">{key.def_name()}</th>
                    <td class="num">{value(a.coefficients.get(key))}</td>
                    <td class="num">{value(b.coefficients.get(key))}</td>
                    <td class="num diff">{text}</td>
                </tr>
            }
        })
        .collect_view();
    view! {
        <section class="set-diff" id="set-diff">
            <h3>{title}</h3>
            <p class="muted">{if changes.is_empty() { t("history.diff_none") } else {
                tf("history.diff_count", &[("n", changes.len().to_string())])
            }}</p>
            <div class="table-scroll">
                <table class="set-diff-table">
                    <thead><tr>
                        <th scope="col">{t("history.col.coefficient")}</th>
                        <th scope="col">"A"</th>
                        <th scope="col">"B"</th>
                        <th scope="col">{t("history.col.change")}</th>
                    </tr></thead>
                    <tbody>{rows}</tbody>
                </table>
            </div>
        </section>
    }
}
