//! What the calibration tests share: the simulator's truth file, the check against it, and
//! the figures for the closing note.

#![allow(dead_code)]

use serde_json::{Value, json};

/// A truth file for the simulator: stored K1 and K2 off by ±0.1 %, the given site difference,
/// hand error and diurnal amplitude; K1z negative as on real instruments (the default).
pub fn truth_file(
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
pub fn ppm(found: f64, truth: f64) -> f64 {
    (found / truth - 1.0) * 1e6
}

/// Compares what the simulated instrument now stores with its truth; returns the figures.
pub async fn check_against_truth(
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

pub fn start_body(delta_f: f64) -> Value {
    json!({
        "note": "black-box calibration",
        "site_difference": {"delta_f_nt": delta_f, "u_nt": 0.1},
    })
}

/// Instrument seconds from the first to the last event (what the calibration takes at 1×).
pub fn instrument_seconds(view: &Value, _started: &Value) -> f64 {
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
pub fn cpu_seconds(pid: Option<u32>) -> f64 {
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
