//! A whole calibration with the scalar calibration after part 2 (issue 12, item 3), driven
//! through the HTTP API against the simulator at a high rate: the operator sets each named
//! level position with the simulator's control API (`{"matrix": …}`, its hands) and records
//! it; the session nulls every axis, reads a settled window and the reference F, and fits the
//! nine parameters after the last position.
//!
//! The recovered parameters must match the simulator's truth within the session's stated 95 %
//! intervals, `coverage_factor_95 × σ` (the fit's own factor: 1.96 for stated uncertainties),
//! the truth taken as the nine parameters see it: `s = K1stored/K1true`, offsets `s·O`, the
//! angles as they are (docs/vector-calibration.md). The export carries the fit and the `.def`
//! fields it would change, the certificate the nine parameters and the "not written" note,
//! and nothing of it reaches the instrument.

use crate::calibration_support;

use std::time::{Duration, Instant};

use calibration_support::{check_against_truth, truth_file};
use serde_json::{Value, json};
use taratura_tests::calibration::{Operator, step_tag};
use taratura_tests::client::ApiClient;
use taratura_tests::server::TaraturaServer;

/// Simulated seconds per wall second.
const RATE: f64 = 50.0;
/// The site difference the simulator has and the session is told.
const DELTA_F: f64 = 3.0;

fn events(view: &Value) -> Vec<Value> {
    view["events"].as_array().cloned().unwrap_or_default()
}

fn time_of(entry: &Value) -> chrono::DateTime<chrono::FixedOffset> {
    chrono::DateTime::parse_from_rfc3339(entry["time"].as_str().expect("a time")).expect("RFC 3339")
}

fn number(value: &Value) -> f64 {
    value
        .as_f64()
        .unwrap_or_else(|| panic!("a number, got {value}"))
}

fn triple(value: &Value) -> [f64; 3] {
    [0, 1, 2].map(|i| number(&value[i]))
}

/// The stored coefficients the simulator holds now (`K1x`, …).
async fn stored(admin: &ApiClient) -> Value {
    let (_, state) = admin.get("/api/simulator/state").await;
    state["stored_coefficients"].clone()
}

#[tokio::test]
async fn a_calibration_with_24_level_positions_recovers_the_offsets_and_angles() {
    let dir = tempfile::tempdir().expect("temp dir");
    let truth_path = truth_file(dir.path(), DELTA_F, 3.0, 40.0);
    let server = TaraturaServer::simulated(RATE, &["--sim-truth", &truth_path]).await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let body = json!({
        "note": "calibration with the scalar calibration",
        "site_difference": {"delta_f_nt": DELTA_F, "u_nt": 0.1},
        "vector_calibration": {"orientations": 24},
    });
    let (mut op, view) = Operator::start(&admin, body).await;
    assert_eq!(view["results"]["vector"]["orientations"], 24);

    let at_vector = op
        .run_until(|view| step_tag(view) == "vector_position")
        .await;
    assert_eq!(
        at_vector["step"]["id"]["number"], 1,
        "{}",
        at_vector["step"]
    );
    assert_eq!(at_vector["step"]["part"], "vector");
    assert_eq!(
        at_vector["step"]["vector_position"]["down"],
        json!({"axis": "z", "negative": false})
    );
    let coefficients_before_vector = stored(&admin).await;
    let first_entry = events(&at_vector).len();
    let wall = Instant::now();
    let mut seen = Vec::new();
    let after = op
        .run_until(|view| step_tag(view) != "vector_position")
        .await;
    let wall_s = wall.elapsed().as_secs_f64();
    for entry in &events(&after)[first_entry..] {
        if entry["event"]["event"] == "vector_position_recorded" {
            seen.push(entry["event"]["number"].as_u64().expect("a number"));
        }
    }
    assert_eq!(
        seen,
        (1..=24).collect::<Vec<_>>(),
        "every position once, in order"
    );
    assert_eq!(step_tag(&after), "comparison", "part 3 follows");
    // The vector part's length in instrument time: from the view at its first step to its
    // last record.
    let vector_entries = &events(&after)[first_entry..];
    let last_record = vector_entries
        .iter()
        .rev()
        .find(|e| e["event"]["event"] == "vector_position_recorded")
        .expect("a record");
    let instrument_s = (time_of(last_record)
        - time_of(events(&at_vector).last().expect("an entry")))
    .as_seconds_f64();
    // Nothing was written: the instrument's coefficients are those part 2 left.
    assert_eq!(stored(&admin).await, coefficients_before_vector);
    let notes: Vec<&str> = vector_entries
        .iter()
        .filter_map(|e| e["note"].as_str())
        .collect();

    let view = op.run_to_end().await;
    assert_eq!(view["status"], "done", "{view}");
    let k_figures = check_against_truth(&admin, &view).await;

    // The fit against the truth.
    let vector = &view["results"]["vector"];
    let record = &vector["fit"];
    assert!(record["refused"].is_null(), "{}", record["refused"]);
    let fit = &record["fit"];
    assert_eq!(fit["n"], 24);
    assert_eq!(fit["noise"], "stated");
    let k = number(&fit["coverage_factor_95"]);
    assert!(
        (k - 1.96).abs() < 1e-3,
        "stated noise: the normal factor, {k}"
    );
    assert!((number(&fit["common_f_uncertainty_nt"]) - 0.1).abs() < 1e-12);
    let (_, truth) = admin.get("/api/simulator/truth").await;
    let instrument = &truth["instrument"];
    let k1_true = triple(&instrument["k1_true"]);
    let offsets_true = triple(&instrument["offsets_nt"]);
    let angles_true = triple(&instrument["non_orthogonality_arcmin"]);
    let k1_stored = ["K1x", "K1y", "K1z"].map(|key| number(&coefficients_before_vector[key]));
    let scale = triple(&fit["scale"]);
    let offsets = triple(&fit["offset_nt"]);
    let angles = triple(&fit["non_orthogonality_arcmin"]);
    let u_scale = triple(&fit["scale_std_error"]);
    let u_offsets = triple(&fit["offset_std_error_nt"]);
    let u_angles = triple(&fit["non_orthogonality_std_error_arcmin"]);
    let mut figures = String::new();
    let mut failures = Vec::new();
    for (a, axis) in ["X", "Y", "Z"].into_iter().enumerate() {
        let s = k1_stored[a] / k1_true[a];
        for (what, found, expected, sigma, unit, factor) in [
            ("scale − 1", scale[a] - 1.0, s - 1.0, u_scale[a], "ppm", 1e6),
            (
                "offset",
                offsets[a],
                s * offsets_true[a],
                u_offsets[a],
                "pT",
                1e3,
            ),
            ("angle", angles[a], angles_true[a], u_angles[a], "″", 60.0),
        ] {
            let off = found - expected;
            figures += &format!(
                "{axis} {what}: {:+.3} {unit} (truth {:+.3}, σ {:.3} {unit}, {:+.2}σ)\n",
                found * factor,
                expected * factor,
                sigma * factor,
                off / sigma
            );
            if off.abs() > k * sigma {
                failures.push(format!("{axis} {what}: {off:e} beyond {k}·{sigma:e}"));
            }
        }
    }
    // The scale factors' σ without the site difference's common share (s·u/F).
    let f_mean = number(&fit["f_mean_nt"]);
    let noise_only: Vec<String> = (0..3)
        .map(|a| {
            let common = scale[a] * 0.1 / f_mean;
            format!(
                "{:.3}",
                (u_scale[a].powi(2) - common.powi(2)).max(0.0).sqrt() * 1e6
            )
        })
        .collect();
    figures += &format!(
        "scale σ without ΔF's share: {} ppm\n",
        noise_only.join(", ")
    );
    let summary = format!(
        "scalar calibration, 24 positions at rate {RATE}: wall {wall_s:.1} s, instrument \
         {instrument_s:.0} s ({:.1} s per position), RMS |B| − F {:.3} nT → {:.4} nT, \
         condition {:.2}, χ²/ν {:.2}, σ_F common 0.1 nT\n{figures}{k_figures}",
        instrument_s / 24.0,
        number(&fit["uncorrected_rms_nt"]),
        number(&fit["rms_residual_nt"]),
        number(&fit["condition_number"]),
        number(&fit["chi2_per_dof"]),
    );
    eprintln!("{summary}");
    assert!(failures.is_empty(), "{failures:#?}\n{summary}");
    assert!(number(&fit["rms_residual_nt"]) < 0.02, "{summary}");
    assert!(number(&fit["condition_number"]) < 3.0, "{summary}");
    // Every position was nulled within ±2 nT and checked against its named direction.
    for position in vector["positions"].as_array().expect("positions") {
        let error = number(&position["direction_error_deg"]);
        assert!(error < 1.0, "position {}: {error}°", position["number"]);
    }
    assert!(notes.iter().all(|n| !n.contains("cannot")), "{notes:#?}");

    // The export: the session record with the fit and the .def fields it would change.
    let id = op.id;
    let (code, export) = admin.get(&format!("/api/calibrations/{id}/export")).await;
    assert_eq!(code, 200);
    let exported = &export["record"]["procedure"]["vector"];
    assert_eq!(exported["positions"].as_array().map(Vec::len), Some(24));
    assert_eq!(exported["fit"]["fit"]["n"], 24);
    let def_fields = exported["fit"]["def_fields"]
        .as_array()
        .expect("def fields");
    let keys: Vec<&str> = def_fields
        .iter()
        .filter_map(|f| f["key"].as_str())
        .collect();
    assert_eq!(
        keys,
        [
            "Ax1", "Ay1", "Az1", "Kxy", "Kyz", "Kxz", "K1x", "K1y", "K1z"
        ]
    );
    let unconfirmed = def_fields
        .iter()
        .filter(|f| f["meaning_confirmed"] == false)
        .count();
    assert_eq!(unconfirmed, 6);
    assert_eq!(
        export["record"]["procedure"]["config"]["vector"]["orientations"],
        24
    );

    // The certificate: the nine parameters and the note.
    let (code, html) = admin
        .get_text(&format!("/api/calibrations/{id}/certificate"))
        .await;
    assert_eq!(code, 200);
    for parameter in [
        "s_x − 1",
        "s_y − 1",
        "s_z − 1",
        "offset X",
        "offset Y",
        "offset Z",
        "angle xy",
        "angle xz",
        "angle yz",
    ] {
        assert!(
            html.contains(&format!("data-parameter=\"{parameter}\"")),
            "{parameter} missing from the certificate"
        );
    }
    let note = "not written until the meaning of the .def&#39;s offset and non-orthogonality \
                fields is confirmed on a real LEMI-025";
    let plain = note.replace("&#39;", "'");
    assert!(
        html.contains(note) || html.contains(&plain),
        "the certificate does not say the result is not written"
    );
    assert!(html.contains("95 % interval (± 1.96·u)"), "{html}");
}

/// A position set wrong is refused by its direction check and recorded once set right; `kill
/// -9` in the middle of a position's window, then a restart: the session comes back at that
/// position with the others kept, measures it again from its beginning, and completes.
#[tokio::test]
async fn a_wrong_position_is_refused_and_a_crash_mid_position_resumes_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let truth_path = truth_file(dir.path(), DELTA_F, 3.0, 40.0);
    let mut server = TaraturaServer::simulated(RATE, &["--sim-truth", &truth_path]).await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let body = json!({
        "site_difference": {"delta_f_nt": DELTA_F, "u_nt": 0.1},
        "comparison": false,
        "vector_calibration": {"orientations": 12},
    });
    let (mut op, _) = Operator::start(&admin, body).await;
    let id = op.id;
    let at_two = op
        .run_until(|view| step_tag(view) == "vector_position" && view["step"]["id"]["number"] == 2)
        .await;
    // The hands set position 1 ("Z down, X towards magnetic north") again instead of 2.
    let mut wrong = at_two.clone();
    let first = taratura_shared::vector::level_positions(2)[0].clone();
    wrong["step"]["vector_position"] = serde_json::to_value(&first).expect("a position");
    op.set_level_position(&wrong).await;
    let (code, _) = op.send(json!({"action": "record"})).await;
    assert_eq!(code, 202);
    let refused = op.idle().await;
    let error = refused["last_error"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(
        error.contains("field direction within 10°"),
        "a wrong position is refused by its direction: {error}"
    );
    assert_eq!(refused["step"]["id"]["number"], 2, "still at position 2");
    op.set_level_position(&at_two).await;
    op.must(json!({"action": "record"})).await;

    // Kill the server in the middle of position 4's window.
    let at_four = op.run_until(|view| view["step"]["id"]["number"] == 4).await;
    op.set_level_position(&at_four).await;
    let (code, answer) = op.send(json!({"action": "record"})).await;
    assert_eq!(code, 202, "{answer}");
    let during = loop {
        let view = op.view().await;
        if view["busy"]["phase"]
            .as_str()
            .is_some_and(|p| p.contains("reading window: averaging"))
        {
            break view;
        }
        assert!(
            !view["busy"].is_null(),
            "position 4 finished before the kill"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let before = events(&during).len();
    drop(op);
    server.kill9().await;

    let server = server.restart().await;
    let admin = server.admin().await;
    admin.wait_streaming_with_coefficients().await;
    let mut op = Operator::resume(&admin, id);
    let view = op.view().await;
    assert_eq!(view["step"]["id"]["number"], 4, "resumed at position 4");
    assert_eq!(
        view["results"]["vector"]["positions"]
            .as_array()
            .map(Vec::len),
        Some(3),
        "positions 1–3 kept"
    );
    assert!(events(&view).len() >= before);
    let resumed = op.idle().await;
    let notes: Vec<String> = events(&resumed)
        .iter()
        .filter_map(|e| e["note"].as_str().map(str::to_string))
        .collect();
    assert!(
        notes
            .iter()
            .any(|n| n.contains("the record that was running when the server stopped")),
        "{notes:#?}"
    );
    assert!(resumed["last_error"].is_null(), "{}", resumed["last_error"]);
    assert_eq!(
        resumed["step"]["id"]["number"], 5,
        "position 4 measured again"
    );
    let (code, _) = admin.post("/api/control/take", json!({})).await;
    assert_eq!(code, 200);
    let done = op.run_to_end().await;
    assert_eq!(done["status"], "done", "{done}");
    let fit = &done["results"]["vector"]["fit"]["fit"];
    assert_eq!(fit["n"], 12);
    let recorded: Vec<u64> = events(&done)
        .iter()
        .filter(|e| e["event"]["event"] == "vector_position_recorded")
        .filter_map(|e| e["event"]["number"].as_u64())
        .collect();
    assert_eq!(recorded, (1..=12).collect::<Vec<_>>(), "each position once");
    eprintln!(
        "12 positions after a crash: RMS {:.4} nT, condition {:.2}",
        number(&fit["rms_residual_nt"]),
        number(&fit["condition_number"])
    );
}
