//! The reference magnetometer's total field F (Overhauser / proton, `LiveMessage::Reference`):
//! the latest reading in large digits and its own plot over the chosen span.

use leptos::html::Canvas;
use leptos::prelude::*;
use plotters::style::RGBColor;
use taratura_shared::api::ReferenceSource;
use taratura_shared::plot::{Envelope, ReferenceHistory, min_max_columns};
use web_sys::HtmlCanvasElement;

use super::format::{nt, ut_tenths};
use super::span::Span;
use crate::chart::{ChartLook, draw_envelopes, fit_canvas, plot_columns};
use crate::i18n::{language, t, tf};
use crate::live::LiveFeed;

#[component]
pub fn ReferencePanel(span: RwSignal<Span>) -> impl IntoView {
    let feed = LiveFeed::use_context();
    let canvas = NodeRef::<Canvas>::new();
    let latest = move || feed.reference.with(|r| r.back().cloned());
    let pending = StoredValue::new(false);
    let redraw = move || {
        pending.set_value(false);
        let Some(element) = canvas.get_untracked() else {
            return;
        };
        let (ut, nt) = (t("common.ut"), t("live.unit.nt"));
        let result = feed.reference_history.with_value(|history| {
            draw_reference(history, span.get_untracked(), &element, &ut, &nt)
        });
        if let Err(e) = result {
            leptos::logging::warn!("the reference plot failed: {e}");
        }
    };
    let schedule = move || {
        if !pending.get_value() {
            pending.set_value(true);
            request_animation_frame(redraw);
        }
    };
    Effect::new(move |_| {
        feed.history_revision.track();
        span.track();
        let _ = language();
        schedule();
    });
    let resize = window_event_listener(leptos::ev::resize, move |_| schedule());
    on_cleanup(move || resize.remove());

    view! {
        <section class="panel" id="reference">
            <h2>{move || t("live.reference.title")}</h2>
            <div class="reference-now">
                <div class="big-number" id="reference-f">
                    {move || latest().map(|r| nt(r.f_nt)).unwrap_or_else(|| "—".into())}
                    <span class="unit">" nT"</span>
                </div>
                <div class="reading-sub" id="reference-detail">
                    {move || match latest() {
                        Some(r) => {
                            let mut text = tf(
                                "live.reference.detail",
                                &[("time", ut_tenths(r.time)), ("ut", t("common.ut")), ("source", t(source_key(r.source)))],
                            );
                            if let Some(q) = r.quality {
                                text.push_str(" · ");
                                text.push_str(&tf("live.reference.quality", &[("quality", q.to_string())]));
                            }
                            text
                        }
                        None => t("live.reference.none"),
                    }}
                </div>
            </div>
            <figure class="chart">
                <figcaption>"F (" {move || t("live.unit.nt")} ")"</figcaption>
                <canvas node_ref=canvas class="plot" id="reference-plot"></canvas>
            </figure>
        </section>
    }
}

/// The reference F over the span, decimated like the component plots.
pub fn draw_reference(
    history: &ReferenceHistory,
    span: Span,
    canvas: &HtmlCanvasElement,
    ut: &str,
    nt: &str,
) -> Result<(), String> {
    let Some(ratio) = fit_canvas(canvas) else {
        return Ok(());
    };
    let to = history
        .newest()
        .map_or_else(|| js_sys::Date::now() as i64, |(t, _)| t);
    let from = to - span.millis();
    let width = plot_columns(canvas.width(), ratio);
    let columns: Vec<Option<Envelope>> =
        min_max_columns(history.items_since(from), from, to, width)
            .into_iter()
            .map(|c| c.map(|[e]| e))
            .collect();
    let look = ChartLook {
        colour: RGBColor(0x5a, 0x3e, 0x99),
        y_desc: nt,
        x_desc: ut,
        time_format: span.label_format(),
        min_half_range: 0.5,
        // Overhauser magnetometers read every 1–5 s.
        max_gap_ms: 6_000,
    };
    draw_envelopes(canvas, ratio, from, to, &columns, &look)
}

fn source_key(source: ReferenceSource) -> &'static str {
    match source {
        ReferenceSource::Gsm90 => "live.reference.source.gsm90",
        ReferenceSource::Gsm19 => "live.reference.source.gsm19",
        ReferenceSource::Iaga => "live.reference.source.iaga",
        ReferenceSource::Manual => "live.reference.source.manual",
    }
}
