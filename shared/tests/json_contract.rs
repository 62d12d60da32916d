//! The JSON of the internally tagged enums and of the flattened comparison element, byte for
//! byte: these texts are a contract with scripts and other observatories' tools. Each value
//! must serialise to exactly the text recorded here (taken from the derived encoders before
//! the browser got its own decoders) and decode back from it, from the same object with its
//! keys in another order (sorted, so that the tag is rarely first) and with unknown keys added.
//!
//! Run it both ways: `cargo test -p taratura-shared --test json_contract` checks serde's
//! derived decoders (the server's), `… --features lean-decode` the browser's (through
//! serde_json and through `lean_de::from_str`, the front end's entry point).

use std::fmt::Debug;

use chrono::{DateTime, Utc};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use taratura_shared::Axis;
use taratura_shared::api::instrument::LinkState;
use taratura_shared::api::{CalibrationEventView, CommandOutcome, WriteOrigin};
use taratura_shared::coefficients::{CoefficientChange, CoefficientKey, Coefficients};
use taratura_shared::comparison::{
    ComparisonReport, ComponentComparison, ElementComparison, SkippedElement,
};
use taratura_shared::math::drift::K2DriftWindows;
use taratura_shared::math::k1::K1Correction;
use taratura_shared::math::null::NullStep;
use taratura_shared::math::window::{Sample, WindowStats};
use taratura_shared::procedure::record::ComparisonRecord;
use taratura_shared::procedure::{
    Coefficient, Confirmation, Event, Observation, Outcome, PerAxis, Position, Precondition,
    PreconditionStatus, StepDirection, StepId,
};

fn time(seconds: i64) -> DateTime<Utc> {
    DateTime::from_timestamp(1_426_000_000 + seconds, 250_000_000).expect("a time")
}

fn window(mean_nt: f64) -> WindowStats {
    WindowStats {
        count: 60,
        mean_nt,
        std_dev_nt: Some(0.1 + 0.2),
        min_nt: mean_nt - 0.02,
        max_nt: mean_nt + 0.02,
        first: time(0),
        last: time(59),
    }
}

fn report() -> ComparisonReport {
    let stats = ComponentComparison {
        pairs: 1440,
        mean_difference: 46.700392201597424,
        std_difference: 0.0014810272217592624,
        scale_ratio: 1.002099999999953,
        scale_ratio_std_error: 3.1743628372105367e-12,
        offset: 0.5,
        fit_rms: 0.01,
        correlation: Some(0.9999999999999999),
        reference_resolution: 0.01,
        candidate_resolution: 0.0,
        rounding_noise: 0.002886751345948129,
        effective_pairs: 3.0,
        scale_ratio_std_error_scatter: 7.098091089251859e-13,
        scale_ratio_dilution: -0.0,
        mean_difference_std_error: 0.0008550714651598737,
        reference_span: 1.9999980013344612,
        tolerance: 0.0005,
        resolvable: true,
        span_to_resolve: None,
        verdict: "resolved: ±500 ppm".into(),
        scale_ratio_std_error_local: 3.0e-12,
        error_blocks: 20,
        drift_per_day: Some(-0.0125),
        drift_per_day_std_error: Some(0.003),
        time_shift_s: Some(2.3),
        time_shift_std_error_s: Some(0.004),
        time_shift_resolvable: true,
        time_aligned: false,
    };
    ComparisonReport {
        reference_station: Some("AQU".into()),
        candidate_station: None,
        start: Some(time(0)),
        end: Some(time(3540)),
        elements: vec![ElementComparison {
            reference_element: "H".into(),
            candidate_element: "X".into(),
            stats,
        }],
        skipped: vec![SkippedElement {
            element: "F".into(),
            reason: "all missing".into(),
        }],
        cadence_note: Some("paired as they are".into()),
    }
}

/// Decodes with serde_json and, with `lean-decode`, also with the browser's entry point
/// (`lean_de::from_str`), which must agree.
fn decode<T: DeserializeOwned + PartialEq + Debug>(text: &str) -> serde_json::Result<T> {
    let plain = serde_json::from_str::<T>(text);
    #[cfg(feature = "lean-decode")]
    {
        let lean = taratura_shared::lean_de::from_str::<T>(text);
        match (&plain, &lean) {
            (Ok(a), Ok(b)) => assert_eq!(a, b, "{text}"),
            (Err(_), Err(_)) => {}
            _ => panic!("the two decoders disagree on {text}: {plain:?} and {lean:?}"),
        }
    }
    plain
}

/// `value` serialises to `golden`, and decodes back from it, from its keys sorted and from it
/// with an unknown key added to every object.
fn check<T: Serialize + DeserializeOwned + PartialEq + Debug>(value: &T, golden: &str) {
    let text = serde_json::to_string(value).expect("serialise");
    assert_eq!(text, golden, "the JSON of {value:?} changed");
    let back: T = decode(golden).expect("decode the recorded text");
    assert_eq!(&back, value, "decoded from {golden}");
    // serde_json's maps are sorted: keys in alphabetical order, the tag wherever it falls.
    let mut tree: Value = serde_json::from_str(golden).expect("a JSON value");
    let sorted = serde_json::to_string(&tree).expect("sorted");
    let back: T = decode(&sorted).expect("decode with the keys sorted");
    assert_eq!(&back, value, "decoded from {sorted}");
    add_unknown_keys(&mut tree);
    let extended = serde_json::to_string(&tree).expect("extended");
    let back: T = decode(&extended).expect("decode with unknown keys");
    assert_eq!(&back, value, "decoded from {extended}");
}

fn add_unknown_keys(value: &mut Value) {
    match value {
        Value::Object(map) => {
            for v in map.values_mut() {
                add_unknown_keys(v);
            }
            // A coefficient set refuses unknown keys, on purpose (a typo must not pass).
            if map.contains_key("Ax1") {
                return;
            }
            map.insert("zz_unknown".into(), serde_json::json!({"a": [1, "two"]}));
        }
        Value::Array(items) => items.iter_mut().for_each(add_unknown_keys),
        _ => {}
    }
}

#[test]
fn step_ids() {
    let cases: [(StepId, &str); 12] = [
        (StepId::FieldStability, r#"{"step":"field_stability"}"#),
        (
            StepId::Align {
                axis: Axis::Z,
                position: Position::Parallel,
            },
            r#"{"step":"align","axis":"z","position":"parallel"}"#,
        ),
        (
            StepId::Null {
                axis: Axis::X,
                position: Position::Antiparallel,
            },
            r#"{"step":"null","axis":"x","position":"antiparallel"}"#,
        ),
        (
            StepId::ReferenceField { axis: Axis::Y },
            r#"{"step":"reference_field","axis":"y"}"#,
        ),
        (StepId::WriteK1, r#"{"step":"write_k1"}"#),
        (StepId::K2Orient, r#"{"step":"k2_orient"}"#),
        (
            StepId::K2Baseline { iteration: 2 },
            r#"{"step":"k2_baseline","iteration":2}"#,
        ),
        (
            StepId::K2Measure {
                axis: Axis::Y,
                iteration: 1,
            },
            r#"{"step":"k2_measure","axis":"y","iteration":1}"#,
        ),
        (
            StepId::WriteK2 { iteration: 3 },
            r#"{"step":"write_k2","iteration":3}"#,
        ),
        (StepId::Comparison, r#"{"step":"comparison"}"#),
        (StepId::Done, r#"{"step":"done"}"#),
        (StepId::Aborted, r#"{"step":"aborted"}"#),
    ];
    for (value, golden) in &cases {
        check(value, golden);
    }
}

#[test]
fn preconditions() {
    let cases: [(Precondition, &str); 13] = [
        (
            Precondition::OtherDacZero { axis: Axis::X },
            r#"{"kind":"other_dac_zero","axis":"x"}"#,
        ),
        (
            Precondition::TransverseReading { axis: Axis::Y },
            r#"{"kind":"transverse_reading","axis":"y"}"#,
        ),
        (
            Precondition::NullReading { axis: Axis::Z },
            r#"{"kind":"null_reading","axis":"z"}"#,
        ),
        (Precondition::FieldRange, r#"{"kind":"field_range"}"#),
        (
            Precondition::ReferenceSamples {
                position: Position::Antiparallel,
            },
            r#"{"kind":"reference_samples","position":"antiparallel"}"#,
        ),
        (
            Precondition::Part2Reading { axis: Axis::X },
            r#"{"kind":"part2_reading","axis":"x"}"#,
        ),
        (
            Precondition::StepCode {
                axis: Axis::Y,
                direction: StepDirection::Plus,
            },
            r#"{"kind":"step_code","axis":"y","direction":"plus"}"#,
        ),
        (
            Precondition::StepReading {
                axis: Axis::Z,
                direction: StepDirection::Minus,
            },
            r#"{"kind":"step_reading","axis":"z","direction":"minus"}"#,
        ),
        (
            Precondition::InMeasuringRange { axis: Axis::X },
            r#"{"kind":"in_measuring_range","axis":"x"}"#,
        ),
        (
            Precondition::DacAtBaseline { axis: Axis::Y },
            r#"{"kind":"dac_at_baseline","axis":"y"}"#,
        ),
        (
            Precondition::StepMatchesPlan {
                axis: Axis::Z,
                direction: StepDirection::Plus,
            },
            r#"{"kind":"step_matches_plan","axis":"z","direction":"plus"}"#,
        ),
        (
            Precondition::CoefficientMatches {
                axis: Axis::X,
                coefficient: Coefficient::K2,
            },
            r#"{"kind":"coefficient_matches","axis":"x","coefficient":"k2"}"#,
        ),
        (
            Precondition::ObservationFresh,
            r#"{"kind":"observation_fresh"}"#,
        ),
    ];
    for (value, golden) in &cases {
        check(value, golden);
    }
    let status = PreconditionStatus {
        precondition: Precondition::NullReading { axis: Axis::Z },
        name: "null reading Z".into(),
        ok: false,
        value: 1.25,
        limit: 1.0,
    };
    check(
        &status,
        r#"{"precondition":{"kind":"null_reading","axis":"z"},"name":"null reading Z","ok":false,"value":1.25,"limit":1.0}"#,
    );
}

#[test]
fn confirmations_and_outcomes() {
    check(
        &Confirmation::SensorAligned {
            axis: Axis::Z,
            position: Position::Antiparallel,
        },
        r#"{"what":"sensor_aligned","axis":"z","position":"antiparallel"}"#,
    );
    check(
        &Confirmation::SensorInMeridian,
        r#"{"what":"sensor_in_meridian"}"#,
    );
    let cases: [(Outcome, &str); 5] = [
        (
            Outcome::Observed {
                checks: vec![PreconditionStatus {
                    precondition: Precondition::OtherDacZero { axis: Axis::Y },
                    name: "DAC Y at 0".into(),
                    ok: true,
                    value: 0.0,
                    limit: 0.0,
                }],
                suggested_null: Some(NullStep {
                    dac: -1234,
                    change_codes: 17,
                    predicted_reading_nt: -0.042,
                }),
            },
            r#"{"outcome":"observed","checks":[{"precondition":{"kind":"other_dac_zero","axis":"y"},"name":"DAC Y at 0","ok":true,"value":0.0,"limit":0.0}],"suggested_null":{"dac":-1234,"change_codes":17,"predicted_reading_nt":-0.042}}"#,
        ),
        (
            Outcome::Observed {
                checks: vec![],
                suggested_null: None,
            },
            r#"{"outcome":"observed","checks":[],"suggested_null":null}"#,
        ),
        (
            Outcome::Advanced {
                completed: StepId::WriteK1,
                next: StepId::K2Orient,
            },
            r#"{"outcome":"advanced","completed":{"step":"write_k1"},"next":{"step":"k2_orient"}}"#,
        ),
        (
            Outcome::Rewound {
                remeasure: StepId::Null {
                    axis: Axis::X,
                    position: Position::Parallel,
                },
                discarded: vec![StepId::ReferenceField { axis: Axis::X }, StepId::WriteK1],
                next: StepId::Null {
                    axis: Axis::X,
                    position: Position::Parallel,
                },
            },
            r#"{"outcome":"rewound","remeasure":{"step":"null","axis":"x","position":"parallel"},"discarded":[{"step":"reference_field","axis":"x"},{"step":"write_k1"}],"next":{"step":"null","axis":"x","position":"parallel"}}"#,
        ),
        (Outcome::Aborted, r#"{"outcome":"aborted"}"#),
    ];
    for (value, golden) in &cases {
        check(value, golden);
    }
}

#[test]
fn events() {
    let per_axis = PerAxis {
        x: 2.2154321,
        y: -2.25,
        z: 47_123.456_789_012_34,
    };
    let cases: [(Event, &str); 12] = [
        (
            Event::Observation(Observation {
                time: time(1),
                dac: [-12, 0, 32_767],
                reading_nt: [0.1 + 0.2, -1e-7, 4000.0],
            }),
            r#"{"event":"observation","time":"2015-03-10T15:06:41.250Z","dac":[-12,0,32767],"reading_nt":[0.30000000000000004,-1e-7,4000.0]}"#,
        ),
        (
            Event::ReferenceF {
                samples: vec![
                    Sample::new(time(0), 47_000.125),
                    Sample::new(time(1), 47_000.5),
                ],
            },
            r#"{"event":"reference_f","samples":[{"time":"2015-03-10T15:06:40.250Z","value_nt":47000.125},{"time":"2015-03-10T15:06:41.250Z","value_nt":47000.5}]}"#,
        ),
        (
            Event::Confirm {
                confirmation: Confirmation::SensorAligned {
                    axis: Axis::X,
                    position: Position::Parallel,
                },
                time: time(2),
            },
            r#"{"event":"confirm","confirmation":{"what":"sensor_aligned","axis":"x","position":"parallel"},"time":"2015-03-10T15:06:42.250Z"}"#,
        ),
        (
            Event::RecordPosition {
                time: time(3),
                dac: [100, 0, 0],
                readings: [window(0.5), window(-20.0), window(3.0)],
            },
            r#"{"event":"record_position","time":"2015-03-10T15:06:43.250Z","dac":[100,0,0],"readings":[{"count":60,"mean_nt":0.5,"std_dev_nt":0.30000000000000004,"min_nt":0.48,"max_nt":0.52,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},{"count":60,"mean_nt":-20.0,"std_dev_nt":0.30000000000000004,"min_nt":-20.02,"max_nt":-19.98,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},{"count":60,"mean_nt":3.0,"std_dev_nt":0.30000000000000004,"min_nt":2.98,"max_nt":3.02,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"}]}"#,
        ),
        (
            Event::K1Written {
                time: time(4),
                k1: per_axis,
            },
            r#"{"event":"k1_written","time":"2015-03-10T15:06:44.250Z","k1":{"x":2.2154321,"y":-2.25,"z":47123.45678901234}}"#,
        ),
        (
            Event::K2Baseline {
                time: time(5),
                dac: [1, -2, 3],
                readings: [window(1.0), window(2.0), window(3.0)],
            },
            r#"{"event":"k2_baseline","time":"2015-03-10T15:06:45.250Z","dac":[1,-2,3],"readings":[{"count":60,"mean_nt":1.0,"std_dev_nt":0.30000000000000004,"min_nt":0.98,"max_nt":1.02,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},{"count":60,"mean_nt":2.0,"std_dev_nt":0.30000000000000004,"min_nt":1.98,"max_nt":2.02,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},{"count":60,"mean_nt":3.0,"std_dev_nt":0.30000000000000004,"min_nt":2.98,"max_nt":3.02,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"}]}"#,
        ),
        (
            Event::K2IterationMeasured {
                axis: Axis::Z,
                time: time(6),
                dac_plus: 900,
                dac_minus: -900,
                b_plus: window(2000.0),
                b_minus: window(-2000.0),
                drift: None,
            },
            r#"{"event":"k2_iteration_measured","axis":"z","time":"2015-03-10T15:06:46.250Z","dac_plus":900,"dac_minus":-900,"b_plus":{"count":60,"mean_nt":2000.0,"std_dev_nt":0.30000000000000004,"min_nt":1999.98,"max_nt":2000.02,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},"b_minus":{"count":60,"mean_nt":-2000.0,"std_dev_nt":0.30000000000000004,"min_nt":-2000.02,"max_nt":-1999.98,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},"drift":null}"#,
        ),
        (
            Event::K2IterationMeasured {
                axis: Axis::X,
                time: time(7),
                dac_plus: 10,
                dac_minus: -10,
                b_plus: window(20.0),
                b_minus: window(-20.0),
                drift: Some(K2DriftWindows {
                    before: window(0.5),
                    between: window(0.25),
                    after: window(0.0),
                }),
            },
            r#"{"event":"k2_iteration_measured","axis":"x","time":"2015-03-10T15:06:47.250Z","dac_plus":10,"dac_minus":-10,"b_plus":{"count":60,"mean_nt":20.0,"std_dev_nt":0.30000000000000004,"min_nt":19.98,"max_nt":20.02,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},"b_minus":{"count":60,"mean_nt":-20.0,"std_dev_nt":0.30000000000000004,"min_nt":-20.02,"max_nt":-19.98,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},"drift":{"before":{"count":60,"mean_nt":0.5,"std_dev_nt":0.30000000000000004,"min_nt":0.48,"max_nt":0.52,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},"between":{"count":60,"mean_nt":0.25,"std_dev_nt":0.30000000000000004,"min_nt":0.23,"max_nt":0.27,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"},"after":{"count":60,"mean_nt":0.0,"std_dev_nt":0.30000000000000004,"min_nt":-0.02,"max_nt":0.02,"first":"2015-03-10T15:06:40.250Z","last":"2015-03-10T15:07:39.250Z"}}}"#,
        ),
        (
            Event::K2Written {
                time: time(8),
                k2: per_axis,
            },
            r#"{"event":"k2_written","time":"2015-03-10T15:06:48.250Z","k2":{"x":2.2154321,"y":-2.25,"z":47123.45678901234}}"#,
        ),
        (
            Event::Remeasure {
                step: StepId::K2Measure {
                    axis: Axis::Z,
                    iteration: 2,
                },
            },
            r#"{"event":"remeasure","step":{"step":"k2_measure","axis":"z","iteration":2}}"#,
        ),
        (Event::SkipComparison, r#"{"event":"skip_comparison"}"#),
        (
            Event::Abort {
                time: time(9),
                reason: "storm".into(),
            },
            r#"{"event":"abort","time":"2015-03-10T15:06:49.250Z","reason":"storm"}"#,
        ),
    ];
    for (value, golden) in &cases {
        check(value, golden);
    }
    let comparison = Event::ComparisonRecorded {
        start: time(0),
        end: time(86_400),
        note: "DMI FGE at L'Aquila \"quoted\" ü".into(),
        before: Some(Box::new(report())),
        after: None,
    };
    check(
        &comparison,
        &format!(
            r#"{{"event":"comparison_recorded","start":"2015-03-10T15:06:40.250Z","end":"2015-03-11T15:06:40.250Z","note":"DMI FGE at L'Aquila \"quoted\" ü","before":{REPORT},"after":null}}"#
        ),
    );
    // A history entry holds one, or `null` for a server note.
    let entry = CalibrationEventView {
        time: time(10),
        user: "admin".into(),
        event: Some(Event::SkipComparison),
        outcome: Some(Outcome::Advanced {
            completed: StepId::Comparison,
            next: StepId::Done,
        }),
        note: None,
    };
    check(
        &entry,
        r#"{"time":"2015-03-10T15:06:50.250Z","user":"admin","event":{"event":"skip_comparison"},"outcome":{"outcome":"advanced","completed":{"step":"comparison"},"next":{"step":"done"}},"note":null}"#,
    );
    let note = CalibrationEventView {
        event: None,
        outcome: None,
        note: Some("DACs zeroed".into()),
        ..entry
    };
    check(
        &note,
        r#"{"time":"2015-03-10T15:06:50.250Z","user":"admin","event":null,"outcome":null,"note":"DACs zeroed"}"#,
    );
}

/// The JSON of [`report`]: the flattened element keeps its statistics beside the two names.
const REPORT: &str = r#"{"reference_station":"AQU","candidate_station":null,"start":"2015-03-10T15:06:40.250Z","end":"2015-03-10T16:05:40.250Z","elements":[{"reference_element":"H","candidate_element":"X","pairs":1440,"mean_difference":46.700392201597424,"std_difference":0.0014810272217592624,"scale_ratio":1.002099999999953,"scale_ratio_std_error":3.1743628372105367e-12,"offset":0.5,"fit_rms":0.01,"correlation":0.9999999999999999,"reference_resolution":0.01,"candidate_resolution":0.0,"rounding_noise":0.002886751345948129,"effective_pairs":3.0,"scale_ratio_std_error_scatter":7.098091089251859e-13,"scale_ratio_dilution":-0.0,"mean_difference_std_error":0.0008550714651598737,"reference_span":1.9999980013344612,"tolerance":0.0005,"resolvable":true,"span_to_resolve":null,"verdict":"resolved: ±500 ppm","scale_ratio_std_error_local":3e-12,"error_blocks":20,"drift_per_day":-0.0125,"drift_per_day_std_error":0.003,"time_shift_s":2.3,"time_shift_std_error_s":0.004,"time_shift_resolvable":true,"time_aligned":false}],"skipped":[{"element":"F","reason":"all missing"}],"cadence_note":"paired as they are"}"#;

#[test]
fn comparison_records_and_reports() {
    check(&report(), REPORT);
    check(
        &ComparisonRecord::Recorded {
            start: time(0),
            end: time(60),
            note: String::new(),
            before: None,
            after: Some(Box::new(report())),
        },
        &format!(
            r#"{{"kind":"recorded","start":"2015-03-10T15:06:40.250Z","end":"2015-03-10T15:07:40.250Z","note":"","before":null,"after":{REPORT}}}"#
        ),
    );
    check(&ComparisonRecord::Skipped, r#"{"kind":"skipped"}"#);
    // Stored before the statistics existed: defaults.
    let old: ComparisonRecord = serde_json::from_str(
        r#"{"start":"2015-03-25T00:00:00Z","kind":"recorded","end":"2015-03-26T00:00:00Z","note":""}"#,
    )
    .expect("old record");
    assert!(matches!(
        old,
        ComparisonRecord::Recorded {
            before: None,
            after: None,
            ..
        }
    ));
}

#[test]
fn k1_corrections() {
    let cases: [(K1Correction, &str); 3] = [
        (
            K1Correction::NullResidual {
                r1_nt: 0.25,
                r2_nt: -0.5,
            },
            r#"{"kind":"null_residual","r1_nt":0.25,"r2_nt":-0.5}"#,
        ),
        (
            K1Correction::SiteDifference { delta_f_nt: 1.5 },
            r#"{"kind":"site_difference","delta_f_nt":1.5}"#,
        ),
        (
            K1Correction::Misalignment {
                loss1_nt: 0.001,
                loss2_nt: 0.0,
            },
            r#"{"kind":"misalignment","loss1_nt":0.001,"loss2_nt":0.0}"#,
        ),
    ];
    for (value, golden) in &cases {
        check(value, golden);
    }
}

#[test]
fn link_states() {
    let cases: [(LinkState, &str); 3] = [
        (
            LinkState::Connecting { attempt: 3 },
            r#"{"state":"connecting","attempt":3}"#,
        ),
        (
            LinkState::Connected { since: time(0) },
            r#"{"state":"connected","since":"2015-03-10T15:06:40.250Z"}"#,
        ),
        (
            LinkState::Disconnected {
                since: time(1),
                reason: "port gone".into(),
                retry_in_ms: 2000,
            },
            r#"{"state":"disconnected","since":"2015-03-10T15:06:41.250Z","reason":"port gone","retry_in_ms":2000}"#,
        ),
    ];
    for (value, golden) in &cases {
        check(value, golden);
    }
}

#[test]
fn command_outcomes() {
    let mut values = [0.0; 20];
    for (i, v) in values.iter_mut().enumerate() {
        *v = (i as f64 + 1.0) / 3.0;
    }
    let coefficients = Coefficients::from_values(values);
    let coefficients_json = serde_json::to_string(&coefficients).expect("coefficients");
    let cases: [(CommandOutcome, String); 7] = [
        (
            CommandOutcome::DacSet {
                axis: Axis::Y,
                code: -5,
            },
            r#"{"outcome":"dac_set","axis":"y","code":-5}"#.into(),
        ),
        (
            CommandOutcome::Nulled {
                axis: Axis::Z,
                from_code: 10,
                to_code: -3,
                reading_before_nt: 28.75,
                k1: -2.2154321,
            },
            r#"{"outcome":"nulled","axis":"z","from_code":10,"to_code":-3,"reading_before_nt":28.75,"k1":-2.2154321}"#.into(),
        ),
        (CommandOutcome::Started, r#"{"outcome":"started"}"#.into()),
        (CommandOutcome::Stopped, r#"{"outcome":"stopped"}"#.into()),
        (
            CommandOutcome::Coefficients {
                coefficients,
            },
            format!(r#"{{"outcome":"coefficients","coefficients":{coefficients_json}}}"#),
        ),
        (
            CommandOutcome::CoefficientsWritten {
                backup_id: 12,
                changes: vec![
                    CoefficientChange {
                        key: CoefficientKey::Ax1,
                        old: 1.0,
                        new: 1.5,
                        relative_change: Some(0.5),
                    },
                    CoefficientChange {
                        key: CoefficientKey::Az1,
                        old: 0.0,
                        new: 2.0,
                        relative_change: None,
                    },
                ],
                read_back: coefficients,
            },
            format!(
                r#"{{"outcome":"coefficients_written","backup_id":12,"changes":[{{"key":"Ax1","old":1.0,"new":1.5,"relative_change":0.5}},{{"key":"Az1","old":0.0,"new":2.0,"relative_change":null}}],"read_back":{coefficients_json}}}"#
            ),
        ),
        (
            CommandOutcome::TimeSet { time: time(0) },
            r#"{"outcome":"time_set","time":"2015-03-10T15:06:40.250Z"}"#.into(),
        ),
    ];
    assert_eq!(coefficients_json, COEFFICIENTS);
    for (value, golden) in &cases {
        check(value, golden);
    }
}

const COEFFICIENTS: &str = r#"{"Ax1":0.3333333333333333,"Ay1":0.6666666666666666,"Az1":1.0,"Ax2":1.3333333333333333,"Ay2":1.6666666666666667,"Az2":2.0,"Kxy":2.3333333333333335,"Kyz":2.6666666666666665,"Kxz":3.0,"K1x":3.3333333333333335,"K1y":3.6666666666666665,"K1z":4.0,"K2x":4.333333333333333,"K2y":4.666666666666667,"K2z":5.0,"KTF":5.333333333333333,"KTE":5.666666666666667,"KTF0":6.0,"KTE0":6.333333333333333,"KVBAT":6.666666666666667}"#;

#[test]
fn write_origins() {
    let cases: [(WriteOrigin, &str); 4] = [
        (
            WriteOrigin::Import {
                file: Some("LEMI025_25.def".into()),
            },
            r#"{"kind":"import","file":"LEMI025_25.def"}"#,
        ),
        (
            WriteOrigin::Import { file: None },
            r#"{"kind":"import","file":null}"#,
        ),
        (WriteOrigin::Edit, r#"{"kind":"edit"}"#),
        (
            WriteOrigin::Restore { backup: 4 },
            r#"{"kind":"restore","backup":4}"#,
        ),
    ];
    for (value, golden) in &cases {
        assert_eq!(serde_json::to_string(value).expect("json"), *golden);
        assert_eq!(
            &serde_json::from_str::<WriteOrigin>(golden).expect("decode"),
            value
        );
    }
    // A missing file is the default.
    assert_eq!(
        decode::<WriteOrigin>(r#"{"kind":"import"}"#).expect("import"),
        WriteOrigin::Import { file: None }
    );
}

/// What is not one of these is refused, by either decoder.
#[test]
fn refusals() {
    for bad in [
        r#"{"step":"nonsense"}"#,
        r#"{"axis":"x"}"#,
        r#"{"step":"align","axis":"x"}"#,
        r#"{"step":"align","axis":"w","position":"parallel"}"#,
        r#"{"step":7}"#,
        r#"["align"]"#,
        r#""done""#,
        "null",
        "not json",
    ] {
        assert!(decode::<StepId>(bad).is_err(), "{bad}");
    }
    for bad in [
        r#"{"event":"observation","time":"2015-03-10T15:06:41Z","dac":[1,2],"reading_nt":[0,0,0]}"#,
        r#"{"event":"abort","time":"yesterday","reason":""}"#,
        r#"{"event":"confirm","confirmation":{"what":"sensor_upside_down"},"time":"2015-03-10T15:06:41Z"}"#,
        r#"{"event":"remeasure"}"#,
    ] {
        assert!(decode::<Event>(bad).is_err(), "{bad}");
    }
    assert!(decode::<ElementComparison>(r#"{"reference_element":"X"}"#).is_err());
    // An enum that refuses unknown keys refuses them with either decoder.
    assert!(decode::<WriteOrigin>(r#"{"kind":"restore","backup":4,"extra":1}"#).is_err());
    assert!(decode::<WriteOrigin>(r#"{"kind":"edit","extra":1}"#).is_ok());
}

/// With `lean-decode`, a tagged enum's or flattened struct's decoder reads the object's text,
/// which serde's derived decoder of an enclosing internally tagged enum or flattened struct does
/// not hand on: so every internally tagged enum of shared must be a `tagged_enum!` and every
/// flattened struct must have the decoder of `lean_de`'s kind, or the browser could not decode
/// what holds one.
#[test]
fn every_tagged_enum_and_flattened_struct_has_the_browsers_decoder() {
    fn sources(dir: &std::path::Path, found: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("a source folder") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                sources(&path, found);
            } else if path.extension().is_some_and(|e| e == "rs") {
                found.push(path);
            }
        }
    }
    let mut files = Vec::new();
    sources(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut files,
    );
    // The flattened structs with their own decoder under the feature.
    let flattened = ["ElementComparison", "CommandRequest"];
    for file in files {
        let text = std::fs::read_to_string(&file).expect("readable");
        let lines: Vec<&str> = text.lines().map(str::trim).collect();
        for (i, line) in lines.iter().enumerate() {
            let before = || {
                lines[..i]
                    .iter()
                    .rev()
                    .find(|l| !l.starts_with("///") && !l.starts_with("#["))
                    .copied()
                    .unwrap_or("")
            };
            if line.starts_with("#[serde(tag") && !file.ends_with("lean_de.rs") {
                assert_eq!(
                    before(),
                    "tagged_enum! {",
                    "{}:{}: an internally tagged enum outside tagged_enum!",
                    file.display(),
                    i + 1
                );
            }
            if line.starts_with("#[serde(flatten") {
                let owner = lines[..i]
                    .iter()
                    .rev()
                    .find_map(|l| l.strip_prefix("pub struct "))
                    .and_then(|l| l.split_whitespace().next())
                    .unwrap_or("");
                assert!(
                    flattened.contains(&owner),
                    "{}:{}: {owner} flattens a field without the browser's decoder",
                    file.display(),
                    i + 1
                );
            }
            if line.contains("serde(untagged") {
                panic!("{}:{}: an untagged enum", file.display(), i + 1);
            }
        }
    }
}
