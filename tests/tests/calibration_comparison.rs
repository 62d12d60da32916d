//! Part 3 in a session: the `comparison` step takes a day the server recorded and the
//! reference magnetometer's IAGA-2002 file, compares them with the shared core and keeps the
//! report in the session's results; a reference that is not IAGA-2002, an unknown recording or
//! an empty request are refused with the reason and record nothing.

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use taratura_shared::iaga::{IagaValue, parse_iaga, write_iaga};
use taratura_tests::calibration::{Operator, step_tag};
use taratura_tests::client::ApiClient;
use taratura_tests::server::TaraturaServer;

async fn idle(admin: &ApiClient, id: i64) -> Value {
    let start = Instant::now();
    loop {
        let (code, view) = admin.get(&format!("/api/calibrations/{id}")).await;
        assert_eq!(code, 200, "{view}");
        if view["busy"].is_null() {
            return view;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "busy: {}",
            view["busy"]
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

#[tokio::test]
async fn the_comparison_step_records_the_reports_of_recorded_days() {
    let server = TaraturaServer::simulated(40.0, &[]).await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    // Part 1 and part 2 on one axis each (the others are the session tests' business), then
    // part 3.
    let (mut op, _) = Operator::start(
        &admin,
        json!({"k1_axes": ["z"], "k2_axes": ["z"], "check_field_before_start": false,
               "comparison": true, "site_difference": {"delta_f_nt": 0.0, "u_nt": 0.1}}),
    )
    .await;
    let view = op.run_until(|v| step_tag(v) == "comparison").await;
    assert_eq!(step_tag(&view), "comparison", "{}", view["step"]);
    let id = op.id;
    let actions = format!("/api/calibrations/{id}/actions");

    // Over five minutes of the simulated day recorded, and its 1-second conversion as the reference,
    // its X scaled by 1.0005.
    admin
        .wait_instrument_seconds(320, Duration::from_secs(60))
        .await;
    let (_, days) = admin.get("/api/recordings").await;
    let recording = days[0]["name"]
        .as_str()
        .expect("a recorded day")
        .to_string();
    let (code, text) = admin
        .get_text(&format!(
            "/api/recordings/{recording}/iaga2002?cadence=1s&station=LAQ"
        ))
        .await;
    assert_eq!(code, 200, "{text}");
    let mut reference = parse_iaga(text.as_bytes()).expect("IAGA-2002");
    // The last seconds of a day still being recorded are filtered from part of their window
    // (INTERMAGNET's 90 % rule); the same seconds converted later, from the whole window,
    // differ. A reference is a finished record: those edge seconds are left out of it.
    let last = reference
        .records
        .iter()
        .rposition(|r| r.values[0].value().is_some())
        .expect("recorded seconds");
    for record in &mut reference.records[last.saturating_sub(5)..] {
        record.values = [IagaValue::from_number(99_999.0); 4];
    }
    for record in &mut reference.records {
        if let Some(x) = record.values[0].value() {
            record.values[0] = IagaValue::from_number((x * 1.0005 * 100.0).round() / 100.0);
        }
    }
    let reference_iaga = write_iaga(&reference.header, &reference.records).expect("writable");

    let other_month = std::fs::read_to_string(
        taratura_tests::workspace_root().join("tests/fixtures/usgs/BOU201601vmin.min"),
    )
    .expect("the Boulder month");
    // Refusals: nothing recorded, the step unchanged.
    for (body, expected) in [
        (
            json!({"action": "compare"}),
            "the day before, the day after, or both",
        ),
        (
            json!({"action": "compare", "before": {"recording": recording, "reference_iaga": "not IAGA"}}),
            "the day before: the reference file",
        ),
        (
            json!({"action": "compare", "before": {"recording": "nothing.bin", "reference_iaga": reference_iaga}}),
            "no recording named",
        ),
        // A reference of another month (the real Boulder January 2016): nothing in common.
        (
            json!({"action": "compare", "before": {"recording": recording, "reference_iaga": other_month}}),
            "the two files do not overlap in time",
        ),
        (
            json!({"action": "compare", "before": {"recording": recording, "reference_iaga": reference_iaga, "extra": 1}}),
            "unknown field",
        ),
    ] {
        let (code, answer) = admin.post(&actions, body.clone()).await;
        assert!(
            code == 400 || code == 404 || code == 422,
            "{body}: {code} {answer}"
        );
        assert!(
            answer.to_string().contains(expected),
            "{body}: {answer} does not say {expected:?}"
        );
        let view = idle(&admin, id).await;
        assert_eq!(step_tag(&view), "comparison");
        assert!(
            view["results"]["comparison"].is_null(),
            "{}",
            view["results"]
        );
    }

    let (code, answer) = admin
        .post(
            &actions,
            json!({"action": "compare", "note": "simulated day",
                   "before": {"recording": recording, "reference_iaga": reference_iaga}}),
        )
        .await;
    assert_eq!(code, 200, "{answer}");
    let view = idle(&admin, id).await;
    assert_eq!(view["status"], "done", "{}", view["step"]);
    let record = &view["results"]["comparison"];
    assert_eq!(record["kind"], "recorded", "{record}");
    assert_eq!(record["note"], "simulated day");
    assert!(record["after"].is_null());
    let elements = record["before"]["elements"].as_array().expect("elements");
    let x = elements
        .iter()
        .find(|e| e["candidate_element"] == "X")
        .expect("X compared");
    assert!(x["pairs"].as_u64().unwrap_or(0) > 30, "{x}");
    // The reference is the candidate ×1.0005: the ratio candidate/reference is 1/1.0005,
    // within the error the report states, or said to be not resolvable.
    let ratio = x["scale_ratio"].as_f64().expect("ratio");
    let se = x["scale_ratio_std_error"].as_f64().expect("se");
    if x["resolvable"] == true {
        // Within three of the stated standard errors (a false alarm in 0.3 % of runs). Over a
        // calibration's rotations the sensor stands at a few positions tens of µT apart, and
        // the readings of one position repeat one rounded value: the stated error counts
        // their rounding once, not once per reading (docs/comparison.md).
        let z = (ratio - 1.0 / 1.0005) / se;
        eprintln!(
            "X ratio {ratio} ± {se}: {:+.3} ppm off, z = {z:.1}",
            (ratio * 1.0005 - 1.0) * 1e6
        );
        assert!(z.abs() <= 3.0, "{ratio} ± {se}: z = {z:.1}");
    } else {
        assert!(
            x["verdict"]
                .as_str()
                .unwrap_or_default()
                .starts_with("not resolvable"),
            "{x}"
        );
    }
    // F is not measured by the LEMI-025 (99999): left out with the reason, not an error.
    assert!(
        record["before"]["skipped"].to_string().contains('F'),
        "{}",
        record["before"]["skipped"]
    );
}
