//! K1 and K2 of each axis over an instrument's sets, in ppm of the first set: how the
//! sensitivity and its correction drifted over the years, each set a point.

use leptos::html::Canvas;
use leptos::prelude::*;
use plotters::prelude::*;
use plotters_canvas::CanvasBackend;
use taratura_shared::Axis;
use taratura_shared::api::{CoefficientSetView, trend_ppm};
use taratura_shared::coefficients::CoefficientKey;

use crate::chart::{axis_colour, fit_canvas};
use crate::i18n::t;
use taratura_shared::time_text::format_utc;

/// The two trend plots (K1, K2), or a note when there is only one set.
#[component]
pub fn TrendPlots(
    /// The instrument's sets, oldest first.
    sets: Vec<CoefficientSetView>,
) -> impl IntoView {
    if sets.len() < 2 {
        return view! { <p class="muted" id="trend-none">{move || t("history.trend_one_set")}</p> }
            .into_any();
    }
    let k1 = NodeRef::<Canvas>::new();
    let k2 = NodeRef::<Canvas>::new();
    let keys = [
        (
            k1,
            [
                CoefficientKey::K1x,
                CoefficientKey::K1y,
                CoefficientKey::K1z,
            ],
            "K1",
        ),
        (
            k2,
            [
                CoefficientKey::K2x,
                CoefficientKey::K2y,
                CoefficientKey::K2z,
            ],
            "K2",
        ),
    ];
    Effect::new(move |_| {
        let y_desc = t("history.trend_y");
        for (canvas, keys, name) in keys {
            let Some(canvas) = canvas.get() else { continue };
            let series: Vec<(Axis, Vec<(f64, f64)>)> = Axis::ALL
                .into_iter()
                .zip(keys)
                .filter_map(|(axis, key)| {
                    trend_ppm(&sets, key).map(|points| {
                        let t0 = sets[0].time;
                        let days = points
                            .into_iter()
                            .map(|(time, ppm)| ((time - t0).num_seconds() as f64 / 86_400.0, ppm))
                            .collect();
                        (axis, days)
                    })
                })
                .collect();
            if let Err(e) = draw(&canvas, name, &y_desc, sets[0].time, &series) {
                leptos::logging::warn!("{name} trend plot failed: {e}");
            }
        }
    });
    view! {
        <div class="trend-plots">
            <figure>
                <figcaption>{move || t("history.trend_k1")}</figcaption>
                <canvas class="trend" id="trend-k1" node_ref=k1></canvas>
            </figure>
            <figure>
                <figcaption>{move || t("history.trend_k2")}</figcaption>
                <canvas class="trend" id="trend-k2" node_ref=k2></canvas>
            </figure>
        </div>
    }
    .into_any()
}

fn draw(
    canvas: &web_sys::HtmlCanvasElement,
    name: &str,
    y_desc: &str,
    t0: chrono::DateTime<chrono::Utc>,
    series: &[(Axis, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let Some(ratio) = fit_canvas(canvas) else {
        return Ok(());
    };
    let backend = CanvasBackend::with_canvas_object(canvas.clone()).ok_or("no 2D context")?;
    let root = backend.into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let points = series.iter().flat_map(|(_, p)| p.iter());
    let (mut x_max, mut y_max) = (0.0_f64, 1.0_f64);
    for &(x, y) in points {
        x_max = x_max.max(x);
        y_max = y_max.max(y.abs());
    }
    // A little room either side, so the first and last points are not on the frame: 4 % of
    // the span, at least a minute.
    let x_pad = (x_max * 0.04).max(1.0 / 1440.0);
    let y_max = y_max * 1.15;
    let px = |v: f64| (v * ratio).round() as i32;
    let font = ("sans-serif", px(13.0));
    let mut chart = ChartBuilder::on(&root)
        .margin(px(10.0))
        .x_label_area_size(px(34.0))
        .y_label_area_size(px(64.0))
        .build_cartesian_2d(-x_pad..x_max + x_pad, -y_max..y_max)
        .map_err(|e| e.to_string())?;
    let span_days = x_max;
    chart
        .configure_mesh()
        .y_desc(y_desc)
        .x_labels(5)
        .y_labels(6)
        .label_style(font)
        .axis_desc_style(font)
        .x_label_formatter(&|days| {
            let time = t0 + chrono::TimeDelta::seconds((days * 86_400.0) as i64);
            let format = if span_days > 60.0 {
                "%Y-%m-%d"
            } else if span_days > 1.0 {
                "%m-%d %H:%M"
            } else {
                "%H:%M"
            };
            format_utc(&time, format)
        })
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()
        .map_err(|e| e.to_string())?;
    for (axis, points) in series {
        let colour = axis_colour(*axis);
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(px(2.0) as u32),
            ))
            .map_err(|e| e.to_string())?
            .label(format!("{name}{}", axis.name().to_lowercase()))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], colour.stroke_width(3)));
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, px(4.0), colour.filled())),
            )
            .map_err(|e| e.to_string())?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(font)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(0x8a, 0x93, 0xa3))
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}
