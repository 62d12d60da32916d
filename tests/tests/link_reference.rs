//! The simulated GSM-90 on its own pty, through the real binary: readings stored, served and
//! broadcast live, on the simulation's clock (fifty times the wall clock here), against the
//! truth.

use std::time::Duration;

use taratura_shared::api::LiveMessage;
use taratura_tests::server::TaraturaServer;

const WAIT: Duration = Duration::from_secs(20);

#[tokio::test]
async fn reference_readings_follow_the_truth_and_reach_every_browser() {
    let server = TaraturaServer::simulated(50.0, &[]).await;
    let admin = server.admin().await;
    let (code, truth) = admin.get("/api/simulator/truth").await;
    assert_eq!(code, 200, "{truth}");
    let f_site = truth["site"]["f_nt"].as_f64().expect("site F");
    let delta_f = truth["reference"]["site_difference_nt"]
        .as_f64()
        .expect("ΔF");
    let diurnal = truth["site"]["diurnal_amplitude_nt"]
        .as_f64()
        .expect("diurnal amplitude");

    // Live: a reference message arrives.
    let mut live = admin.live().await;
    let deadline = tokio::time::Instant::now() + WAIT;
    let live_reading = loop {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        match live.next(left).await {
            Some(LiveMessage::Reference(reading)) => break reading,
            Some(_) => continue,
            None => panic!("no reference reading on the live stream within {WAIT:?}"),
        }
    };
    assert!(
        (live_reading.f_nt - (f_site + delta_f)).abs() < diurnal + 1.0,
        "{live_reading:?}"
    );

    // Stored: after 200 s of the simulation's clock (4 wall seconds at 50×) the store keeps
    // accepting readings although their times run ahead of the wall clock by more than it
    // would accept from a real instrument (2 min): it judges them by the simulation's clock.
    admin.wait_instrument_seconds(200, WAIT).await;
    let (code, recent) = admin.get("/api/reference/recent?n=20").await;
    assert_eq!(code, 200, "{recent}");
    let readings = recent.as_array().expect("list");
    assert!(readings.len() >= 20, "{} readings", readings.len());
    let times: Vec<chrono::DateTime<chrono::Utc>> = readings
        .iter()
        .map(|r| r["time"].as_str().expect("time").parse().expect("ISO time"))
        .collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    let ahead = *times.last().expect("a reading") - chrono::Utc::now();
    assert!(
        ahead > chrono::TimeDelta::seconds(150),
        "the simulation's clock runs ahead of the wall clock: {ahead}"
    );
    for reading in readings {
        let f = reading["f_nt"].as_f64().expect("F");
        assert!((f - (f_site + delta_f)).abs() < diurnal + 1.0, "{reading}");
        assert_eq!(reading["source"], "gsm90");
    }
    // A reference window over them, by the shared statistics.
    let from = times[0].to_rfc3339_opts(chrono::SecondsFormat::Secs, true);
    let to = times[times.len() - 1].to_rfc3339_opts(chrono::SecondsFormat::Secs, true);
    let (code, window) = admin
        .get(&format!("/api/reference/window?from={from}&to={to}"))
        .await;
    assert_eq!(code, 200, "{window}");
    assert_eq!(window["count"].as_u64(), Some(times.len() as u64));
    let mean = window["mean_nt"].as_f64().expect("mean");
    let values: Vec<f64> = readings
        .iter()
        .map(|r| r["f_nt"].as_f64().unwrap_or(f64::NAN))
        .collect();
    let expected = values.iter().sum::<f64>() / values.len() as f64;
    assert!((mean - expected).abs() < 1e-9, "{mean} vs {expected}");
}
