//! The scalar calibration after part 2: its steps in order, what each position checks, the fit
//! when the last is in, skipping, re-measuring and resuming from JSON.

use super::sim::{Mounting, Sim, Truth, do_step, drive_until, time};
use super::{failed_one, refused};
use crate::Axis;
use crate::coefficients::Coefficients;
use crate::math::window::{Sample, WindowStats};
use crate::procedure::{
    Event, Outcome, Precondition, Procedure, ProcedureError, StepId, VectorConfig,
};

fn with_vector(orientations: usize) -> (Procedure, Sim) {
    let sim = Sim::new(Truth::new(1.001));
    let mut config = sim.config();
    config.vector = Some(VectorConfig {
        orientations,
        coefficients: Some(Coefficients::seed_example()),
    });
    let p = Procedure::new(config).expect("valid config");
    (p, sim)
}

fn is_vector(step: StepId) -> bool {
    matches!(step, StepId::VectorPosition { .. })
}

/// A recording of the current position made by the simulated operator, not applied.
fn position_event(p: &Procedure, sim: &mut Sim) -> Event {
    let mut probe = p.clone();
    let mut copy = sim.clone();
    do_step(&mut probe, &mut copy);
    let entry = probe
        .vector_records()
        .positions
        .last()
        .expect("recorded")
        .clone();
    *sim = copy;
    let StepId::VectorPosition { number } = p.current_step_id() else {
        panic!("not at a position");
    };
    let readings = entry.readings.clone();
    Event::VectorPositionRecorded {
        number,
        time: entry.time,
        interval: entry.interval,
        dac: entry.dac,
        readings,
        reference: sim.reference(
            (entry.interval[0] - time(0)).num_seconds(),
            (entry.interval[1] - time(0)).num_seconds(),
        ),
    }
}

#[test]
fn after_part_2_each_position_is_recorded_in_turn_and_the_last_one_fits_the_truth() {
    let (mut p, mut sim) = with_vector(24);
    let mut completed = Vec::new();
    while p.current_step_id() != StepId::Done {
        if let Outcome::Advanced {
            completed: step, ..
        } = do_step(&mut p, &mut sim)
        {
            completed.push(step);
        }
        assert!(completed.len() < 200, "runaway procedure");
    }
    // The positions come after part 2 (its last step: the measurement within tolerance) and
    // before part 3, in their order.
    let first = completed.iter().position(|s| is_vector(*s)).expect("any");
    assert!(matches!(completed[first - 1], StepId::K2Measure { .. }));
    assert!(completed[..first].iter().all(|s| !is_vector(*s)));
    let numbers: Vec<u32> = completed
        .iter()
        .filter_map(|s| match s {
            StepId::VectorPosition { number } => Some(*number),
            _ => None,
        })
        .collect();
    assert_eq!(numbers, (1..=24).collect::<Vec<_>>());
    assert_eq!(completed[first + 24], StepId::Comparison);

    let results = p.results().vector.expect("planned");
    assert_eq!(results.orientations, 24);
    assert_eq!(results.positions.len(), 24);
    assert!(!results.written);
    let inclination = results.inclination_deg.expect("from part 2");
    assert!((inclination - sim.truth.inclination_deg()).abs() < 0.5);
    for position in &results.positions {
        // Level positions set exactly: the direction is the named one's within the part-2
        // estimate of the inclination.
        let error = position.direction_error_deg.expect("checked");
        assert!(error < 0.5, "position {}: {error}°", position.number);
        assert!(position.residual_nt.is_some());
    }
    let record = results.fit.expect("fitted");
    assert_eq!(record.numbers.len(), 24);
    let fit = record.fit.expect("a fit");
    assert_eq!(fit.n, 24);
    assert!(fit.condition_number < 3.0, "{}", fit.condition_number);
    assert!(fit.uncorrected_rms_nt > 1.0, "{}", fit.uncorrected_rms_nt);
    assert!(fit.rms_residual_nt < 0.05, "{}", fit.rms_residual_nt);
    assert_eq!(fit.common_f_uncertainty_nt, 0.2);
    // The truth as the nine parameters see it: s = K1stored/K1true, O' = s·O, the angles.
    let k1 = p.k1_in_force();
    let k = fit.coverage_factor_95;
    let errors = fit.std_errors();
    for axis in Axis::ALL {
        let a = axis.index();
        let s = k1.get(axis) / sim.truth.k1.get(axis);
        let checks = [
            ("scale", fit.scale[a], s, errors[a]),
            (
                "offset",
                fit.offset_nt[a],
                s * sim.truth.sensor.offset_nt[a],
                errors[3 + a],
            ),
            (
                "angle",
                fit.non_orthogonality_arcmin[a],
                sim.truth.sensor.non_orthogonality_arcmin[a],
                errors[6 + a],
            ),
        ];
        for (what, found, truth, sigma) in checks {
            assert!(
                (found - truth).abs() <= k * sigma,
                "{what} {axis}: {found} vs {truth} (±{k}·{sigma})"
            );
        }
    }
    // The .def fields it would change, with the seed set's current values.
    assert_eq!(record.def_fields.len(), 9);
    assert_eq!(record.def_fields[0].current, Some(0.0));
    assert!(
        record
            .def_fields
            .iter()
            .filter(|f| !f.meaning_confirmed)
            .count()
            == 6
    );
    // Nothing was written for it: K1 and K2 were written once each.
    assert_eq!(p.coefficient_writes().len(), 2);
}

#[test]
fn without_the_opt_in_there_is_no_scalar_calibration() {
    let (mut p, mut sim) = super::fresh(1.0003);
    drive_until(&mut p, &mut sim, |s| s == StepId::Comparison);
    assert!(p.results().vector.is_none());
    let json = serde_json::to_value(&p).expect("serialise");
    assert!(json.get("vector").is_none(), "no empty record stored");
    assert!(json["config"].get("vector").is_none());
}

#[test]
fn a_position_is_checked_on_its_own_window() {
    let (mut p, mut sim) = with_vector(12);
    drive_until(&mut p, &mut sim, is_vector);
    let step = p.current_step();
    assert_eq!(step.id, StepId::VectorPosition { number: 1 });
    let position = step.vector_position.clone().expect("the position to set");
    assert_eq!(position.description(), "Z down, X towards magnetic north");
    let listed: Vec<Precondition> = step.preconditions.iter().map(|c| c.precondition).collect();
    assert!(listed.contains(&Precondition::VectorDirection));
    assert!(listed.contains(&Precondition::VectorNull { axis: Axis::Y }));
    // Live checks say nothing about the position: the record nulls the axes itself.
    let observation = sim.observe();
    assert!(p.check(&observation).is_empty());

    let good = position_event(&p, &mut sim);
    let Event::VectorPositionRecorded {
        time,
        interval,
        dac,
        readings,
        reference,
        ..
    } = good.clone()
    else {
        unreachable!()
    };

    // Another position's number.
    let wrong = Event::VectorPositionRecorded {
        number: 2,
        time,
        interval,
        dac,
        readings: readings.clone(),
        reference: reference.clone(),
    };
    assert!(matches!(
        refused(&mut p, wrong),
        ProcedureError::WrongTarget { .. }
    ));

    // An axis not nulled: Y reads 3 nT.
    let mut off = readings.clone();
    off[1] = WindowStats {
        mean_nt: 3.0,
        ..off[1].clone()
    };
    let not_nulled = Event::VectorPositionRecorded {
        number: 1,
        time,
        interval,
        dac,
        readings: off,
        reference: reference.clone(),
    };
    let status = failed_one(refused(&mut p, not_nulled));
    assert_eq!(
        status.precondition,
        Precondition::VectorNull { axis: Axis::Y }
    );
    assert_eq!((status.value, status.limit), (3.0, 2.0));

    // One reference sample in the window.
    let sparse = Event::VectorPositionRecorded {
        number: 1,
        time,
        interval,
        dac,
        readings: readings.clone(),
        reference: vec![Sample::new(interval[0], reference[0].value_nt)],
    };
    let status = failed_one(refused(&mut p, sparse));
    assert_eq!(status.precondition, Precondition::VectorReferenceSamples);

    // DAC codes outside int16 are not the instrument's.
    let huge = Event::VectorPositionRecorded {
        number: 1,
        time,
        interval,
        dac: [40_000, dac[1], dac[2]],
        readings: readings.clone(),
        reference: reference.clone(),
    };
    assert!(matches!(refused(&mut p, huge), ProcedureError::Math { .. }));

    // The operator set Z up instead of Z down: the field points elsewhere.
    let mut turned = sim.clone();
    let wrong_position = p
        .config()
        .vector
        .as_ref()
        .expect("planned")
        .positions()
        .into_iter()
        .find(|q| q.down.negative && q.down.axis == Axis::Z)
        .expect("Z up");
    turned.mounting = Mounting::Level(wrong_position.field_direction(sim.truth.inclination_deg()));
    turned.auto_compensate();
    turned.advance(turned.settling_s + 1);
    let start = turned.now;
    let (t, w) = turned.read_windows();
    let mis_set = Event::VectorPositionRecorded {
        number: 1,
        time: t,
        interval: [w[0].first, w[0].last],
        dac: turned.dac,
        readings: w,
        reference: turned.reference(start, turned.now),
    };
    let status = failed_one(refused(&mut p, mis_set));
    assert_eq!(status.precondition, Precondition::VectorDirection);
    assert!(status.value > 60.0, "{}", status.value);

    p.apply(good).expect("the right position");
    assert_eq!(p.current_step_id(), StepId::VectorPosition { number: 2 });
    // No fit before the set is complete.
    assert!(p.results().vector.expect("planned").fit.is_none());
}

#[test]
fn skipping_fits_what_was_recorded_or_says_why_not() {
    let (mut p, mut sim) = with_vector(12);
    drive_until(&mut p, &mut sim, |s| {
        s == StepId::VectorPosition { number: 6 }
    });
    p.apply(Event::SkipVector).expect("skip");
    assert_eq!(p.current_step_id(), StepId::Comparison);
    let results = p.results().vector.expect("planned");
    assert!(results.skipped);
    let record = results.fit.expect("a fit record");
    assert!(record.fit.is_none());
    let why = record.refused.expect("refused");
    assert!(why.contains("at least 12"), "{why}");
    // Skip belongs to the scalar calibration's steps only.
    assert!(matches!(
        refused(&mut p, Event::SkipVector),
        ProcedureError::WrongStep { .. }
    ));

    let (mut p, mut sim) = with_vector(24);
    drive_until(&mut p, &mut sim, |s| {
        s == StepId::VectorPosition { number: 15 }
    });
    p.apply(Event::SkipVector).expect("skip");
    let fit = p.results().vector.expect("planned").fit.expect("record");
    assert_eq!(fit.numbers, (1..=14).collect::<Vec<_>>());
    assert_eq!(fit.fit.expect("14 positions fit").n, 14);
}

#[test]
fn measuring_a_position_again_drops_the_fit_and_part_2_drops_the_positions() {
    let (mut p, mut sim) = with_vector(12);
    drive_until(&mut p, &mut sim, |s| s == StepId::Comparison);
    assert!(p.results().vector.expect("planned").fit.is_some());
    let outcome = p
        .apply(Event::Remeasure {
            step: StepId::VectorPosition { number: 3 },
        })
        .expect("remeasure");
    assert_eq!(
        outcome,
        Outcome::Rewound {
            remeasure: StepId::VectorPosition { number: 3 },
            discarded: vec![StepId::VectorPosition { number: 3 }],
            next: StepId::VectorPosition { number: 3 },
        }
    );
    assert!(p.results().vector.expect("planned").fit.is_none());
    do_step(&mut p, &mut sim);
    assert_eq!(p.current_step_id(), StepId::Comparison);
    assert_eq!(
        p.results()
            .vector
            .expect("planned")
            .fit
            .expect("again")
            .numbers,
        (1..=12).collect::<Vec<_>>()
    );
    // A position never recorded cannot be measured again.
    assert!(matches!(
        refused(
            &mut p,
            Event::Remeasure {
                step: StepId::VectorPosition { number: 13 }
            }
        ),
        ProcedureError::NotRecorded { .. }
    ));

    // Part 2 measured again: the positions were taken with its coefficients and go too.
    let last_write = p
        .k2_rounds()
        .iter()
        .rev()
        .find(|r| r.written.is_some())
        .map(|r| r.iteration)
        .expect("a K2 write");
    let Outcome::Rewound { discarded, .. } = p
        .apply(Event::Remeasure {
            step: StepId::WriteK2 {
                iteration: last_write,
            },
        })
        .expect("remeasure")
    else {
        panic!("not rewound");
    };
    let dropped = discarded.iter().filter(|s| is_vector(**s)).count();
    assert_eq!(dropped, 12, "{discarded:?}");
    assert!(p.vector_records().is_empty());
}

#[test]
fn the_scalar_calibration_resumes_from_json_mid_way() {
    let (mut p, mut sim) = with_vector(12);
    drive_until(&mut p, &mut sim, |s| {
        s == StepId::VectorPosition { number: 5 }
    });
    let json = serde_json::to_string(&p).expect("serialise");
    let mut resumed: Procedure = serde_json::from_str(&json).expect("deserialise");
    assert_eq!(resumed, p);
    assert_eq!(
        resumed.current_step_id(),
        StepId::VectorPosition { number: 5 }
    );
    let mut twin = sim.clone();
    drive_until(&mut p, &mut sim, |s| s == StepId::Comparison);
    drive_until(&mut resumed, &mut twin, |s| s == StepId::Comparison);
    assert_eq!(resumed.results(), p.results());
}

#[test]
fn only_12_24_or_48_orientations_are_planned() {
    let sim = Sim::new(Truth::new(1.0));
    for orientations in [0, 6, 18, 96] {
        let mut config = sim.config();
        config.vector = Some(VectorConfig::new(orientations));
        let error = Procedure::new(config).expect_err("refused").to_string();
        assert!(
            error.contains("vector.orientations must be one of [12, 24, 48]"),
            "{error}"
        );
    }
    for orientations in [12, 24, 48] {
        let mut config = sim.config();
        config.vector = Some(VectorConfig::new(orientations));
        let p = Procedure::new(config).expect("valid");
        assert_eq!(
            p.config().vector.as_ref().expect("set").positions().len(),
            orientations
        );
    }
}
