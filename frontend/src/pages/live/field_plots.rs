//! The three components over the chosen span, one canvas per axis, min/max-decimated to one
//! envelope per pixel column (see `taratura_shared::plot`). Redraws are coalesced to one per
//! animation frame: at a 10× simulator rate frames come faster than the eye needs them.

use leptos::html::Canvas;
use leptos::prelude::*;
use taratura_shared::Axis;
use taratura_shared::plot::{ColumnCache, Envelope, SampleHistory};
use web_sys::HtmlCanvasElement;

use super::quantity::Quantity;
use super::span::Span;
pub use crate::chart::axis_colour;
use crate::chart::{ChartLook, draw_envelopes, fit_canvas, plot_columns};
use crate::i18n::{language, t};
use crate::live::LiveFeed;

#[component]
pub fn FieldPlots(span: RwSignal<Span>, quantity: RwSignal<Quantity>) -> impl IntoView {
    let feed = LiveFeed::use_context();
    let canvases = Axis::ALL.map(|_| NodeRef::<Canvas>::new());
    let pending = StoredValue::new(false);
    // Complete columns of the last redraw: only new data are decimated on the next.
    let cache = StoredValue::new(ColumnCache::new());
    let redraw = move || {
        pending.set_value(false);
        let Some(elements) = collect(&canvases) else {
            return;
        };
        let (ut, nt) = (t("common.ut"), t("live.unit.nt"));
        let result = feed.history.with_value(|history| {
            cache
                .try_update_value(|cache| {
                    draw_axes(
                        history,
                        cache,
                        span.get_untracked(),
                        quantity.get_untracked(),
                        &elements,
                        &ut,
                        &nt,
                    )
                })
                .unwrap_or(Ok(()))
        });
        if let Err(e) = result {
            leptos::logging::warn!("the component plots failed: {e}");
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
        quantity.track();
        let _ = language();
        schedule();
    });
    let resize = window_event_listener(leptos::ev::resize, move |_| schedule());
    on_cleanup(move || resize.remove());

    view! {
        <div class="field-plots">
            {Axis::ALL
                .into_iter()
                .zip(canvases)
                .map(|(axis, node)| view! {
                    <figure class="chart">
                        <figcaption>
                            <span class=format!("axis-tag axis-{}", axis.name().to_lowercase())>{axis.name()}</span>
                            " " {move || t(quantity.get().key())} " (" {move || t("live.unit.nt")} ")"
                        </figcaption>
                        <canvas node_ref=node class="plot" id=format!("plot-{}", axis.name().to_lowercase())></canvas>
                    </figure>
                })
                .collect_view()}
        </div>
    }
}

fn collect(nodes: &[NodeRef<Canvas>; 3]) -> Option<[HtmlCanvasElement; 3]> {
    let [x, y, z] = nodes;
    Some([x.get_untracked()?, y.get_untracked()?, z.get_untracked()?])
}

/// Decimates the span once for all three axes (only what is new since the last call, thanks
/// to `cache`), then draws each canvas: what a redraw costs, measured by the bench hook.
pub fn draw_axes(
    history: &SampleHistory,
    cache: &mut ColumnCache,
    span: Span,
    quantity: Quantity,
    canvases: &[HtmlCanvasElement; 3],
    ut: &str,
    nt: &str,
) -> Result<(), String> {
    let ratios: Vec<Option<f64>> = canvases.iter().map(fit_canvas).collect();
    let Some(ratio) = ratios.iter().flatten().next().copied() else {
        return Ok(());
    };
    let width = plot_columns(canvases[0].width(), ratio);
    let (from, to, columns) =
        match cache.columns(history, span.millis(), width, quantity.is_field()) {
            Some(d) => (d.from_ms, d.to_ms, d.columns),
            None => {
                let to = js_sys::Date::now() as i64;
                (to - span.millis(), to, Vec::new())
            }
        };
    for ((axis, canvas), ratio) in Axis::ALL.into_iter().zip(canvases).zip(ratios) {
        let Some(ratio) = ratio else { continue };
        let one: Vec<Option<Envelope>> = columns
            .iter()
            .map(|c| c.map(|envelopes| envelopes[axis.index()]))
            .collect();
        let look = ChartLook {
            colour: axis_colour(axis),
            y_desc: nt,
            x_desc: ut,
            time_format: span.label_format(),
            min_half_range: 0.5,
            // A lost frame (1 s of samples) already shows.
            max_gap_ms: 1_500,
        };
        draw_envelopes(canvas, ratio, from, to, &one, &look)?;
    }
    Ok(())
}
