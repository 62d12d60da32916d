//! Whole calibrations hosted by the server and driven only through its HTTP API (issue 8):
//! the simulated LEMI-025 and GSM-90 on ptys, the operator's hands on the sensor mount through
//! the simulator's control API. At the end the coefficients read back from the simulated
//! instrument must be the simulator's truth within 5 ppm (K1) and 20 ppm (K2).

use std::time::Instant;

use serde_json::{Value, json};
use taratura_tests::calibration::{Operator, step_tag};
use taratura_tests::server::TaraturaServer;

/// A truth file for the simulator: stored K1 and K2 off by ±0.1 %, the given site difference,
/// hand error and diurnal amplitude; K1z negative as on real instruments (the default).
fn truth_file(
    dir: &std::path::Path,
    site_difference_nt: f64,
    hand_arcmin: f64,
    diurnal_nt: f64,
) -> String {
    let path = dir.join("truth.toml");
    let text = format!(
        "[instrument]\n\
         k1_stored_error = [1e-3, -1e-3, 1e-3]\n\
         k2_stored_error = [-1e-3, 1e-3, 1e-3]\n\
         [site]\n\
         diurnal_amplitude_nt = {diurnal_nt}\n\
         [orientation]\n\
         initial = \"meridian\"\n\
         hand_error_arcmin = {hand_arcmin}\n\
         [reference]\n\
         site_difference_nt = {site_difference_nt}\n"
    );
    std::fs::write(&path, text).expect("write the truth");
    path.display().to_string()
}

/// Relative error in ppm.
fn ppm(found: f64, truth: f64) -> f64 {
    (found / truth - 1.0) * 1e6
}

/// Compares what the simulated instrument now stores with its truth; returns the figures.
async fn check_against_truth(
    server_api: &taratura_tests::client::ApiClient,
    view: &Value,
) -> String {
    let (_, truth) = server_api.get("/api/simulator/truth").await;
    let (_, state) = server_api.get("/api/simulator/state").await;
    let stored = &state["stored_coefficients"];
    let mut figures = String::new();
    for (i, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let upper = axis.to_uppercase();
        let k1 = stored[format!("K1{axis}")].as_f64().expect("K1 stored");
        let k2 = stored[format!("K2{axis}")].as_f64().expect("K2 stored");
        let k1_true = truth["instrument"]["k1_true"][i].as_f64().expect("k1_true");
        let k2_true = truth["instrument"]["k2_true"][i].as_f64().expect("k2_true");
        let k1_ppm = ppm(k1, k1_true);
        let k2_ppm = ppm(k2, k2_true);
        // The report's plain formulas on the same data, beside the product's.
        let report_k1 = view["results"]["k1"][axis]["k1_report"]
            .as_f64()
            .unwrap_or(f64::NAN);
        let iterations = view["results"]["k2"][axis]["iterations"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let first = iterations.first().cloned().unwrap_or(Value::Null);
        let k2_old = first["k2_old"].as_f64().unwrap_or(f64::NAN);
        let k_plain = first["k_plain"].as_f64().unwrap_or(f64::NAN);
        let k2_plain_ppm = ppm(k2_old * k_plain, k2_true);
        let k2_corrected_ppm = ppm(first["k2_new"].as_f64().unwrap_or(f64::NAN), k2_true);
        figures += &format!(
            "{upper}: K1 {k1_ppm:+.2} ppm (report's formula {:+.2} ppm); K2 {k2_ppm:+.2} ppm \
             (first iteration: drift-corrected {k2_corrected_ppm:+.2} ppm, plain {k2_plain_ppm:+.2} ppm); \
             {} K iterations\n",
            ppm(report_k1, k1_true),
            iterations.len()
        );
        assert!(
            k1_ppm.abs() <= 5.0,
            "K1{axis} {k1_ppm} ppm from the truth\n{figures}"
        );
        assert!(
            k2_ppm.abs() <= 20.0,
            "K2{axis} {k2_ppm} ppm from the truth\n{figures}"
        );
    }
    figures
}

fn start_body(delta_f: f64) -> Value {
    json!({
        "note": "black-box calibration",
        "site_difference": {"delta_f_nt": delta_f, "u_nt": 0.1},
    })
}

async fn whole_calibration(rate: f64, delta_f: f64, hand_arcmin: f64, diurnal_nt: f64) -> String {
    let dir = tempfile::tempdir().expect("temp dir");
    let truth = truth_file(dir.path(), delta_f, hand_arcmin, diurnal_nt);
    let server = TaraturaServer::simulated(rate, &["--sim-truth", &truth]).await;
    let admin = server.admin().await;
    admin
        .wait_status(
            std::time::Duration::from_secs(30),
            "streaming with coefficients",
            |s| s["recording"] == true && !s["coefficients"].is_null(),
        )
        .await;
    let wall = Instant::now();
    let cpu_before = cpu_seconds(server.pid());
    let (mut op, view) = Operator::start(&admin, start_body(delta_f)).await;
    assert_eq!(view["status"], "active");
    assert_eq!(
        view["instrument"]["serial_number"], 22,
        "identity from the instrument"
    );
    assert_eq!(view["instrument"]["station"], 3);
    let started = view["started"].clone();
    let view = op.run_to_end().await;
    let elapsed = wall.elapsed();
    let cpu = cpu_seconds(server.pid()) - cpu_before;
    assert_eq!(view["status"], "done", "{view}");
    assert_eq!(step_tag(&view), "done");
    let figures = check_against_truth(&admin, &view).await;
    let instrument_s = instrument_seconds(&view, &started);
    let summary = format!(
        "rate {rate}, ΔF {delta_f} nT, hand {hand_arcmin}′, diurnal {diurnal_nt} nT: wall {:.1} s, \
         instrument time {instrument_s:.0} s, server CPU {cpu:.1} s, {} actions\n{figures}",
        elapsed.as_secs_f64(),
        op.log.len()
    );
    eprintln!("{summary}");
    summary
}

/// Instrument seconds from the first to the last event (what the calibration takes at 1×).
fn instrument_seconds(view: &Value, _started: &Value) -> f64 {
    let events = view["events"].as_array().cloned().unwrap_or_default();
    let time = |e: &Value| {
        e["time"]
            .as_str()
            .and_then(|t| chrono::DateTime::parse_from_rfc3339(t).ok())
    };
    match (events.first().and_then(time), events.last().and_then(time)) {
        (Some(a), Some(b)) => (b - a).as_seconds_f64(),
        _ => f64::NAN,
    }
}

/// User + system CPU seconds of a process, from /proc.
fn cpu_seconds(pid: Option<u32>) -> f64 {
    let Some(pid) = pid else { return f64::NAN };
    let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
        return f64::NAN;
    };
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or_default()
        .split_whitespace()
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    // utime and stime are fields 14 and 15 of /proc/PID/stat (1-based), 11 and 12 after ")".
    (ticks(11) + ticks(12)) / 100.0
}

#[tokio::test]
async fn a_whole_calibration_at_20x_with_a_site_difference_finds_the_truth() {
    whole_calibration(20.0, 3.0, 3.0, 40.0).await;
}

#[tokio::test]
async fn a_whole_calibration_with_a_storm_free_fast_day_and_large_hand_errors() {
    whole_calibration(50.0, -2.0, 6.0, 60.0).await;
}
