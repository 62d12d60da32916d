//! The guided calibration procedure as a state machine made of data.
//!
//! A [`Procedure`] holds the configuration and one record per completed step; nothing else.
//! What to do next ([`Procedure::current_step`]) is derived from those records: the first step
//! of the plan whose record is missing. So the whole state serialises to JSON and resumes
//! exactly where it was, and re-measuring a step ([`Event::Remeasure`]) is just discarding its
//! record and the records that depend on it.
//!
//! The plan:
//! 1. the storm check on recent reference data (optional, on by default);
//! 2. part 1, per axis in the configured order (default Z, X, Y): align parallel, null,
//!    align antiparallel, null, reference F over both positions (→ K1); then write K1;
//! 3. part 2: orient in the meridian; then rounds of a baseline (DAC0 of all axes), a K
//!    measurement of every axis not yet within tolerance, and the write of their new K2, until
//!    every axis is within tolerance;
//! 4. the scalar calibration (optional, off by default): the sensor in 12, 24 or 48 level
//!    positions, every axis nulled in each, a settled window and the reference F over it; the
//!    fit of offsets, scale factors and non-orthogonality is shown, never written;
//! 5. part 3, the comparison (optional; can be skipped).
//!
//! [`Procedure::apply`] refuses an event with a typed [`ProcedureError`] and then leaves the
//! procedure unchanged. Times come in with the events: the procedure has no clock.

pub mod config;
pub mod error;
pub mod event;
pub mod per_axis;
pub mod precondition;
pub mod record;
pub mod results;
pub mod step;

mod checks;
mod part1;
mod part2;
mod plan;
mod remeasure;
mod vector_part;

pub use config::{ProcedureConfig, SiteDifference, VECTOR_ORIENTATIONS, VectorConfig};
pub use error::ProcedureError;
pub use event::{Confirmation, Event, Observation, Outcome};
pub use per_axis::PerAxis;
pub use precondition::{Coefficient, Precondition, PreconditionStatus};
pub use results::{K2AxisResult, ProcedureResults};
pub use step::{InputKind, Part, Position, Step, StepDirection, StepId};
pub use vector_part::{VectorPositionSummary, VectorResults};

use serde::{Deserialize, Serialize};

use crate::math::MathError;
use crate::math::window::{FieldExtremes, FieldRangeCheck};
use record::{
    AbortRecord, CoefficientWrite, ComparisonRecord, ConfirmRecord, K1AxisRecord, K2Round,
    RemeasureRecord, VectorRecords,
};

/// A calibration procedure in progress: its configuration and the records of the steps done.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Procedure {
    config: ProcedureConfig,
    field_stability: Option<FieldRangeCheck>,
    /// Extremes of every reference sample received: the storm check over the procedure.
    field_extremes: Option<FieldExtremes>,
    k1: PerAxis<K1AxisRecord>,
    k1_written: Option<CoefficientWrite>,
    k2_oriented: Option<ConfirmRecord>,
    k2_rounds: Vec<K2Round>,
    /// The scalar calibration (empty unless planned).
    #[serde(default, skip_serializing_if = "VectorRecords::is_empty")]
    vector: VectorRecords,
    comparison: Option<ComparisonRecord>,
    aborted: Option<AbortRecord>,
    last_observation: Option<Observation>,
    /// Every coefficient write, in order. Never discarded by a re-measurement: the instrument
    /// keeps what was written, so this decides the coefficients in force.
    coefficient_writes: Vec<CoefficientWrite>,
    remeasures: Vec<RemeasureRecord>,
}

impl Procedure {
    /// A new procedure at its first step. Refuses an invalid configuration, naming the field.
    pub fn new(config: ProcedureConfig) -> Result<Procedure, ProcedureError> {
        config.validate()?;
        Ok(Procedure {
            config,
            field_stability: None,
            field_extremes: None,
            k1: PerAxis::default(),
            k1_written: None,
            k2_oriented: None,
            k2_rounds: Vec::new(),
            vector: VectorRecords::default(),
            comparison: None,
            aborted: None,
            last_observation: None,
            coefficient_writes: Vec::new(),
            remeasures: Vec::new(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ProcedureConfig {
        &self.config
    }

    /// Part-1 records of each axis.
    pub fn k1_records(&self) -> &PerAxis<K1AxisRecord> {
        &self.k1
    }

    /// Part-2 rounds.
    pub fn k2_rounds(&self) -> &[K2Round] {
        &self.k2_rounds
    }

    /// The scalar calibration's records.
    pub fn vector_records(&self) -> &VectorRecords {
        &self.vector
    }

    /// Every coefficient write so far.
    pub fn coefficient_writes(&self) -> &[CoefficientWrite] {
        &self.coefficient_writes
    }

    /// Every re-measurement so far.
    pub fn remeasures(&self) -> &[RemeasureRecord] {
        &self.remeasures
    }

    /// The latest observation.
    pub fn last_observation(&self) -> Option<&Observation> {
        self.last_observation.as_ref()
    }

    /// K1 in the instrument now: the start values, overridden by the latest K1 write.
    pub fn k1_in_force(&self) -> PerAxis<f64> {
        self.in_force(Coefficient::K1, self.config.k1_stored)
    }

    /// K2 in the instrument now: the start values, overridden by the latest K2 write.
    pub fn k2_in_force(&self) -> PerAxis<f64> {
        self.in_force(Coefficient::K2, self.config.k2_stored)
    }

    fn in_force(&self, coefficient: Coefficient, start: PerAxis<f64>) -> PerAxis<f64> {
        self.coefficient_writes
            .iter()
            .rev()
            .find(|w| w.coefficient == coefficient)
            .map_or(start, |w| w.values)
    }

    /// Apply `event`. On error the procedure is unchanged.
    pub fn apply(&mut self, event: Event) -> Result<Outcome, ProcedureError> {
        let mut next = self.clone();
        let outcome = next.apply_in_place(event)?;
        *self = next;
        Ok(outcome)
    }

    fn apply_in_place(&mut self, event: Event) -> Result<Outcome, ProcedureError> {
        if let Some(abort) = &self.aborted {
            return Err(ProcedureError::Aborted {
                reason: abort.reason.clone(),
            });
        }
        let step = self.current_step_id();
        match event {
            Event::Observation(observation) => self.observe(step, observation),
            Event::Remeasure { step: target } => self.remeasure(target),
            Event::Abort { time, reason } => {
                self.aborted = Some(AbortRecord { time, reason });
                Ok(Outcome::Aborted)
            }
            Event::SkipComparison => {
                if !self.config.comparison || self.comparison.is_some() || step == StepId::Done {
                    return Err(ProcedureError::WrongStep {
                        current: step,
                        event: "skip_comparison",
                    });
                }
                self.comparison = Some(ComparisonRecord::Skipped);
                self.advanced(StepId::Comparison)
            }
            event => {
                let kind = event.kind();
                match (step, event) {
                    (StepId::FieldStability, Event::ReferenceF { samples }) => {
                        self.field_stability(&samples)?
                    }
                    (StepId::Align { axis, position }, Event::Confirm { confirmation, time }) => {
                        self.align(axis, position, confirmation, time)?
                    }
                    (
                        StepId::Null { axis, position },
                        Event::RecordPosition {
                            time,
                            dac,
                            readings,
                        },
                    ) => self.record_position(axis, position, time, dac, readings)?,
                    (StepId::ReferenceField { axis }, Event::ReferenceF { samples }) => {
                        self.reference_field(axis, &samples)?
                    }
                    (StepId::WriteK1, Event::K1Written { time, k1 }) => self.write_k1(time, k1)?,
                    (StepId::K2Orient, Event::Confirm { confirmation, time }) => {
                        self.orient(confirmation, time)?
                    }
                    (
                        StepId::K2Baseline { iteration },
                        Event::K2Baseline {
                            time,
                            dac,
                            readings,
                        },
                    ) => self.k2_baseline(iteration, time, dac, readings)?,
                    (
                        StepId::K2Measure { axis, iteration },
                        Event::K2IterationMeasured {
                            axis: measured,
                            time: _,
                            dac_plus,
                            dac_minus,
                            b_plus,
                            b_minus,
                            drift,
                        },
                    ) => self.k2_measure(
                        axis,
                        iteration,
                        measured,
                        [dac_plus, dac_minus],
                        [b_plus, b_minus],
                        drift,
                    )?,
                    (StepId::WriteK2 { iteration }, Event::K2Written { time, k2 }) => {
                        self.write_k2(iteration, time, k2)?
                    }
                    (
                        StepId::VectorPosition {
                            number: step_number,
                        },
                        Event::VectorPositionRecorded {
                            number,
                            time,
                            interval,
                            dac,
                            readings,
                            reference,
                        },
                    ) => self.record_vector_position(
                        step_number,
                        number,
                        time,
                        interval,
                        dac,
                        readings,
                        &reference,
                    )?,
                    (StepId::VectorPosition { .. }, Event::SkipVector) => self.skip_vector(),
                    (
                        StepId::Comparison,
                        Event::ComparisonRecorded {
                            start,
                            end,
                            note,
                            before,
                            after,
                        },
                    ) => {
                        if end < start {
                            return Err(ProcedureError::Math {
                                step,
                                source: MathError::ReversedInterval { start, end },
                            });
                        }
                        self.comparison = Some(ComparisonRecord::Recorded {
                            start,
                            end,
                            note,
                            before,
                            after,
                        });
                    }
                    (current, _) => {
                        return Err(ProcedureError::WrongStep {
                            current,
                            event: kind,
                        });
                    }
                }
                self.advanced(step)
            }
        }
    }

    fn advanced(&self, completed: StepId) -> Result<Outcome, ProcedureError> {
        Ok(Outcome::Advanced {
            completed,
            next: self.current_step_id(),
        })
    }

    fn observe(
        &mut self,
        step: StepId,
        observation: Observation,
    ) -> Result<Outcome, ProcedureError> {
        for value in observation.reading_nt {
            crate::math::finite("observed reading", value)
                .map_err(|source| ProcedureError::Math { step, source })?;
        }
        self.last_observation = Some(observation);
        Ok(Outcome::Observed {
            checks: self.check(&observation),
            suggested_null: self.suggested_null(step),
        })
    }

    /// The current step's preconditions evaluated on `observation` (nothing is stored): the
    /// live green/red list of a UI. Steps whose inputs are not observations give an empty list.
    pub fn check(&self, observation: &Observation) -> Vec<PreconditionStatus> {
        self.observation_checks(
            self.current_step_id(),
            &observation.dac,
            &observation.reading_nt,
        )
    }
}

/// Index in `k2_rounds` of round `iteration` (rounds count from 1; the plan never produces 0).
pub(crate) fn round_index(iteration: u32) -> usize {
    (iteration as usize).saturating_sub(1)
}

#[cfg(test)]
mod tests;
