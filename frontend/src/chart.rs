//! Drawing min/max-decimated traces on a canvas with plotters: the live plots, the Compare
//! page and the bench hook share it, so the bench measures exactly what the pages do.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_canvas::CanvasBackend;
use taratura_shared::plot::Envelope;
use taratura_shared::time_text::format_utc;
use web_sys::HtmlCanvasElement;

/// How one chart looks; sizes are CSS pixels (scaled to the screen's pixel ratio).
pub struct ChartLook<'a> {
    pub colour: RGBColor,
    /// The y axis' description, e.g. "nT".
    pub y_desc: &'a str,
    /// The x axis' description, e.g. "UT".
    pub x_desc: &'a str,
    /// chrono format of the time labels.
    pub time_format: &'a str,
    /// The y range never gets narrower than ± this (nT), so that noise never looks like signal.
    pub min_half_range: f64,
    /// Data further apart than this (ms) are drawn with a gap between them: missing data must
    /// look missing. Closer data are joined across pixel columns that happen to hold none
    /// (a 1 Hz reference over 24 h, a 10 Hz stream over one minute).
    pub max_gap_ms: i64,
}

/// The colour of an axis' trace, the same on every plot of every page.
pub fn axis_colour(axis: taratura_shared::Axis) -> RGBColor {
    match axis {
        taratura_shared::Axis::X => RGBColor(0xb3, 0x26, 0x1e),
        taratura_shared::Axis::Y => RGBColor(0x1d, 0x7a, 0x3a),
        taratura_shared::Axis::Z => RGBColor(0x0f, 0x5f, 0xa8),
    }
}

const MARGIN: f64 = 8.0;
const X_LABELS: f64 = 42.0;
const Y_LABELS: f64 = 78.0;
const FONT: f64 = 12.0;

/// Sizes the canvas' drawing buffer to its displayed size at the screen's pixel ratio, so the
/// plot is sharp on a tablet and has one column per device pixel. Returns the pixel ratio, or
/// `None` when the canvas is not displayed (nothing to draw).
pub fn fit_canvas(canvas: &HtmlCanvasElement) -> Option<f64> {
    let ratio = web_sys::window()
        .map_or(1.0, |w| w.device_pixel_ratio())
        .max(1.0);
    let (css_w, css_h) = (canvas.client_width(), canvas.client_height());
    if css_w <= 0 || css_h <= 0 {
        return None;
    }
    let width = (f64::from(css_w) * ratio).round() as u32;
    let height = (f64::from(css_h) * ratio).round() as u32;
    if canvas.width() != width {
        canvas.set_width(width);
    }
    if canvas.height() != height {
        canvas.set_height(height);
    }
    Some(ratio)
}

/// How many pixel columns the plot area of a canvas `width` device pixels wide has: the number
/// of envelopes to decimate to.
pub fn plot_columns(width: u32, ratio: f64) -> usize {
    let area = f64::from(width) - ratio * (2.0 * MARGIN + Y_LABELS);
    area.max(1.0) as usize
}

/// Draws `columns` (one envelope per pixel column over `[from_ms, to_ms]`) as one stroke per
/// run of data without a gap longer than `look.max_gap_ms`.
pub fn draw_envelopes(
    canvas: &HtmlCanvasElement,
    ratio: f64,
    from_ms: i64,
    to_ms: i64,
    columns: &[Option<Envelope>],
    look: &ChartLook<'_>,
) -> Result<(), String> {
    let trace = Trace {
        columns,
        colour: look.colour,
    };
    draw_traces(canvas, ratio, from_ms, to_ms, &[trace], look)
}

/// One series of a chart: its envelopes per pixel column and its colour.
pub struct Trace<'a> {
    pub columns: &'a [Option<Envelope>],
    pub colour: RGBColor,
}

/// [`draw_envelopes`] for several series on the same axes (an overlay), drawn in order; the
/// y range holds them all. `look.colour` is not used.
pub fn draw_traces(
    canvas: &HtmlCanvasElement,
    ratio: f64,
    from_ms: i64,
    to_ms: i64,
    traces: &[Trace<'_>],
    look: &ChartLook<'_>,
) -> Result<(), String> {
    let backend = CanvasBackend::with_canvas_object(canvas.clone()).ok_or("no 2D context")?;
    let root = backend.into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (lo, hi) = y_range(traces, look.min_half_range);
    let px = |css: f64| (css * ratio).round() as u32;
    let font = ("sans-serif", FONT * ratio);
    let most_labels = (f64::from(canvas.width()) / ratio / 110.0).clamp(2.0, 10.0) as usize;
    let ticks = time_ticks(from_ms, to_ms, most_labels);
    let mut chart = ChartBuilder::on(&root)
        .margin(px(MARGIN))
        .x_label_area_size(px(X_LABELS))
        .y_label_area_size(px(Y_LABELS))
        .build_cartesian_2d(from_ms as f64..to_ms as f64, lo..hi)
        .map_err(|e| e.to_string())?;
    let decimals = label_decimals(hi - lo);
    let value_label = |y: &f64| format!("{y:.decimals$}");
    // plotters would put time labels on round decimal milliseconds (every 100 s); the ticks
    // are drawn here on round UT times instead.
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .x_desc(look.x_desc)
        .y_desc(look.y_desc)
        .y_labels(5)
        .y_label_formatter(&value_label)
        .label_style(font)
        .axis_desc_style(font)
        .light_line_style(RGBColor(0xef, 0xf1, 0xf4))
        .bold_line_style(RGBColor(0xdd, 0xe1, 0xe7))
        .draw()
        .map_err(|e| e.to_string())?;
    let grid = RGBColor(0xdd, 0xe1, 0xe7).stroke_width(1);
    let tick_font = font
        .into_text_style(&root)
        .pos(Pos::new(HPos::Center, VPos::Top))
        .color(&RGBColor(0x1c, 0x23, 0x30));
    for t in ticks {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t, lo), (t, hi)],
                grid,
            )))
            .map_err(|e| e.to_string())?;
        let label = chrono::DateTime::from_timestamp_millis(t as i64)
            .map(|time| format_utc(&time, look.time_format))
            .unwrap_or_default();
        let (x, y) = chart.backend_coord(&(t, lo));
        root.draw(&Text::new(
            label,
            (x, y + px(5.0) as i32),
            tick_font.clone(),
        ))
        .map_err(|e| e.to_string())?;
    }

    for trace in traces {
        let style = trace.colour.stroke_width(px(1.5).max(1));
        chart
            .draw_series(
                trace_runs(trace.columns, from_ms, to_ms, look.max_gap_ms)
                    .into_iter()
                    .map(|points| PathElement::new(points, style)),
            )
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// The strokes of one trace: one per run of data without a gap longer than `max_gap_ms`.
fn trace_runs(
    columns: &[Option<Envelope>],
    from_ms: i64,
    to_ms: i64,
    max_gap_ms: i64,
) -> Vec<Vec<(f64, f64)>> {
    let step = (to_ms - from_ms) as f64 / columns.len().max(1) as f64;
    let mut run: Vec<(f64, f64)> = Vec::with_capacity(2 * columns.len());
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut last_x: Option<f64> = None;
    for (i, column) in columns.iter().enumerate() {
        let Some(envelope) = column else { continue };
        let x = from_ms as f64 + (i as f64 + 0.5) * step;
        // Columns are `step` wide: two data columns may hold data up to one step closer or
        // further apart than their centres; allow for it.
        if last_x.is_some_and(|last| x - last > max_gap_ms as f64 + step) && !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
        last_x = Some(x);
        // Alternate the direction so consecutive columns join at their near ends.
        if i.is_multiple_of(2) {
            run.push((x, envelope.lo));
            run.push((x, envelope.hi));
        } else {
            run.push((x, envelope.hi));
            run.push((x, envelope.lo));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// Times for the x labels on round UT values (every 10 s, 5 min, 1 h, …), at most `most`.
fn time_ticks(from_ms: i64, to_ms: i64, most: usize) -> Vec<f64> {
    const STEPS_S: [i64; 16] = [
        1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 900, 1800, 3600, 7200, 10_800, 21_600,
    ];
    let span = (to_ms - from_ms).max(1);
    let most = most.max(1) as i64;
    let step = STEPS_S
        .iter()
        .map(|s| s * 1000)
        .find(|step| span / step < most)
        .unwrap_or(21_600_000);
    let first = from_ms.div_euclid(step) * step + step;
    (0..)
        .map(|i| first + i * step)
        .take_while(|t| *t <= to_ms)
        .map(|t| t as f64)
        .collect()
}

/// The y range: the data's extremes with a margin, never narrower than ±`min_half`.
fn y_range(traces: &[Trace<'_>], min_half: f64) -> (f64, f64) {
    let (lo, hi) = traces
        .iter()
        .flat_map(|trace| trace.columns.iter().flatten())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
            (lo.min(e.lo), hi.max(e.hi))
        });
    if !lo.is_finite() {
        return (-min_half, min_half);
    }
    let mid = (lo + hi) / 2.0;
    let half = ((hi - lo) / 2.0 * 1.1).max(min_half);
    (mid - half, mid + half)
}

/// Enough decimals for the labels to differ, no more.
fn label_decimals(range: f64) -> usize {
    match range {
        r if r < 1.0 => 2,
        r if r < 10.0 => 1,
        _ => 0,
    }
}
