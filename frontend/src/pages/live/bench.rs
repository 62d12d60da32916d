//! A hidden measuring hook: with `?bench` in the address, the Live page defines
//! `window.__taratura_bench(hours, repeats)`, which fills a history with `hours` of synthetic
//! 10 Hz data for three axes, redraws the three component plots `repeats` times with exactly
//! the page's code, and returns the timings as JSON. `tests/src/bin/ui_bench.rs` calls it.
//! Without `?bench` nothing is defined.

use js_sys::Date;
use serde_json::json;
use taratura_shared::plot::{ColumnCache, SampleHistory};
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::Closure;
use web_sys::HtmlCanvasElement;

use super::field_plots::draw_axes;
use super::quantity::Quantity;
use super::span::Span;
use crate::chart::{fit_canvas, plot_columns};

/// Defines the hook when the page's address asks for it.
pub fn install_if_asked() {
    let Some(window) = web_sys::window() else {
        return;
    };
    let asked = window
        .location()
        .search()
        .is_ok_and(|query| query.contains("bench"));
    if !asked {
        return;
    }
    let hook = Closure::<dyn Fn(f64, f64) -> String>::new(|hours: f64, repeats: f64| {
        run(hours, repeats.clamp(1.0, 1000.0) as usize)
            .unwrap_or_else(|e| json!({ "error": e }).to_string())
    });
    if js_sys::Reflect::set(
        &window,
        &"__taratura_bench".into(),
        hook.as_ref().unchecked_ref(),
    )
    .is_err()
    {
        leptos::logging::warn!("cannot define window.__taratura_bench");
    }
    // The hook lives as long as the page: leaking it once is the intended lifetime.
    hook.forget();
}

fn run(hours: f64, repeats: usize) -> Result<String, String> {
    let performance = web_sys::window()
        .and_then(|w| w.performance())
        .ok_or("no performance clock")?;
    let canvases = component_canvases()?;
    let span = if hours <= 1.0 {
        Span::OneHour
    } else {
        Span::OneDay
    };

    let started = performance.now();
    let history = synthetic(hours);
    let fill_ms = performance.now() - started;
    let (full, seconds) = history.counts();

    let ratio = fit_canvas(&canvases[0]).ok_or("the plots are not displayed")?;
    let width = plot_columns(canvases[0].width(), ratio);
    // Cold: the first redraw after opening the page or changing the span (every column is
    // decimated). Steady: the redraws while data arrive (the cache holds the complete columns;
    // each round adds one frame of 10 samples, as the stream does).
    let mut history = history;
    let mut cold_ms = Vec::with_capacity(repeats);
    let mut decimate_ms = Vec::with_capacity(repeats);
    let mut steady_ms = Vec::with_capacity(repeats);
    let mut cache = ColumnCache::new();
    for round in 0..repeats {
        let t0 = performance.now();
        let mut fresh = ColumnCache::new();
        if fresh
            .columns(&history, span.millis(), width, false)
            .is_none()
        {
            return Err("no columns".into());
        }
        let t1 = performance.now();
        draw_axes(
            &history,
            &mut ColumnCache::new(),
            span,
            Quantity::Variation,
            &canvases,
            "UT",
            "nT",
        )?;
        let t2 = performance.now();
        add_frame(&mut history, round);
        let t3 = performance.now();
        draw_axes(
            &history,
            &mut cache,
            span,
            Quantity::Variation,
            &canvases,
            "UT",
            "nT",
        )?;
        let t4 = performance.now();
        decimate_ms.push(t1 - t0);
        cold_ms.push(t2 - t1);
        steady_ms.push(t4 - t3);
    }
    Ok(json!({
        "hours": hours,
        "span": span.id(),
        "samples_pushed": (hours * 36_000.0).round(),
        "held_full_rate": full,
        "held_seconds": seconds,
        "fill_ms": fill_ms,
        "columns": width,
        "canvas_px": [canvases[0].width(), canvases[0].height()],
        "decimate_ms": decimate_ms,
        "cold_redraw_ms": cold_ms,
        "steady_redraw_ms": steady_ms,
    })
    .to_string())
}

fn component_canvases() -> Result<[HtmlCanvasElement; 3], String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let get = |id: &str| {
        document
            .get_element_by_id(id)
            .and_then(|node| node.dyn_into::<HtmlCanvasElement>().ok())
            .ok_or_else(|| format!("the plot #{id} is missing"))
    };
    Ok([get("plot-x")?, get("plot-y")?, get("plot-z")?])
}

/// One more frame (10 samples, 100 ms apart) after the newest sample.
fn add_frame(history: &mut SampleHistory, round: usize) {
    let newest = history.newest_ms().unwrap_or_else(|| Date::now() as i64);
    for i in 1..=10 {
        let v = ((round * 10 + i) as f64 * 0.37).sin() * 0.05;
        history.push(
            newest + i as i64 * 100,
            [v, -v, 0.5 * v],
            [22_000.0 + v, 1_500.0 - v, 41_000.0 + v],
        );
    }
}

/// `hours` of 10 Hz data ending now: a slow daily variation, a faster wave and noise from a
/// fixed pseudo-random sequence, so every run draws the same picture.
fn synthetic(hours: f64) -> SampleHistory {
    let mut history = SampleHistory::new();
    let n = (hours * 36_000.0).round() as i64;
    let end = Date::now() as i64;
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..n {
        let t = end - (n - 1 - i) * 100;
        let s = t as f64 / 1000.0;
        let day = (s * std::f64::consts::TAU / 86_400.0).sin();
        let wave = (s * std::f64::consts::TAU / 600.0).sin();
        let variation = [
            20.0 * day + 2.0 * wave + 0.05 * noise(),
            -15.0 * day + 1.5 * wave + 0.05 * noise(),
            8.0 * day - 1.0 * wave + 0.05 * noise(),
        ];
        let field = [
            variation[0] + 22_000.0,
            variation[1] + 1_500.0,
            variation[2] + 41_000.0,
        ];
        history.push(t, variation, field);
    }
    history
}
