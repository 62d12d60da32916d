//! Live plot of one axis' variation reading over the last minute: what the operator watches
//! while rotating the sensor or nulling an axis.

use leptos::html::Canvas;
use leptos::prelude::*;
use plotters::prelude::*;
use plotters_canvas::CanvasBackend;
use taratura_shared::Axis;

use crate::live::LiveFeed;

/// One canvas per axis.
#[component]
pub fn VariationChart(
    /// The axis to plot.
    axis: Axis,
) -> impl IntoView {
    let feed = LiveFeed::use_context();
    let canvas = NodeRef::<Canvas>::new();
    let latest = move || {
        feed.samples
            .with(|s| s.back().map(|x| x.variation_nt[axis.index()]))
            .map(|v| format!("{v:+.3} nT"))
            .unwrap_or_else(|| "—".into())
    };
    Effect::new(move |_| {
        let points: Vec<(f64, f64)> = feed.samples.with(|samples| {
            let Some(last) = samples.back() else {
                return Vec::new();
            };
            samples
                .iter()
                .map(|s| {
                    let age = (s.time - last.time).num_milliseconds() as f64 / 1000.0;
                    (age, s.variation_nt[axis.index()])
                })
                .collect()
        });
        if let Some(element) = canvas.get()
            && let Err(e) = draw(element, axis, &points)
        {
            leptos::logging::warn!("plot of {axis} failed: {e}");
        }
    });
    view! {
        <figure class="chart">
            <figcaption>{axis.name()} " variation " <span class="reading" id=format!("reading-{}", axis.name().to_lowercase())>{latest}</span></figcaption>
            <canvas node_ref=canvas width="900" height="160"></canvas>
        </figure>
    }
}

fn draw(
    canvas: web_sys::HtmlCanvasElement,
    axis: Axis,
    points: &[(f64, f64)],
) -> Result<(), String> {
    let backend = CanvasBackend::with_canvas_object(canvas).ok_or("no 2D context")?;
    let root = backend.into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    // Never zoom in below ±0.5 nT: noise would look like signal.
    let (lo, hi) = if lo.is_finite() {
        let mid = (lo + hi) / 2.0;
        let half = ((hi - lo) / 2.0 * 1.1).max(0.5);
        (mid - half, mid + half)
    } else {
        (-1.0, 1.0)
    };
    let mut chart = ChartBuilder::on(&root)
        .margin(6)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(-60.0..0.0, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("seconds")
        .y_desc("nT")
        .x_labels(7)
        .y_labels(5)
        .draw()
        .map_err(|e| e.to_string())?;
    let colour = match axis {
        Axis::X => RGBColor(0xb3, 0x26, 0x1e),
        Axis::Y => RGBColor(0x1d, 0x7a, 0x3a),
        Axis::Z => RGBColor(0x0f, 0x5f, 0xa8),
    };
    chart
        .draw_series(LineSeries::new(
            points.iter().copied(),
            colour.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}
