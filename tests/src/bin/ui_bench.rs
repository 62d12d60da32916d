//! Figures of the web interface. Prints them; asserts nothing.
//!
//! - the release `.wasm` (after wasm-opt) and what the server sends of it with brotli and gzip;
//! - time to first render in headless Chromium, cold (a fresh profile: nothing cached), from
//!   the Performance API: first contentful paint, the app's `taratura-mounted` mark, and the
//!   bytes the browser fetched for the wasm;
//! - redraw time of the three component plots holding 1 h and 24 h of 10 Hz data, measured
//!   in the browser by the page's own `?bench` hook (`frontend/src/pages/live/bench.rs`): while
//!   data arrive (the steady case, one frame added per redraw) and cold (after a span change).
//!
//! Run: `cargo run --release -p taratura-tests --bin ui_bench` (uses `$TARATURA_BIN` or
//! `target/release/taratura`; build the bundle first, `make build`).

use std::time::Duration;

use anyhow::{Context, bail};
use fantoccini::{Client, Locator};
use serde_json::Value;
use taratura_tests::browser::Browser;
use taratura_tests::pages::{LAPTOP, log_in, set_viewport};
use taratura_tests::server::TaraturaServer;
use taratura_tests::workspace_root;

const COLD_RUNS: usize = 5;
const REDRAWS: usize = 40;

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let server = TaraturaServer::simulated(1.0, &[]).await;
    bundle_sizes(&server).await?;
    first_render(&server).await?;
    redraws(&server).await?;
    Ok(())
}

async fn bundle_sizes(server: &TaraturaServer) -> anyhow::Result<()> {
    let dist = workspace_root().join("dist");
    let wasm = std::fs::read_dir(&dist)
        .with_context(|| format!("{}: build the bundle first", dist.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|e| e == "wasm"))
        .context("no .wasm in dist/")?;
    let name = wasm
        .file_name()
        .and_then(|n| n.to_str())
        .context("a file name")?;
    let on_disk = std::fs::metadata(&wasm)?.len();
    let http = reqwest::Client::new();
    let mut served = Vec::new();
    for coding in ["identity", "gzip", "br"] {
        let response = http
            .get(server.url(&format!("/{name}")))
            .header("accept-encoding", coding)
            .send()
            .await?;
        let encoding = response
            .headers()
            .get("content-encoding")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("identity")
            .to_string();
        let bytes = response.bytes().await?.len();
        served.push((coding, encoding, bytes));
    }
    println!("== bundle ==");
    println!("{name}: {on_disk} bytes in dist/ (release, after wasm-opt -Oz)");
    goal(
        "front end .wasm (release, after wasm-opt)",
        format!("{on_disk} bytes"),
        "≤ 1 500 000 bytes",
        on_disk <= 1_500_000,
    );
    for (asked, got, bytes) in served {
        println!(
            "  served for Accept-Encoding {asked:<8}: {bytes:>8} bytes ({got}, {:.1} % of the file)",
            bytes as f64 * 100.0 / on_disk as f64
        );
    }
    Ok(())
}

async fn first_render(server: &TaraturaServer) -> anyhow::Result<()> {
    println!("== first render, cold (fresh Chromium profile each run, loopback) ==");
    let mut fcp = Vec::new();
    let mut mounted = Vec::new();
    for run in 0..COLD_RUNS {
        let browser = Browser::start("ui_bench").await;
        let c = browser.client.clone();
        c.goto(&server.url("/")).await?;
        c.wait()
            .at_most(Duration::from_secs(30))
            .for_element(Locator::Css("header.topbar"))
            .await?;
        let figures = c
            .execute(
                "const p = performance.getEntriesByType('paint').find(e => e.name === 'first-contentful-paint');\
                 const m = performance.getEntriesByName('taratura-mounted')[0];\
                 const w = performance.getEntriesByType('resource').find(e => e.name.endsWith('.wasm'));\
                 const n = performance.getEntriesByType('navigation')[0];\
                 return { fcp: p ? p.startTime : null, mounted: m ? m.startTime : null,\
                          wasm_transfer: w ? w.transferSize : null, wasm_encoded: w ? w.encodedBodySize : null,\
                          wasm_decoded: w ? w.decodedBodySize : null, wasm_fetch_ms: w ? w.duration : null,\
                          html_ms: n ? n.responseEnd : null };",
                vec![],
            )
            .await?;
        println!("  run {}: {figures}", run + 1);
        if let Some(v) = figures["fcp"].as_f64() {
            fcp.push(v);
        }
        if let Some(v) = figures["mounted"].as_f64() {
            mounted.push(v);
        }
        browser.check(|_| async { Ok(()) }).await;
    }
    println!("  first contentful paint: {}", summary(&mut fcp));
    let fcp_median = median(&fcp);
    goal(
        "first contentful paint, cold (median)",
        format!("{fcp_median:.0} ms"),
        "< 1000 ms",
        fcp_median < 1000.0,
    );
    println!(
        "  app mounted (performance mark): {}",
        summary(&mut mounted)
    );
    Ok(())
}

async fn redraws(server: &TaraturaServer) -> anyhow::Result<()> {
    println!("== redraw of the three component plots (1280×800 window) ==");
    let browser = Browser::start("ui_bench").await;
    let c = browser.client.clone();
    set_viewport(&c, LAPTOP).await?;
    log_in(&c, &server.url("/?bench"), "admin", &server.admin_password).await?;
    c.wait()
        .at_most(Duration::from_secs(20))
        .for_element(Locator::Id("plot-x"))
        .await?;
    for hours in [1, 24] {
        let result = bench(&c, hours).await?;
        let mut steady = numbers(&result["steady_redraw_ms"]);
        let mut cold = numbers(&result["cold_redraw_ms"]);
        let mut decimate = numbers(&result["decimate_ms"]);
        println!(
            "  {hours:>2} h of 10 Hz ({} samples pushed; held {} at full rate + {} folded seconds; \
             filled in {:.0} ms; {} columns, canvas {}):",
            result["samples_pushed"],
            result["held_full_rate"],
            result["held_seconds"],
            result["fill_ms"].as_f64().unwrap_or(f64::NAN),
            result["columns"],
            result["canvas_px"],
        );
        println!(
            "     redraw while data arrive (one new frame, cached columns; decimate + draw 3 plots): {}",
            summary(&mut steady)
        );
        println!(
            "     cold redraw (after a span change: every column decimated, then drawn): {}",
            summary(&mut cold)
        );
        for (case, values) in [("steady", &steady), ("cold", &cold)] {
            let max = values.last().copied().unwrap_or(f64::NAN);
            goal(
                &format!("live plots' redraw, {hours} h held, {case} (max)"),
                format!("{max:.1} ms (median {:.1})", median(values)),
                "< 16 ms (a frame)",
                max < 16.0,
            );
        }
        println!(
            "     of which the full decimation of the span: {}",
            summary(&mut decimate)
        );
    }
    browser.check(|_| async { Ok(()) }).await;
    Ok(())
}

async fn bench(c: &Client, hours: u32) -> anyhow::Result<Value> {
    let answer = c
        .execute(
            &format!("return window.__taratura_bench({hours}, {REDRAWS});"),
            vec![],
        )
        .await?;
    let text = answer
        .as_str()
        .context("the bench hook did not answer (no ?bench?)")?;
    let value: Value = serde_json::from_str(text)?;
    if let Some(error) = value.get("error") {
        bail!("bench hook: {error}");
    }
    Ok(value)
}

fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

/// One line for scripts/bench/run's table: a figure beside its goal.
fn goal(name: &str, measured: String, goal: &str, met: bool) {
    println!(
        "GOAL {name}|{measured}|{goal}|{}",
        if met { "met" } else { "NOT MET" }
    );
}

/// The median of values sorted by [`summary`].
fn median(sorted: &[f64]) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[(sorted.len() - 1) / 2]
}

/// `median 3.1 ms, p95 4.0 ms, max 5.2 ms (n = 40)`
fn summary(values: &mut [f64]) -> String {
    if values.is_empty() {
        return "no values".into();
    }
    values.sort_by(f64::total_cmp);
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    format!(
        "median {:.1} ms, p95 {:.1} ms, max {:.1} ms (n = {})",
        at(0.5),
        at(0.95),
        values[values.len() - 1],
        values.len()
    )
}
