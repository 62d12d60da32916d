//! The step's checks, readable from two metres on a tablet: a big signed number per watched
//! reading, green within the limit and red outside, with a bar showing where the value is
//! against ±limit; the other checks as a short green/red list.

use leptos::prelude::*;
use taratura_shared::procedure::{Precondition, StepDirection};

use super::live_checks::{LiveCheck, is_gauge, live_checks};
use super::session::Session;
use super::steps::{format_limit, position_word};
use crate::i18n::{t, tf};
use crate::live::LiveFeed;

/// The checks' name in the page's language.
pub fn check_name(p: &Precondition) -> String {
    let sign = |d: &StepDirection| d.sign().to_string();
    match p {
        Precondition::OtherDacZero { axis } => tf(
            "calibrate.check.other_dac_zero",
            &[("axis", axis.name().into())],
        ),
        Precondition::TransverseReading { axis } => tf(
            "calibrate.check.transverse",
            &[("axis", axis.name().into())],
        ),
        Precondition::NullReading { axis } => {
            tf("calibrate.check.null", &[("axis", axis.name().into())])
        }
        Precondition::FieldRange => t("calibrate.check.field_range"),
        Precondition::ReferenceSamples { position } => tf(
            "calibrate.check.reference_samples",
            &[("position", position_word(*position))],
        ),
        Precondition::Part2Reading { axis } => {
            tf("calibrate.check.part2", &[("axis", axis.name().into())])
        }
        Precondition::StepCode { axis, direction } => tf(
            "calibrate.check.step_code",
            &[("axis", axis.name().into()), ("sign", sign(direction))],
        ),
        Precondition::StepReading { axis, direction } => tf(
            "calibrate.check.step_reading",
            &[("axis", axis.name().into()), ("sign", sign(direction))],
        ),
        Precondition::InMeasuringRange { axis } => {
            tf("calibrate.check.in_range", &[("axis", axis.name().into())])
        }
        Precondition::DacAtBaseline { axis } => tf(
            "calibrate.check.dac_at_baseline",
            &[("axis", axis.name().into())],
        ),
        Precondition::StepMatchesPlan { axis, direction } => tf(
            "calibrate.check.step_matches_plan",
            &[("axis", axis.name().into()), ("sign", sign(direction))],
        ),
        Precondition::CoefficientMatches { axis, coefficient } => tf(
            "calibrate.check.coefficient_matches",
            &[
                ("axis", axis.name().into()),
                ("coefficient", format!("{coefficient:?}")),
            ],
        ),
        Precondition::ObservationFresh => t("calibrate.check.observation_fresh"),
        Precondition::VectorNull { axis } => tf(
            "calibrate.check.vector_null",
            &[("axis", axis.name().into())],
        ),
        Precondition::VectorDirection => t("calibrate.check.vector_direction"),
        Precondition::VectorReferenceSamples => t("calibrate.check.vector_reference"),
    }
}

/// A stable id for a check's element (`gauge-transverse_reading-y`).
fn check_id(p: &Precondition) -> String {
    let json = serde_json::to_value(p).unwrap_or_default();
    let kind = json["kind"].as_str().unwrap_or("check").to_string();
    let mut id = kind;
    for key in ["axis", "position", "direction", "coefficient"] {
        if let Some(v) = json[key].as_str() {
            id.push('-');
            id.push_str(v);
        }
    }
    id
}

/// The current step's checks, live. Reads the session and the live feed from context.
#[component]
pub fn LiveGauges() -> impl IntoView {
    let session = Session::use_context();
    let feed = LiveFeed::use_context();
    let checks = Memo::new(move |_| {
        session.view.with(|v| {
            v.as_ref().map_or_else(Vec::new, |v| {
                feed.last_frame
                    .with(|f| live_checks(&v.step, &v.checks, f.as_ref()))
            })
        })
    });
    // The list of checks changes only with the step; the values change with every frame.
    let kinds =
        Memo::new(move |_| checks.with(|c| c.iter().map(|c| c.precondition).collect::<Vec<_>>()));
    // The axis being nulled comes first and widest: it is the one the operator watches.
    let gauges = move || {
        let mut list: Vec<Precondition> = kinds.get().into_iter().filter(is_gauge).collect();
        list.sort_by_key(|p| !matches!(p, Precondition::NullReading { .. }));
        list
    };
    // Checks nothing has measured yet (judged by the server on the action's own data) would
    // only show dashes: they are left out until they have a value.
    let known = move |want_ok: bool| {
        checks.with(|c| {
            c.iter()
                .filter(|c| !is_gauge(&c.precondition))
                .filter(|c| c.ok.is_some_and(|ok| ok == want_ok))
                .map(|c| c.precondition)
                .collect::<Vec<_>>()
        })
    };
    let failing = Memo::new(move |_| known(false));
    let passing = Memo::new(move |_| known(true));
    view! {
        <Show when=move || kinds.with(|k| !k.is_empty())>
            <section class="checks" aria-live="off">
                <h3 class="sr-only">{move || t("calibrate.checks")}</h3>
                <div class="gauges">
                    {move || gauges().into_iter()
                        .map(|p| view! { <Gauge precondition=p checks=checks /> })
                        .collect_view()}
                </div>
                <ul class="checklist failing">
                    {move || failing.get().into_iter()
                        .map(|p| view! { <CheckLine precondition=p checks=checks /> })
                        .collect_view()}
                </ul>
                <Show when=move || passing.with(|p| !p.is_empty())>
                    <details class="passing-checks">
                        <summary class="ok">{move || tf("calibrate.checks_passed", &[("count", passing.with(Vec::len).to_string())])}</summary>
                        <ul class="checklist">
                            {move || passing.get().into_iter()
                                .map(|p| view! { <CheckLine precondition=p checks=checks /> })
                                .collect_view()}
                        </ul>
                    </details>
                </Show>
            </section>
        </Show>
    }
}

fn find(checks: &[LiveCheck], p: &Precondition) -> Option<LiveCheck> {
    checks.iter().find(|c| c.precondition == *p).cloned()
}

fn state_class(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "ok",
        Some(false) => "bad",
        None => "unknown",
    }
}

/// One big gauge: the signed reading, the limit, and a bar from −2·limit to +2·limit.
#[component]
fn Gauge(
    /// Which check this gauge shows.
    precondition: Precondition,
    /// The step's live checks.
    checks: Memo<Vec<LiveCheck>>,
) -> impl IntoView {
    let check = Memo::new(move |_| checks.with(|c| find(c, &precondition)));
    let digits = move || {
        check.with(|c| {
            let Some(c) = c else { return "—".to_string() };
            let v = c.signed.or(c.value);
            // Nulling is about a nanotesla: two decimals; aligning about a hundred: one.
            let decimals = if c.limit <= 5.0 { 2 } else { 1 };
            v.map_or_else(|| "—".into(), |v| format!("{v:+.decimals$}"))
        })
    };
    let primary = if matches!(precondition, Precondition::NullReading { .. }) {
        " primary"
    } else {
        ""
    };
    let class = move || {
        format!(
            "gauge{primary} {}",
            state_class(check.with(|c| c.as_ref().and_then(|c| c.ok)))
        )
    };
    // Marker position in percent of the bar (−2·limit … +2·limit), clamped to the ends.
    let marker = move || {
        check.with(|c| {
            let Some(c) = c else { return 50.0 };
            let v = c.signed.or(c.value).unwrap_or(0.0);
            let span = (2.0 * c.limit).max(f64::MIN_POSITIVE);
            (50.0 + v / span * 50.0).clamp(0.0, 100.0)
        })
    };
    let limit = move || {
        check.with(|c| {
            c.as_ref()
                .map(|c| format_limit(c.limit))
                .unwrap_or_default()
        })
    };
    let id = format!("gauge-{}", check_id(&precondition));
    view! {
        <div class=class id=id role="group" aria-label=move || check_name(&precondition)>
            <div class="gauge-name">{move || check_name(&precondition)}</div>
            <div class="gauge-value"><span class="digits">{digits}</span><span class="unit">" nT"</span></div>
            // An SVG bar (0 … 100 across): the marker's place is an attribute, not a style, so
            // the page's Content-Security-Policy needs no inline styles (docs/security.md).
            <svg class="gauge-bar" aria-hidden="true" viewBox="0 0 100 10" preserveAspectRatio="none">
                <rect class="gauge-zone" x="25" y="0" width="50" height="10"></rect>
                <line class="gauge-marker" y1="-3" y2="13"
                    x1=move || format!("{:.1}", marker()) x2=move || format!("{:.1}", marker())></line>
            </svg>
            <div class="gauge-limit">{move || tf("calibrate.gauge.limit", &[("limit", limit())])}</div>
        </div>
    }
}

/// One line of the small checklist: ✓/✗, the name, the value against the limit.
#[component]
fn CheckLine(
    /// Which check this line shows.
    precondition: Precondition,
    /// The step's live checks.
    checks: Memo<Vec<LiveCheck>>,
) -> impl IntoView {
    let check = Memo::new(move |_| checks.with(|c| find(c, &precondition)));
    let ok = move || check.with(|c| c.as_ref().and_then(|c| c.ok));
    let mark = move || match ok() {
        Some(true) => "✓",
        Some(false) => "✗",
        None => "…",
    };
    let value = move || {
        check.with(|c| match c {
            Some(LiveCheck {
                value: Some(v),
                limit,
                ..
            }) => tf(
                "calibrate.check.value_limit",
                &[("value", trim(*v)), ("limit", format_limit(*limit))],
            ),
            Some(c) => tf(
                "calibrate.check.value_limit",
                &[("value", "—".into()), ("limit", format_limit(c.limit))],
            ),
            None => String::new(),
        })
    };
    view! {
        <li class=move || format!("check {}", state_class(ok())) id=format!("check-{}", check_id(&precondition))>
            <span class="mark" aria-hidden="true">{mark}</span>
            <span class="name">{move || check_name(&precondition)}</span>
            <span class="value">{value}</span>
        </li>
    }
}

/// A value with at most two decimals and none when whole.
fn trim(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}
