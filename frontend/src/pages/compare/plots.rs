//! Per compared pair, the two plots of the report's figures 9 and 10: the overlay of both
//! traces (each about its own mean, since the two instruments' baselines differ) and their
//! difference `candidate − reference`. Decimated to one min/max envelope per pixel column, so
//! a day of 86 400 points draws as smoothly as an hour.

use leptos::html::Canvas;
use leptos::prelude::*;
use plotters::style::RGBColor;
use taratura_shared::comparison::PairedSample;
use taratura_shared::plot::{Envelope, min_max_columns};

use crate::chart::{ChartLook, Trace, draw_traces, fit_canvas, plot_columns};
use crate::i18n::{language, t};

const REFERENCE_COLOUR: RGBColor = RGBColor(0x1c, 0x23, 0x30);
const CANDIDATE_COLOUR: RGBColor = RGBColor(0xb3, 0x26, 0x1e);
const DIFFERENCE_COLOUR: RGBColor = RGBColor(0x0f, 0x5f, 0xa8);

/// The series of one pair, in plot units: ms since the epoch, values about their means.
struct PlotData {
    from_ms: i64,
    to_ms: i64,
    /// `(t, [reference − mean, candidate − mean])`.
    overlay: Vec<(i64, [f64; 2])>,
    /// `(t, candidate − reference)`.
    difference: Vec<(i64, f64)>,
    /// The largest gap between neighbours that is still a cadence step, not missing data.
    cadence_ms: i64,
}

impl PlotData {
    fn new(samples: &[PairedSample]) -> Option<PlotData> {
        let (first, last) = (samples.first()?, samples.last()?);
        let n = samples.len() as f64;
        let mean_r = samples.iter().map(|s| s.reference).sum::<f64>() / n;
        let mean_c = samples.iter().map(|s| s.candidate).sum::<f64>() / n;
        let ms = |s: &PairedSample| s.time.and_utc().timestamp_millis();
        let cadence_ms = samples
            .windows(2)
            .map(|w| ms(&w[1]) - ms(&w[0]))
            .min()
            .unwrap_or(1000);
        Some(PlotData {
            from_ms: ms(first),
            to_ms: ms(last).max(ms(first) + 1),
            overlay: samples
                .iter()
                .map(|s| (ms(s), [s.reference - mean_r, s.candidate - mean_c]))
                .collect(),
            difference: samples
                .iter()
                .map(|s| (ms(s), s.candidate - s.reference))
                .collect(),
            cadence_ms,
        })
    }
}

fn channel<const N: usize>(columns: &[Option<[Envelope; N]>], i: usize) -> Vec<Option<Envelope>> {
    columns.iter().map(|c| c.map(|e| e[i])).collect()
}

fn draw(
    data: &PlotData,
    overlay: &web_sys::HtmlCanvasElement,
    difference: &web_sys::HtmlCanvasElement,
) -> Result<(), String> {
    let (ut, nt) = (t("common.ut"), t("live.unit.nt"));
    let span_h = (data.to_ms - data.from_ms) as f64 / 3.6e6;
    let time_format = match span_h {
        h if h > 36.0 => "%d %H:%M",
        h if h < 0.25 => "%H:%M:%S",
        _ => "%H:%M",
    };
    if let Some(ratio) = fit_canvas(overlay) {
        let width = plot_columns(overlay.width(), ratio);
        let columns = min_max_columns(
            data.overlay.iter().map(|(t, v)| (*t, *v, *v)),
            data.from_ms,
            data.to_ms,
            width,
        );
        let (reference, candidate) = (channel(&columns, 0), channel(&columns, 1));
        let look = ChartLook {
            colour: CANDIDATE_COLOUR,
            y_desc: &nt,
            x_desc: &ut,
            time_format,
            min_half_range: 0.5,
            max_gap_ms: data.cadence_ms,
        };
        let traces = [
            Trace {
                columns: &reference,
                colour: REFERENCE_COLOUR,
            },
            Trace {
                columns: &candidate,
                colour: CANDIDATE_COLOUR,
            },
        ];
        draw_traces(overlay, ratio, data.from_ms, data.to_ms, &traces, &look)?;
    }
    if let Some(ratio) = fit_canvas(difference) {
        let width = plot_columns(difference.width(), ratio);
        let columns = min_max_columns(
            data.difference.iter().map(|(t, v)| (*t, [*v], [*v])),
            data.from_ms,
            data.to_ms,
            width,
        );
        let diff = channel(&columns, 0);
        let look = ChartLook {
            colour: DIFFERENCE_COLOUR,
            y_desc: &nt,
            x_desc: &ut,
            time_format,
            min_half_range: 0.05,
            max_gap_ms: data.cadence_ms,
        };
        let traces = [Trace {
            columns: &diff,
            colour: DIFFERENCE_COLOUR,
        }];
        draw_traces(difference, ratio, data.from_ms, data.to_ms, &traces, &look)?;
    }
    Ok(())
}

/// The overlay and difference plots of one pair.
#[component]
pub fn PairPlots(
    /// `before` or `after`.
    side: &'static str,
    /// The pair's name (`X`, `X ↔ H`).
    name: String,
    /// The candidate element's code, for ids.
    code: String,
    samples: Vec<PairedSample>,
) -> impl IntoView {
    let overlay = NodeRef::<Canvas>::new();
    let difference = NodeRef::<Canvas>::new();
    let data = StoredValue::new(PlotData::new(&samples));
    let redraw = move || {
        let (Some(o), Some(d)) = (overlay.get_untracked(), difference.get_untracked()) else {
            return;
        };
        data.with_value(|data| {
            if let Some(data) = data
                && let Err(e) = draw(data, &o, &d)
            {
                leptos::logging::warn!("the comparison plots failed: {e}");
            }
        });
    };
    // Drawn once mounted (and again when the language changes the axis labels), and on
    // resize, so the columns always match the canvas.
    Effect::new(move |_| {
        let _ = language();
        if overlay.get().is_some() && difference.get().is_some() {
            redraw();
        }
    });
    let handle = window_event_listener(leptos::ev::resize, move |_| redraw());
    on_cleanup(move || handle.remove());
    let overlay_id = format!("{side}-overlay-{code}");
    let difference_id = format!("{side}-difference-{code}");
    view! {
        <figure class="pair-plots">
            <figcaption>
                <strong>{name}</strong>
                <span class="legend"><span class="swatch reference"></span>{move || t("compare.legend.reference")}</span>
                <span class="legend"><span class="swatch candidate"></span>{move || t("compare.legend.candidate")}</span>
            </figcaption>
            <canvas class="compare-plot" id=overlay_id node_ref=overlay aria-label=move || t("compare.plot.overlay")></canvas>
            <p class="plot-title muted">{move || t("compare.plot.difference")}</p>
            <canvas class="compare-plot difference" id=difference_id node_ref=difference aria-label=move || t("compare.plot.difference")></canvas>
        </figure>
    }
}
