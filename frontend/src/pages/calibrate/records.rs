//! What the session's history says beyond the results: the nulled positions of part 1 (their
//! DAC codes, readings and UT times, which the K1 results do not repeat) and the steps
//! completed so far (what can be re-measured). A re-measurement discards records, so both
//! follow the rewinds too.

use chrono::{DateTime, Utc};
use taratura_shared::Axis;
use taratura_shared::api::CalibrationView;
use taratura_shared::procedure::{Event, Outcome, Position, StepId};

/// A nulled part-1 position as recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct NulledPosition {
    pub axis: Axis,
    pub position: Position,
    /// UT time of the measurement.
    pub time: DateTime<Utc>,
    /// DAC codes, instrument order.
    pub dac: [i32; 3],
    /// Mean readings of the windows, instrument order (nT).
    pub reading_nt: [f64; 3],
}

/// The nulled positions still in force, in the order recorded.
pub fn nulled_positions(view: &CalibrationView) -> Vec<NulledPosition> {
    let mut kept: Vec<NulledPosition> = Vec::new();
    for entry in &view.events {
        match (&entry.event, &entry.outcome) {
            (
                Some(Event::RecordPosition {
                    time,
                    dac,
                    readings,
                }),
                Some(Outcome::Advanced {
                    completed: StepId::Null { axis, position },
                    ..
                }),
            ) => {
                kept.retain(|p| !(p.axis == *axis && p.position == *position));
                kept.push(NulledPosition {
                    axis: *axis,
                    position: *position,
                    time: *time,
                    dac: *dac,
                    reading_nt: [
                        readings[0].mean_nt,
                        readings[1].mean_nt,
                        readings[2].mean_nt,
                    ],
                });
            }
            (
                _,
                Some(Outcome::Rewound {
                    remeasure,
                    discarded,
                    ..
                }),
            ) => kept.retain(|p| {
                let id = StepId::Null {
                    axis: p.axis,
                    position: p.position,
                };
                id != *remeasure && !discarded.contains(&id)
            }),
            _ => {}
        }
    }
    kept
}

/// The position of `axis` in `position`, if recorded.
pub fn nulled(view: &CalibrationView, axis: Axis, position: Position) -> Option<NulledPosition> {
    nulled_positions(view)
        .into_iter()
        .find(|p| p.axis == axis && p.position == position)
}

/// Completed steps that can be measured again, in the order completed.
pub fn completed_steps(view: &CalibrationView) -> Vec<StepId> {
    let mut done: Vec<StepId> = Vec::new();
    for entry in &view.events {
        match &entry.outcome {
            Some(Outcome::Advanced { completed, .. }) => {
                done.retain(|s| s != completed);
                done.push(*completed);
            }
            Some(Outcome::Rewound {
                remeasure,
                discarded,
                ..
            }) => done.retain(|s| s != remeasure && !discarded.contains(s)),
            _ => {}
        }
    }
    // Nothing follows the end.
    done.retain(|s| !matches!(s, StepId::Done | StepId::Aborted));
    done
}
