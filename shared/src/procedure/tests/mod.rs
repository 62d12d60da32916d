//! Known-truth runs of the whole procedure, every precondition failing, re-measurement,
//! abort, part 3 and resuming from JSON.

mod sim;
mod vector;

use sim::{Sim, Truth, as_f32, do_step, drive_until, seed_k1, seed_k2, time};

use super::*;
use crate::Axis;
use crate::math::drift::K2DriftWindows;
use crate::math::window::{Sample, WindowStats};

fn fresh(k2_ratio: f64) -> (Procedure, Sim) {
    let sim = Sim::new(Truth::new(k2_ratio));
    let p = Procedure::new(sim.config()).expect("valid config");
    (p, sim)
}

fn rel(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// The single failed precondition of a refused event.
fn failed_one(err: ProcedureError) -> PreconditionStatus {
    match err {
        ProcedureError::PreconditionFailed { mut failed, .. } => {
            assert_eq!(failed.len(), 1, "failed: {failed:?}");
            failed.remove(0)
        }
        other => panic!("expected a failed precondition, got {other}"),
    }
}

/// Apply an event that must be refused, checking the procedure is unchanged.
fn refused(p: &mut Procedure, event: Event) -> ProcedureError {
    let before = p.clone();
    let err = p.apply(event).expect_err("the event must be refused");
    assert_eq!(*p, before, "a refused event must not change the procedure");
    err
}

fn window(mean_nt: f64) -> WindowStats {
    WindowStats {
        count: 60,
        mean_nt,
        std_dev_nt: Some(0.01),
        min_nt: mean_nt - 0.02,
        max_nt: mean_nt + 0.02,
        first: time(0),
        last: time(59),
    }
}

#[test]
fn known_truth_run_recovers_k1_and_converges_k2_one_per_mille_off() {
    let (mut p, mut sim) = fresh(1.001);
    let mut completed = Vec::new();
    while p.current_step_id() != StepId::Done {
        if let Outcome::Advanced {
            completed: step, ..
        } = do_step(&mut p, &mut sim)
        {
            completed.push(step);
        }
        assert!(completed.len() < 100, "runaway procedure: {completed:?}");
    }
    // The report's order: storm check, then Z, X, Y.
    let k1_axes: Vec<Axis> = completed
        .iter()
        .filter_map(|s| match s {
            StepId::ReferenceField { axis } => Some(*axis),
            _ => None,
        })
        .collect();
    assert_eq!(completed[0], StepId::FieldStability);
    assert_eq!(k1_axes, vec![Axis::Z, Axis::X, Axis::Y]);

    let r = p.results();
    for axis in Axis::ALL {
        let k1 = r.k1.get(axis).as_ref().expect("K1 measured");
        let truth = *sim.truth.k1.get(axis);
        assert!(
            rel(k1.k1, truth) < 2e-6,
            "{axis}: K1 {} vs truth {truth}: {:.2} ppm",
            k1.k1,
            rel(k1.k1, truth) * 1e6
        );
        // The budget is a few ppm, dominated by u(ΔF) = 0.2 nT (≈ 4 ppm).
        let u = &k1.uncertainty;
        assert!(
            u.combined_ppm > 3.0 && u.combined_ppm < 6.0,
            "{axis}: {u:?}"
        );
        // The ΔF correction was applied, and it moves K1 by ≈ 2·1.5 nT / 93 800 nT.
        assert!(
            k1.corrections
                .contains(&crate::math::k1::K1Correction::SiteDifference { delta_f_nt: 1.5 })
        );
        assert!(
            rel(*r.k1_written.as_ref().expect("written").get(axis), k1.k1) < 1e-7,
            "written value is the refined K1 (float32)"
        );

        let k2 = r.k2.get(axis);
        assert_eq!(k2.iterations.len(), 2, "{axis}: {:?}", k2.iterations);
        let first = &k2.iterations[0];
        // K = K2_true/K2_stored ≈ 1/1.001, outside ±5e-4.
        assert!(!first.within_tolerance);
        assert!(
            rel(first.k, 1.0 / 1.001) < 30e-6,
            "{axis}: first K {}",
            first.k
        );
        assert!(k2.converged);
        let last_k = k2.final_k.expect("measured");
        assert!((last_k - 1.0).abs() <= 5e-4, "{axis}: final K {last_k}");
        let k2_truth = *sim.truth.k2.get(axis);
        assert!(
            rel(*r.k2_in_force.get(axis), k2_truth) < 50e-6,
            "{axis}: K2 {} vs truth {k2_truth}",
            r.k2_in_force.get(axis)
        );
        // The 45° line of the converged measurement.
        let line = k2.iterations[1].line.as_ref().expect("B0 measured");
        assert!(
            (line.angle_deg - 45.0).abs() < 0.01,
            "{axis}: {}°",
            line.angle_deg
        );
    }
    assert!(r.k1.z.as_ref().expect("K1z").k1 < 0.0);
    // K1z < 0: the report's K form has the wrong sign, the signed one is right.
    let z1 = &r.k2.z.iterations[0];
    assert!(z1.k > 0.0 && z1.k_report_form < 0.0);
    assert!(r.field_range.expect("reference seen").is_quiet());
    assert_eq!(r.comparison, Some(record::ComparisonRecord::Skipped));
    // Written: K1 once, K2 once (round 1 only).
    assert_eq!(p.coefficient_writes().len(), 2);
}

#[test]
fn k2_three_parts_in_ten_thousand_off_converges_in_one_iteration() {
    let (mut p, mut sim) = fresh(1.0003);
    drive_until(&mut p, &mut sim, |_| false);
    let r = p.results();
    for axis in Axis::ALL {
        let k2 = r.k2.get(axis);
        assert_eq!(k2.iterations.len(), 1, "{axis}");
        assert!(k2.converged);
        assert!(rel(k2.iterations[0].k, 1.0 / 1.0003) < 30e-6);
        // Within tolerance: nothing written, K2 stays.
        assert_eq!(*r.k2_in_force.get(axis), *seed_k2().get(axis));
    }
    assert_eq!(p.coefficient_writes().len(), 1, "only K1 was written");
}

#[test]
fn resumes_from_json_mid_procedure_with_the_same_result() {
    let stops: [fn(StepId) -> bool; 3] = [
        |s| {
            s == StepId::Null {
                axis: Axis::X,
                position: Position::Antiparallel,
            }
        },
        |s| s == StepId::WriteK1,
        |s| {
            s == StepId::K2Measure {
                axis: Axis::Y,
                iteration: 1,
            }
        },
    ];
    for stop in stops {
        let (mut p, mut sim) = fresh(1.001);
        drive_until(&mut p, &mut sim, stop);
        let json = serde_json::to_string(&p).expect("serialise");
        let mut resumed: Procedure = serde_json::from_str(&json).expect("deserialise");
        assert_eq!(resumed, p);
        assert_eq!(resumed.current_step(), p.current_step());
        let mut sim2 = sim.clone();
        drive_until(&mut p, &mut sim, |_| false);
        drive_until(&mut resumed, &mut sim2, |_| false);
        assert_eq!(resumed.current_step_id(), StepId::Done);
        assert_eq!(resumed.results(), p.results());
        assert_eq!(resumed, p);
    }
}

#[test]
fn storm_before_starting_is_refused() {
    let (mut p, _) = fresh(1.0);
    let samples = vec![
        Sample::new(time(0), 47_000.0),
        Sample::new(time(60), 49_500.0),
    ];
    let status = failed_one(refused(&mut p, Event::ReferenceF { samples }));
    assert_eq!(status.precondition, Precondition::FieldRange);
    assert_eq!((status.value, status.limit), (2500.0, 2000.0));
    let err = refused(
        &mut p,
        Event::ReferenceF {
            samples: vec![Sample::new(time(0), 47_000.0)],
        },
    );
    assert!(matches!(
        err,
        ProcedureError::MissingInput {
            input: InputKind::ReferenceSamples,
            ..
        }
    ));
}

/// A procedure at Align Z parallel, and the code nulling Z roughly.
fn at_align_z() -> (Procedure, Sim) {
    let (mut p, mut sim) = fresh(1.0);
    drive_until(&mut p, &mut sim, |s| matches!(s, StepId::Align { .. }));
    assert_eq!(
        p.current_step_id(),
        StepId::Align {
            axis: Axis::Z,
            position: Position::Parallel
        }
    );
    (p, sim)
}

fn observe(p: &mut Procedure, t: i64, dac: [i32; 3], reading_nt: [f64; 3]) -> Outcome {
    p.apply(Event::Observation(Observation {
        time: time(t),
        dac,
        reading_nt,
    }))
    .expect("observation")
}

fn confirm_z_parallel(t: i64) -> Event {
    Event::Confirm {
        confirmation: Confirmation::SensorAligned {
            axis: Axis::Z,
            position: Position::Parallel,
        },
        time: time(t),
    }
}

#[test]
fn alignment_needs_other_dacs_at_zero_and_small_transverse_readings() {
    let (mut p, _) = at_align_z();
    let err = refused(&mut p, confirm_z_parallel(0));
    assert!(matches!(
        err,
        ProcedureError::MissingInput {
            input: InputKind::Observation,
            ..
        }
    ));

    observe(&mut p, 100, [5, 0, 21_800], [30.0, -40.0, 12.0]);
    let s = failed_one(refused(&mut p, confirm_z_parallel(101)));
    assert_eq!(s.precondition, Precondition::OtherDacZero { axis: Axis::X });
    assert_eq!((s.value, s.limit), (5.0, 0.0));

    observe(&mut p, 200, [0, 0, 21_800], [30.0, -140.0, 12.0]);
    let s = failed_one(refused(&mut p, confirm_z_parallel(201)));
    assert_eq!(
        s.precondition,
        Precondition::TransverseReading { axis: Axis::Y }
    );
    assert_eq!((s.value, s.limit), (140.0, 100.0));

    observe(&mut p, 300, [0, 0, 21_800], [30.0, -40.0, 12.0]);
    let s = failed_one(refused(&mut p, confirm_z_parallel(331)));
    assert_eq!(s.precondition, Precondition::ObservationFresh);
    assert_eq!((s.value, s.limit), (31.0, 30.0));

    let err = refused(
        &mut p,
        Event::Confirm {
            confirmation: Confirmation::SensorAligned {
                axis: Axis::Z,
                position: Position::Antiparallel,
            },
            time: time(301),
        },
    );
    assert!(matches!(err, ProcedureError::WrongTarget { .. }));

    let outcome = p.apply(confirm_z_parallel(310)).expect("aligned");
    assert_eq!(
        outcome,
        Outcome::Advanced {
            completed: StepId::Align {
                axis: Axis::Z,
                position: Position::Parallel
            },
            next: StepId::Null {
                axis: Axis::Z,
                position: Position::Parallel
            }
        }
    );
}

#[test]
fn live_checks_show_each_precondition_with_value_and_limit() {
    let (mut p, mut sim) = at_align_z();
    do_step(&mut p, &mut sim);
    let obs = Observation {
        time: time(sim.now),
        dac: [0, 0, -21_000],
        reading_nt: [50.0, -120.0, 0.4],
    };
    let checks = p.check(&obs);
    let summary: Vec<(Precondition, bool, f64, f64)> = checks
        .iter()
        .map(|s| (s.precondition, s.ok, s.value, s.limit))
        .collect();
    assert_eq!(
        summary,
        vec![
            (Precondition::OtherDacZero { axis: Axis::X }, true, 0.0, 0.0),
            (Precondition::OtherDacZero { axis: Axis::Y }, true, 0.0, 0.0),
            (
                Precondition::TransverseReading { axis: Axis::X },
                true,
                50.0,
                100.0
            ),
            (
                Precondition::TransverseReading { axis: Axis::Y },
                false,
                120.0,
                100.0
            ),
            (Precondition::NullReading { axis: Axis::Z }, true, 0.4, 1.0),
        ]
    );
    // check() stores nothing; an Observation event stores it and returns the same checks
    // and the one-step null with K1z in force.
    assert!(p.last_observation() != Some(&obs));
    let obs = Observation {
        reading_nt: [50.0, -20.0, 37.3],
        ..obs
    };
    let Outcome::Observed {
        checks,
        suggested_null,
    } = p.apply(Event::Observation(obs)).expect("observation")
    else {
        panic!("not an observation outcome");
    };
    assert_eq!(checks.len(), 5);
    assert!(!checks[4].ok);
    let k1z = seed_k1().z;
    let expected = -21_000 - (37.3 / k1z).round() as i32;
    let suggestion = suggested_null.expect("in range");
    assert_eq!(suggestion.dac, expected);
    assert_eq!(p.current_step().suggested_null, Some(suggestion));
}

#[test]
fn a_position_is_recorded_only_when_nulled_within_one_nt() {
    let (mut p, mut sim) = at_align_z();
    do_step(&mut p, &mut sim);
    let mut readings = [window(20.0), window(-30.0), window(1.5)];
    let s = failed_one(refused(
        &mut p,
        Event::RecordPosition {
            time: time(sim.now),
            dac: [0, 0, -21_800],
            readings: readings.clone(),
        },
    ));
    assert_eq!(s.precondition, Precondition::NullReading { axis: Axis::Z });
    assert_eq!(s.value, 1.5);
    readings[2] = window(-0.6);
    let s = failed_one(refused(
        &mut p,
        Event::RecordPosition {
            time: time(sim.now),
            dac: [0, -3, -21_800],
            readings: readings.clone(),
        },
    ));
    assert_eq!(s.precondition, Precondition::OtherDacZero { axis: Axis::Y });
    let err = refused(
        &mut p,
        Event::ReferenceF {
            samples: vec![Sample::new(time(0), 47_000.0)],
        },
    );
    assert!(matches!(
        err,
        ProcedureError::WrongStep {
            event: "reference_f",
            ..
        }
    ));
    p.apply(Event::RecordPosition {
        time: time(sim.now),
        dac: [0, 0, -21_800],
        readings,
    })
    .expect("nulled within ±1 nT");
}

#[test]
fn reference_field_needs_samples_around_both_positions_and_a_quiet_field() {
    let (mut p, mut sim) = fresh(1.0);
    drive_until(&mut p, &mut sim, |s| {
        s == StepId::Align {
            axis: Axis::Z,
            position: Position::Antiparallel,
        }
    });
    // Rotating the sensor takes a while: the two windows do not overlap.
    sim.advance(900);
    drive_until(&mut p, &mut sim, |s| {
        matches!(s, StepId::ReferenceField { .. })
    });
    let records = &p.k1_records().z.nulled;
    let t_par = records[0].as_ref().expect("parallel").time.timestamp() - sim::T0;
    let t_anti = records[1].as_ref().expect("antiparallel").time.timestamp() - sim::T0;
    assert!(
        t_anti - t_par > 300,
        "positions far enough apart for this test"
    );

    let only_parallel = sim.reference(t_par - 100, t_par + 100);
    let s = failed_one(refused(
        &mut p,
        Event::ReferenceF {
            samples: only_parallel,
        },
    ));
    assert_eq!(
        s.precondition,
        Precondition::ReferenceSamples {
            position: Position::Antiparallel
        }
    );
    assert_eq!((s.value, s.limit), (0.0, 2.0));

    let mut stormy = sim.reference(t_par - 200, t_anti + 200);
    stormy.push(Sample::new(time(t_anti + 10), 46_890.0 + 2100.0));
    let s = failed_one(refused(&mut p, Event::ReferenceF { samples: stormy }));
    assert_eq!(s.precondition, Precondition::FieldRange);
    assert!(s.value > 2000.0);
}

#[test]
fn written_coefficients_must_match_the_computed_ones() {
    let (mut p, mut sim) = fresh(1.001);
    drive_until(&mut p, &mut sim, |s| s == StepId::WriteK1);
    let r = p.results();
    let k1 = |axis: Axis| r.k1.get(axis).as_ref().expect("measured").clone();
    let mut values = PerAxis::from_fn(|axis| as_f32(k1(axis).k1));
    values.x = 2.12;
    let s = failed_one(refused(
        &mut p,
        Event::K1Written {
            time: time(sim.now),
            k1: values,
        },
    ));
    assert_eq!(
        s.precondition,
        Precondition::CoefficientMatches {
            axis: Axis::X,
            coefficient: Coefficient::K1
        }
    );
    // The report's value is accepted too: the operator chooses.
    values.x = k1(Axis::X).k1_report;
    p.apply(Event::K1Written {
        time: time(sim.now),
        k1: values,
    })
    .expect("report value accepted");
    assert_eq!(p.k1_in_force().x, k1(Axis::X).k1_report);

    sim.k1_stored = values;
    drive_until(&mut p, &mut sim, |s| matches!(s, StepId::WriteK2 { .. }));
    let round = &p.k2_rounds()[0];
    let mut k2 = PerAxis::from_fn(|axis| {
        as_f32(
            round
                .measurements
                .get(axis)
                .as_ref()
                .expect("measured")
                .k2_new,
        )
    });
    k2.z = seed_k2().z;
    let s = failed_one(refused(
        &mut p,
        Event::K2Written {
            time: time(sim.now),
            k2,
        },
    ));
    assert_eq!(
        s.precondition,
        Precondition::CoefficientMatches {
            axis: Axis::Z,
            coefficient: Coefficient::K2
        }
    );
}

/// A procedure at the first K2 baseline.
fn at_k2_baseline(config: impl FnOnce(&mut ProcedureConfig)) -> (Procedure, Sim) {
    let sim = Sim::new(Truth::new(1.001));
    let mut c = sim.config();
    config(&mut c);
    let mut p = Procedure::new(c).expect("valid config");
    let mut sim = sim;
    drive_until(&mut p, &mut sim, |s| matches!(s, StepId::K2Baseline { .. }));
    (p, sim)
}

#[test]
fn part2_baseline_checks_readings_codes_and_range() {
    let (mut p, sim) = at_k2_baseline(|_| {});
    let dac = sim.dac;
    let s = failed_one(refused(
        &mut p,
        Event::K2Baseline {
            time: time(sim.now),
            dac,
            readings: [window(0.5), window(150.0), window(-0.3)],
        },
    ));
    assert_eq!(s.precondition, Precondition::Part2Reading { axis: Axis::Y });
    assert_eq!((s.value, s.limit), (150.0, 100.0));

    let s = failed_one(refused(
        &mut p,
        Event::K2Baseline {
            time: time(sim.now),
            dac: [dac[0], dac[1], 31_500],
            readings: [window(0.5), window(1.0), window(-0.3)],
        },
    ));
    assert_eq!(
        s.precondition,
        Precondition::StepCode {
            axis: Axis::Z,
            direction: StepDirection::Plus
        }
    );
    assert_eq!((s.value, s.limit), (33_200.0, 32_767.0));

    // With a looser reading limit, 500 nT at DAC0 passes but DAC+ would read ≈ 4100 nT.
    let (mut p, sim) = at_k2_baseline(|c| c.tolerances.part2_reading_max_nt = 1000.0);
    let s = failed_one(refused(
        &mut p,
        Event::K2Baseline {
            time: time(sim.now),
            dac: sim.dac,
            readings: [window(500.0), window(1.0), window(-0.3)],
        },
    ));
    assert_eq!(
        s.precondition,
        Precondition::StepReading {
            axis: Axis::X,
            direction: StepDirection::Plus
        }
    );
    let expected = 500.0 + p.k1_in_force().x * 1700.0;
    assert!((s.value - expected).abs() < 1e-9);
}

#[test]
fn part2_measurement_checks_codes_axis_and_range() {
    let (mut p, mut sim) = at_k2_baseline(|_| {});
    do_step(&mut p, &mut sim);
    let plan = p.current_step().k2_plan.expect("plan");
    let event = |axis: Axis, dac_plus: i32, b_plus: WindowStats| Event::K2IterationMeasured {
        axis,
        time: time(0),
        dac_plus,
        dac_minus: plan.dac_minus,
        b_plus,
        b_minus: window(-3600.0),
        drift: None,
    };
    let s = failed_one(refused(
        &mut p,
        event(Axis::X, plan.dac_plus + 1, window(3600.0)),
    ));
    assert_eq!(
        s.precondition,
        Precondition::StepMatchesPlan {
            axis: Axis::X,
            direction: StepDirection::Plus
        }
    );
    assert_eq!(s.value, 1.0);
    let saturated = WindowStats {
        max_nt: 4000.5,
        ..window(3600.0)
    };
    let s = failed_one(refused(&mut p, event(Axis::X, plan.dac_plus, saturated)));
    assert_eq!(
        s.precondition,
        Precondition::InMeasuringRange { axis: Axis::X }
    );
    let err = refused(&mut p, event(Axis::Y, plan.dac_plus, window(3600.0)));
    assert!(matches!(err, ProcedureError::WrongTarget { .. }));
    // Live: another axis' DAC moved away from DAC0.
    let mut dac = sim.dac;
    dac[1] += 2;
    let checks = p.check(&Observation {
        time: time(sim.now),
        dac,
        reading_nt: [0.0; 3],
    });
    let moved: Vec<_> = checks.iter().filter(|s| !s.ok).collect();
    assert_eq!(moved.len(), 1);
    assert_eq!(
        moved[0].precondition,
        Precondition::DacAtBaseline { axis: Axis::Y }
    );
    assert_eq!(moved[0].value, 2.0);
}

/// A run at its first K2 baseline whose field drifts linearly in part 2, each K to be
/// measured as DAC0 → DAC+ → DAC0 → DAC− → DAC0 with the DAC0 windows sent.
fn drifting_run() -> (Procedure, Sim) {
    let mut truth = Truth::new(1.001);
    truth.meridian_drift_nt_per_s = [-0.002, 0.0, 0.3 / 320.0];
    let mut sim = Sim::new(truth);
    sim.k2_drift_windows = true;
    let mut p = Procedure::new(sim.config()).expect("valid config");
    drive_until(&mut p, &mut sim, |s| matches!(s, StepId::K2Baseline { .. }));
    // From here only the linear drift moves the field, so the recorded K can be compared
    // with the truth; a longer settling makes the step transients negligible (e^−20).
    sim.truth.f_amplitude_nt = 0.0;
    sim.settling_s = 20;
    (p, sim)
}

fn ppm(got: f64, want: f64) -> f64 {
    (got - want) / want * 1e6
}

#[test]
fn drift_windows_give_the_recorded_k_drift_corrected() {
    use crate::math::drift::window_midpoint;
    let (mut p, mut sim) = drifting_run();
    drive_until(&mut p, &mut sim, |s| matches!(s, StepId::WriteK2 { .. }));
    let round = &p.k2_rounds()[0];
    for axis in [Axis::X, Axis::Z] {
        let it = round.measurements.get(axis).as_ref().expect("measured");
        assert!(it.drift.is_some(), "{axis}: drift windows recorded");
        let scale = it.k2_old / sim.truth.k2.get(axis);
        let k1_true = *sim.truth.k1.get(axis);
        let steps = f64::from(it.dac_plus - it.dac_minus);
        // K = (K1_stored/K1_true)·(K2_true/K2_stored).
        let truth_k = it.k1_nt_per_code / k1_true / scale;
        // The plain K takes the field change from B+ to B− for part of the step:
        // B+ − B− = (K1_true·(DAC+ − DAC−) − drift)·K2_stored/K2_true.
        let elapsed = (window_midpoint(&it.b_minus) - window_midpoint(&it.b_plus)).as_seconds_f64();
        let drift_nt = sim.truth.meridian_drift_nt_per_s[axis.index()] * elapsed;
        let expected_plain = it.k1_nt_per_code * steps / ((k1_true * steps - drift_nt) * scale);
        assert!(
            ppm(it.k_plain, truth_k).abs() > 10.0,
            "{axis}: plain {}",
            it.k_plain
        );
        assert!(
            ppm(it.k_plain, expected_plain).abs() < 1.0,
            "{axis}: plain {}",
            it.k_plain
        );
        assert!(
            ppm(it.k, truth_k).abs() < 1.0,
            "{axis}: K {} vs {truth_k}",
            it.k
        );
        // The corrected K is what gets written.
        assert_eq!(it.k2_new, it.k2_old * it.k);
        assert_eq!(p.results().k2.get(axis).final_k, Some(it.k));
    }
    // The record with drift windows resumes from JSON exactly.
    let json = serde_json::to_string(&p).expect("serialise");
    let resumed: Procedure = serde_json::from_str(&json).expect("deserialise");
    assert_eq!(resumed, p);
}

#[test]
fn drift_windows_are_checked_against_the_measuring_range_and_their_order() {
    let (mut p, mut sim) = at_k2_baseline(|_| {});
    do_step(&mut p, &mut sim);
    let plan = p.current_step().k2_plan.expect("plan");
    let event = |between: WindowStats| Event::K2IterationMeasured {
        axis: Axis::X,
        time: time(0),
        dac_plus: plan.dac_plus,
        dac_minus: plan.dac_minus,
        b_plus: window(3600.0),
        b_minus: window(-3600.0),
        drift: Some(K2DriftWindows {
            before: window(1.0),
            between,
            after: window(1.0),
        }),
    };
    let saturated = WindowStats {
        min_nt: -4000.5,
        ..window(1.0)
    };
    let s = failed_one(refused(&mut p, event(saturated)));
    assert_eq!(
        s.precondition,
        Precondition::InMeasuringRange { axis: Axis::X }
    );
    // All five windows over the same minute: not a DAC0 → DAC+ → DAC0 → DAC− → DAC0 run.
    let err = refused(&mut p, event(window(1.0)));
    assert!(
        matches!(
            err,
            ProcedureError::Math {
                source: MathError::WindowsOutOfOrder {
                    earlier: "DAC0 window before",
                    later: "B+ window",
                    ..
                },
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn a_k_measurement_event_without_drift_windows_reads_from_json() {
    let w = serde_json::to_value(window(3600.0)).expect("window");
    let json = serde_json::json!({
        "event": "k2_iteration_measured", "axis": "x", "time": "2015-03-11T10:00:00Z",
        "dac_plus": 1700, "dac_minus": -1700, "b_plus": w, "b_minus": w
    });
    let event: Event = serde_json::from_value(json).expect("an event stored before drift");
    assert!(matches!(
        event,
        Event::K2IterationMeasured { drift: None, .. }
    ));
}

#[test]
fn iteration_limit_stops_part2() {
    let (mut p, mut sim) = at_k2_baseline(|c| c.tolerances.k2_max_iterations = 1);
    drive_until(&mut p, &mut sim, |s| {
        s == StepId::K2Baseline { iteration: 2 }
    });
    assert_eq!(p.current_step_id(), StepId::K2Baseline { iteration: 2 });
    assert!(p.current_step().instruction.contains("iteration limit"));
    let (t, readings) = sim.read_windows();
    let err = refused(
        &mut p,
        Event::K2Baseline {
            time: t,
            dac: sim.dac,
            readings,
        },
    );
    assert_eq!(
        err,
        ProcedureError::K2IterationLimit {
            axis: Axis::X,
            iterations: 1
        }
    );
}

#[test]
fn remeasuring_a_position_discards_its_dependants_only() {
    let (mut p, mut sim) = fresh(1.001);
    drive_until(&mut p, &mut sim, |s| s == StepId::WriteK1);
    let antiparallel_before = p.k1_records().z.nulled[1].clone();
    let x_before = p.k1_records().x.clone();
    let outcome = p
        .apply(Event::Remeasure {
            step: StepId::Null {
                axis: Axis::Z,
                position: Position::Parallel,
            },
        })
        .expect("recorded step");
    assert_eq!(
        outcome,
        Outcome::Rewound {
            remeasure: StepId::Null {
                axis: Axis::Z,
                position: Position::Parallel
            },
            discarded: vec![
                StepId::Align {
                    axis: Axis::Z,
                    position: Position::Parallel
                },
                StepId::Null {
                    axis: Axis::Z,
                    position: Position::Parallel
                },
                StepId::ReferenceField { axis: Axis::Z },
            ],
            next: StepId::Align {
                axis: Axis::Z,
                position: Position::Parallel
            },
        }
    );
    assert_eq!(p.k1_records().z.nulled[1], antiparallel_before);
    assert_eq!(p.k1_records().x, x_before);
    // Redo the parallel position: then the reference of Z, then on to writing K1.
    do_step(&mut p, &mut sim);
    do_step(&mut p, &mut sim);
    assert_eq!(
        p.current_step_id(),
        StepId::ReferenceField { axis: Axis::Z }
    );
    drive_until(&mut p, &mut sim, |_| false);
    let r = p.results();
    assert!(rel(r.k1.z.as_ref().expect("K1z").k1, sim.truth.k1.z) < 2e-6);
    assert_eq!(p.remeasures().len(), 1);
}

#[test]
fn remeasuring_k1_or_a_k2_round_discards_what_depends_on_it() {
    let (mut p, mut sim) = fresh(1.001);
    drive_until(&mut p, &mut sim, |s| {
        s == StepId::K2Measure {
            axis: Axis::Y,
            iteration: 2,
        }
    });
    let k1_written = p.k1_in_force();
    let writes = p.coefficient_writes().len();
    let Outcome::Rewound {
        discarded, next, ..
    } = p
        .apply(Event::Remeasure {
            step: StepId::K2Measure {
                axis: Axis::X,
                iteration: 1,
            },
        })
        .expect("recorded")
    else {
        panic!("not a rewind");
    };
    assert_eq!(
        discarded,
        vec![
            StepId::K2Baseline { iteration: 2 },
            StepId::K2Measure {
                axis: Axis::X,
                iteration: 2
            },
            StepId::K2Measure {
                axis: Axis::X,
                iteration: 1
            },
            StepId::WriteK2 { iteration: 1 },
        ]
    );
    assert_eq!(
        next,
        StepId::K2Measure {
            axis: Axis::X,
            iteration: 1
        }
    );
    let Outcome::Rewound {
        discarded, next, ..
    } = p
        .apply(Event::Remeasure {
            step: StepId::WriteK1,
        })
        .expect("recorded")
    else {
        panic!("not a rewind");
    };
    assert_eq!(next, StepId::WriteK1);
    assert_eq!(
        discarded,
        vec![
            StepId::WriteK1,
            StepId::K2Orient,
            StepId::K2Baseline { iteration: 1 },
            StepId::K2Measure {
                axis: Axis::Y,
                iteration: 1
            },
            StepId::K2Measure {
                axis: Axis::Z,
                iteration: 1
            },
        ]
    );
    // The instrument keeps what was written: the log and the coefficients in force stay.
    assert_eq!(p.coefficient_writes().len(), writes);
    assert_eq!(p.k1_in_force(), k1_written);
    assert_ne!(p.k2_in_force(), seed_k2());

    for step in [
        StepId::WriteK1,
        StepId::K2Baseline { iteration: 0 },
        StepId::K2Measure {
            axis: Axis::X,
            iteration: 7,
        },
        StepId::Comparison,
        StepId::Done,
    ] {
        assert_eq!(
            refused(&mut p, Event::Remeasure { step }),
            ProcedureError::NotRecorded { step }
        );
    }
}

#[test]
fn abort_stops_everything() {
    let (mut p, mut sim) = at_align_z();
    do_step(&mut p, &mut sim);
    assert_eq!(
        p.apply(Event::Abort {
            time: time(sim.now),
            reason: "thunderstorm".to_string()
        }),
        Ok(Outcome::Aborted)
    );
    assert_eq!(p.current_step_id(), StepId::Aborted);
    assert_eq!(p.current_step().part, Part::End);
    let err = refused(
        &mut p,
        Event::Remeasure {
            step: StepId::FieldStability,
        },
    );
    assert_eq!(
        err,
        ProcedureError::Aborted {
            reason: "thunderstorm".to_string()
        }
    );
    assert!(p.results().aborted.is_some());
}

#[test]
fn comparison_is_recorded_or_skipped() {
    let (mut p, mut sim) = fresh(1.0003);
    drive_until(&mut p, &mut sim, |s| s == StepId::Comparison);
    let err = refused(
        &mut p,
        Event::ComparisonRecorded {
            start: time(86_400),
            end: time(0),
            note: String::new(),
            before: None,
            after: None,
        },
    );
    assert!(matches!(err, ProcedureError::Math { .. }));
    let report = |scale: f64| {
        let reference: Vec<f64> = (0..1440)
            .map(|m| 22_000.0 + (m as f64 / 200.0).sin())
            .collect();
        let candidate: Vec<f64> = reference.iter().map(|x| scale * x).collect();
        crate::comparison::ComparisonReport {
            reference_station: Some("AQU".into()),
            candidate_station: Some("AQU".into()),
            start: Some(time(0)),
            end: Some(time(86_340)),
            skipped: vec![],
            cadence_note: None,
            elements: vec![crate::comparison::ElementComparison {
                reference_element: "X".into(),
                candidate_element: "X".into(),
                stats: crate::comparison::compare_pairs("X", &reference, &candidate)
                    .expect("stats"),
            }],
        }
    };
    p.apply(Event::ComparisonRecorded {
        start: time(0),
        end: time(86_400),
        note: "DMI FGE at L'Aquila".to_string(),
        before: Some(Box::new(report(1.0021))),
        after: Some(Box::new(report(1.000_02))),
    })
    .expect("comparison");
    assert_eq!(p.current_step_id(), StepId::Done);
    // The statistics are kept with the record and survive a resume.
    let resumed: Procedure =
        serde_json::from_str(&serde_json::to_string(&p).expect("save")).expect("resume");
    match &resumed.results().comparison {
        Some(record::ComparisonRecord::Recorded {
            before: Some(before),
            after: Some(after),
            ..
        }) => {
            assert!((before.elements[0].stats.scale_error_ppm() - 2100.0).abs() < 1e-6);
            assert!((after.elements[0].stats.scale_error_ppm() - 20.0).abs() < 1e-6);
        }
        other => panic!("comparison record {other:?}"),
    }
    // A record saved before the statistics existed still reads.
    let old: record::ComparisonRecord = serde_json::from_str(
        r#"{"kind":"recorded","start":"2015-03-25T00:00:00Z","end":"2015-03-26T00:00:00Z","note":""}"#,
    )
    .expect("old record");
    assert!(matches!(
        old,
        record::ComparisonRecord::Recorded {
            before: None,
            after: None,
            ..
        }
    ));
    assert!(matches!(
        refused(&mut p, Event::SkipComparison),
        ProcedureError::WrongStep { .. }
    ));

    // Skipped early, part 3 is left out of the plan.
    let (mut p, mut sim) = fresh(1.0003);
    p.apply(Event::SkipComparison).expect("skip early");
    drive_until(&mut p, &mut sim, |_| false);
    assert_eq!(p.current_step_id(), StepId::Done);
    assert_eq!(
        p.results().comparison,
        Some(record::ComparisonRecord::Skipped)
    );
}

#[test]
fn configuration_is_validated_and_orders_are_honoured() {
    let mut c = ProcedureConfig::new(seed_k1(), seed_k2());
    c.k1_axis_order = vec![Axis::X, Axis::X];
    assert!(matches!(
        Procedure::new(c.clone()),
        Err(ProcedureError::InvalidConfig(m)) if m.contains("k1_axis_order lists X twice")
    ));
    c.k1_axis_order = vec![Axis::X];
    c.k2_stored.y = 0.0;
    assert!(matches!(
        Procedure::new(c.clone()),
        Err(ProcedureError::InvalidConfig(m)) if m.contains("k2_stored.y")
    ));
    c.k2_stored = seed_k2();
    c.check_field_before_start = false;
    let p = Procedure::new(c).expect("valid");
    assert_eq!(
        p.current_step_id(),
        StepId::Align {
            axis: Axis::X,
            position: Position::Parallel
        }
    );
}

#[test]
fn only_x_calibrated_keeps_the_stored_k1_of_the_others() {
    let mut sim = Sim::new(Truth::new(1.0003));
    let mut c = sim.config();
    c.k1_axis_order = vec![Axis::X];
    let mut p = Procedure::new(c).expect("valid");
    drive_until(&mut p, &mut sim, |s| s == StepId::WriteK1);
    let x = p.results().k1.x.expect("measured").k1;
    let mut values = seed_k1();
    values.x = x;
    values.y = 2.2;
    let s = failed_one(refused(
        &mut p,
        Event::K1Written {
            time: time(sim.now),
            k1: values,
        },
    ));
    assert_eq!(
        s.precondition,
        Precondition::CoefficientMatches {
            axis: Axis::Y,
            coefficient: Coefficient::K1
        }
    );
    values.y = seed_k1().y;
    p.apply(Event::K1Written {
        time: time(sim.now),
        k1: values,
    })
    .expect("stored values kept");
}

#[test]
fn non_finite_observation_is_refused() {
    let (mut p, _) = at_align_z();
    let err = refused(
        &mut p,
        Event::Observation(Observation {
            time: time(0),
            dac: [0; 3],
            reading_nt: [0.0, f64::NAN, 0.0],
        }),
    );
    assert!(matches!(err, ProcedureError::Math { .. }));
}

#[test]
fn events_read_from_hand_written_json() {
    let event: Event = serde_json::from_str(
        r#"{"event":"remeasure","step":{"step":"null","axis":"z","position":"parallel"}}"#,
    )
    .expect("valid JSON event");
    assert_eq!(
        event,
        Event::Remeasure {
            step: StepId::Null {
                axis: Axis::Z,
                position: Position::Parallel
            }
        }
    );
    let event: Event = serde_json::from_str(
        r#"{"event":"observation","time":"2015-03-11T10:00:00Z","dac":[0,0,-21800],"reading_nt":[1.5,-2.0,0.3]}"#,
    )
    .expect("valid JSON observation");
    assert!(matches!(event, Event::Observation(o) if o.dac == [0, 0, -21_800]));
    let config: ProcedureConfig = serde_json::from_str(
        r#"{"k1_stored":{"x":2.1,"y":2.2,"z":-2.1},"k2_stored":{"x":-9e-5,"y":-9e-5,"z":9e-5}}"#,
    )
    .expect("a minimal config");
    assert_eq!(config.k1_axis_order, vec![Axis::Z, Axis::X, Axis::Y]);
    assert_eq!(config.tolerances.k2_step_codes, 1700);
}
