//! Going back: discarding a step's record and every record that depends on it.
//!
//! Dependencies: a part-1 position feeds its axis' reference record (K1), which feeds the K1
//! write, which everything in part 2 uses (K2 is transferred from K1). A part-2 baseline feeds
//! its round's measurements; a measurement feeds its round's write; a write feeds all later
//! rounds. The scalar calibration's positions are measured with the coefficients part 2
//! leaves, so anything that reopens part 2 drops them; a position measured again drops the fit
//! (made again when the set is complete). Part 3 follows everything. The other position of the same axis and the other axes
//! are independent and stay. Coefficient writes stay in the log: the instrument keeps them.

use super::record::RemeasureRecord;
use super::{Outcome, Procedure, ProcedureError, StepId};
use crate::Axis;

impl Procedure {
    pub(super) fn remeasure(&mut self, step: StepId) -> Result<Outcome, ProcedureError> {
        let not_recorded = Err(ProcedureError::NotRecorded { step });
        let mut discarded = Vec::new();
        match step {
            StepId::FieldStability => {
                if self.field_stability.take().is_none() {
                    return not_recorded;
                }
                discarded.push(step);
            }
            StepId::Align { axis, position } | StepId::Null { axis, position } => {
                let record = self.k1.get(axis);
                let present = match step {
                    StepId::Align { .. } => record.aligned[position.index()].is_some(),
                    _ => record.nulled[position.index()].is_some(),
                };
                if !present {
                    return not_recorded;
                }
                // Redoing a position means mounting the sensor again: its alignment goes too.
                let record = self.k1.get_mut(axis);
                if record.aligned[position.index()].take().is_some() {
                    discarded.push(StepId::Align { axis, position });
                }
                if record.nulled[position.index()].take().is_some() {
                    discarded.push(StepId::Null { axis, position });
                }
                self.discard_k1_of(axis, &mut discarded);
            }
            StepId::ReferenceField { axis } => {
                if self.k1.get(axis).reference.is_none() {
                    return not_recorded;
                }
                self.discard_k1_of(axis, &mut discarded);
            }
            StepId::WriteK1 => {
                if self.k1_written.is_none() {
                    return not_recorded;
                }
                self.discard_from_k1_write(&mut discarded);
            }
            StepId::K2Orient => {
                if self.k2_oriented.is_none() {
                    return not_recorded;
                }
                self.discard_part2(&mut discarded);
                self.discard_comparison(&mut discarded);
            }
            StepId::K2Baseline { iteration } => {
                let index = iteration.checked_sub(1).map(|i| i as usize);
                let Some(index) =
                    index.filter(|&i| self.k2_rounds.get(i).is_some_and(|r| r.baseline.is_some()))
                else {
                    return not_recorded;
                };
                self.discard_rounds_from(index, &mut discarded);
                self.discard_vector(&mut discarded);
                self.discard_comparison(&mut discarded);
            }
            StepId::K2Measure { axis, iteration } => {
                let index = iteration.checked_sub(1).map(|i| i as usize);
                let Some(index) = index.filter(|&i| {
                    self.k2_rounds
                        .get(i)
                        .is_some_and(|r| r.measurements.get(axis).is_some())
                }) else {
                    return not_recorded;
                };
                self.discard_rounds_from(index + 1, &mut discarded);
                if let Some(round) = self.k2_rounds.get_mut(index) {
                    if round.measurements.get_mut(axis).take().is_some() {
                        discarded.push(step);
                    }
                    if round.written.take().is_some() {
                        discarded.push(StepId::WriteK2 { iteration });
                    }
                }
                self.discard_vector(&mut discarded);
                self.discard_comparison(&mut discarded);
            }
            StepId::WriteK2 { iteration } => {
                let index = iteration.checked_sub(1).map(|i| i as usize);
                let Some(index) =
                    index.filter(|&i| self.k2_rounds.get(i).is_some_and(|r| r.written.is_some()))
                else {
                    return not_recorded;
                };
                self.discard_rounds_from(index + 1, &mut discarded);
                if let Some(round) = self.k2_rounds.get_mut(index)
                    && round.written.take().is_some()
                {
                    discarded.push(step);
                }
                self.discard_vector(&mut discarded);
                self.discard_comparison(&mut discarded);
            }
            StepId::VectorPosition { number } => {
                let Some(index) = self
                    .vector
                    .positions
                    .iter()
                    .position(|p| p.number == number)
                else {
                    return not_recorded;
                };
                // Measuring a position again reopens the part: its fit waits for the set.
                self.vector.positions.remove(index);
                self.vector.fit = None;
                self.vector.skipped = false;
                discarded.push(step);
                self.discard_comparison(&mut discarded);
            }
            StepId::Comparison => {
                if self.comparison.is_none() {
                    return not_recorded;
                }
                self.discard_comparison(&mut discarded);
            }
            StepId::Done | StepId::Aborted => return not_recorded,
        }
        self.remeasures.push(RemeasureRecord {
            step,
            discarded: discarded.clone(),
        });
        Ok(Outcome::Rewound {
            remeasure: step,
            discarded,
            next: self.current_step_id(),
        })
    }

    /// K1 of `axis` and everything after part 1.
    fn discard_k1_of(&mut self, axis: Axis, discarded: &mut Vec<StepId>) {
        if self.k1.get_mut(axis).reference.take().is_some() {
            discarded.push(StepId::ReferenceField { axis });
        }
        self.discard_from_k1_write(discarded);
    }

    fn discard_from_k1_write(&mut self, discarded: &mut Vec<StepId>) {
        if self.k1_written.take().is_some() {
            discarded.push(StepId::WriteK1);
        }
        self.discard_part2(discarded);
        self.discard_comparison(discarded);
    }

    fn discard_part2(&mut self, discarded: &mut Vec<StepId>) {
        if self.k2_oriented.take().is_some() {
            discarded.push(StepId::K2Orient);
        }
        self.discard_rounds_from(0, discarded);
        // Measured with the coefficients part 2 leaves: measured again after it.
        self.discard_vector(discarded);
    }

    /// Rounds at `index` (0-based) and after.
    fn discard_rounds_from(&mut self, index: usize, discarded: &mut Vec<StepId>) {
        if index >= self.k2_rounds.len() {
            return;
        }
        for round in self.k2_rounds.drain(index..) {
            let iteration = round.iteration;
            if round.baseline.is_some() {
                discarded.push(StepId::K2Baseline { iteration });
            }
            for axis in Axis::ALL {
                if round.measurements.get(axis).is_some() {
                    discarded.push(StepId::K2Measure { axis, iteration });
                }
            }
            if round.written.is_some() {
                discarded.push(StepId::WriteK2 { iteration });
            }
        }
    }

    fn discard_comparison(&mut self, discarded: &mut Vec<StepId>) {
        if self.comparison.take().is_some() {
            discarded.push(StepId::Comparison);
        }
    }
}
