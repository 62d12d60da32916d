//! Whole calibrations hosted by the server and driven only through its HTTP API (issue 8):
//! the simulated LEMI-025 and GSM-90 on ptys, the operator's hands on the sensor mount through
//! the simulator's control API. At the end the coefficients read back from the simulated
//! instrument must be the simulator's truth within 5 ppm (K1) and 20 ppm (K2).

use std::time::Instant;

use crate::calibration_support;

use calibration_support::{
    check_against_truth, cpu_seconds, instrument_seconds, start_body, truth_file,
};
use taratura_tests::calibration::{Operator, step_tag};
use taratura_tests::server::TaraturaServer;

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
    // Null in one press (issue 20): the server steps until the axis is within ±1 nT. Only a
    // field that lies between two codes (one code ≈ 2.2 nT, so about one position in eleven)
    // needs a second press after the field has drifted.
    assert_eq!(
        op.null_presses.len(),
        6,
        "two null steps per axis: {:?}",
        op.null_presses
    );
    let at_once = op.null_presses.iter().filter(|&&n| n == 1).count();
    assert!(
        at_once >= 3,
        "most null steps must take one press of Null, presses per step: {:?}",
        op.null_presses
    );
    let figures = check_against_truth(&admin, &view).await;
    let instrument_s = instrument_seconds(&view, &started);
    let summary = format!(
        "rate {rate}, ΔF {delta_f} nT, hand {hand_arcmin}′, diurnal {diurnal_nt} nT: wall {:.1} s, \
         instrument time {instrument_s:.0} s, server CPU {cpu:.1} s, {} actions, Null presses \
         per null step {:?}\n{figures}",
        elapsed.as_secs_f64(),
        op.log.len(),
        op.null_presses
    );
    eprintln!("{summary}");
    summary
}

#[tokio::test]
async fn a_whole_calibration_at_20x_with_a_site_difference_finds_the_truth() {
    whole_calibration(20.0, 3.0, 3.0, 40.0).await;
}

#[tokio::test]
async fn a_whole_calibration_with_a_storm_free_fast_day_and_large_hand_errors() {
    whole_calibration(50.0, -2.0, 6.0, 60.0).await;
}
