//! Before a write: what the instrument holds now (as the session last knew it) against what the
//! write will leave, in ppm. The same choice as the server's `planned` (server/src/calibration/
//! write.rs): K1 of each calibrated axis; in part 2, K2_new of the axes outside tolerance only.

use leptos::prelude::*;
use taratura_shared::Axis;
use taratura_shared::api::CalibrationView;
use taratura_shared::procedure::StepId;

use super::session::Session;
use crate::i18n::t;

/// One coefficient the write touches.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedChange {
    /// `.def` name, e.g. `K1z`.
    pub name: String,
    pub now: f64,
    pub next: f64,
    /// Whether the write changes it (a K2 within tolerance is kept).
    pub changes: bool,
}

impl PlannedChange {
    /// `(next/now − 1)·10⁶`, or `None` when `now` is 0.
    pub fn ppm(&self) -> Option<f64> {
        (self.now != 0.0).then(|| (self.next / self.now - 1.0) * 1e6)
    }
}

/// The coefficients the current write step would change.
pub fn planned(view: &CalibrationView) -> Vec<PlannedChange> {
    let now = &view.coefficients_now;
    match view.step.id {
        StepId::WriteK1 => Axis::ALL
            .into_iter()
            .map(|axis| {
                let computed = view.results.k1.get(axis).as_ref().map(|r| r.k1);
                PlannedChange {
                    name: format!("K1{}", axis.name().to_lowercase()),
                    now: now.k1(axis),
                    next: computed.unwrap_or(now.k1(axis)),
                    changes: computed.is_some(),
                }
            })
            .collect(),
        StepId::WriteK2 { iteration } => Axis::ALL
            .into_iter()
            .map(|axis| {
                let measured = view
                    .results
                    .k2
                    .get(axis)
                    .iterations
                    .iter()
                    .find(|m| m.iteration == iteration)
                    .filter(|m| !m.within_tolerance)
                    .map(|m| m.k2_new);
                PlannedChange {
                    name: format!("K2{}", axis.name().to_lowercase()),
                    now: now.k2(axis),
                    next: measured.unwrap_or(now.k2(axis)),
                    changes: measured.is_some(),
                }
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// A coefficient with enough digits to see a ppm change.
pub fn coefficient_text(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-2 {
        format!("{v:.7e}")
    } else {
        format!("{v:.7}")
    }
}

/// The table of planned changes of the current write step. Reads the session from context.
#[component]
pub fn WriteDiff() -> impl IntoView {
    let session = Session::use_context();
    let rows = Memo::new(move |_| {
        session
            .view
            .with(|v| v.as_ref().map(planned).unwrap_or_default())
    });
    view! {
        <table class="numbers write-diff" id="write-diff">
            <thead>
                <tr>
                    <th scope="col">{move || t("calibrate.write.coefficient")}</th>
                    <th scope="col">{move || t("calibrate.write.now")}</th>
                    <th scope="col">{move || t("calibrate.write.next")}</th>
                    <th scope="col">{move || t("calibrate.write.change")}</th>
                </tr>
            </thead>
            <tbody>
                {move || rows.get().into_iter().map(|row| {
                    let change = if row.changes {
                        row.ppm().map_or_else(|| "—".into(), |p| format!("{p:+.1} ppm"))
                    } else {
                        t("calibrate.write.kept")
                    };
                    view! {
                        <tr data-coefficient=row.name.clone() class=if row.changes { "changes" } else { "kept" }>
                            <th scope="row">{row.name.clone()}</th>
                            <td>{coefficient_text(row.now)}</td>
                            <td>{coefficient_text(row.next)}</td>
                            <td class="ppm">{change}</td>
                        </tr>
                    }
                }).collect_view()}
            </tbody>
        </table>
    }
}
