//! What comes next: the first step of the plan without a record, and how to describe it.

use super::precondition::Precondition;
use super::round_index;
use super::step::{InputKind, PreconditionSpec, Step};
use super::{PerAxis, Position, Procedure, StepId};
use crate::Axis;
use crate::math::null::{NullStep, one_step_null};

impl Procedure {
    /// The step to do now.
    pub fn current_step_id(&self) -> StepId {
        if self.aborted.is_some() {
            return StepId::Aborted;
        }
        if self.config.check_field_before_start && self.field_stability.is_none() {
            return StepId::FieldStability;
        }
        if let Some(step) = self.part1_step() {
            return step;
        }
        if let Some(step) = self.part2_step() {
            return step;
        }
        if let Some(step) = self.vector_step() {
            return step;
        }
        if self.config.comparison && self.comparison.is_none() {
            return StepId::Comparison;
        }
        StepId::Done
    }

    fn part1_step(&self) -> Option<StepId> {
        for &axis in &self.config.k1_axis_order {
            let record = self.k1.get(axis);
            for position in Position::BOTH {
                if record.aligned[position.index()].is_none() {
                    return Some(StepId::Align { axis, position });
                }
                if record.nulled[position.index()].is_none() {
                    return Some(StepId::Null { axis, position });
                }
            }
            if record.reference.is_none() {
                return Some(StepId::ReferenceField { axis });
            }
        }
        if self.k1_written.is_none() {
            return Some(StepId::WriteK1);
        }
        None
    }

    fn part2_step(&self) -> Option<StepId> {
        if self.k2_oriented.is_none() {
            return Some(StepId::K2Orient);
        }
        // One pass per round; a round past the recorded ones is the next baseline.
        for index in 0..=self.k2_rounds.len() {
            let iteration = index as u32 + 1;
            let pending = self.k2_pending(iteration);
            if pending.is_empty() {
                return None;
            }
            let Some(round) = self.k2_rounds.get(index) else {
                return Some(StepId::K2Baseline { iteration });
            };
            if round.baseline.is_none() {
                return Some(StepId::K2Baseline { iteration });
            }
            for &axis in &pending {
                if round.measurements.get(axis).is_none() {
                    return Some(StepId::K2Measure { axis, iteration });
                }
            }
            let all_within = pending.iter().all(|&axis| {
                round
                    .measurements
                    .get(axis)
                    .as_ref()
                    .is_some_and(|m| m.within_tolerance)
            });
            if all_within {
                return None;
            }
            if round.written.is_none() {
                return Some(StepId::WriteK2 { iteration });
            }
        }
        // Unreachable in practice: the loop's last pass has no round and returns a baseline.
        Some(StepId::K2Baseline {
            iteration: self.k2_rounds.len() as u32 + 1,
        })
    }

    /// Axes still to be measured in round `iteration`: those of the part-2 order not within
    /// tolerance in an earlier round.
    pub(super) fn k2_pending(&self, iteration: u32) -> Vec<Axis> {
        let earlier = (iteration as usize)
            .saturating_sub(1)
            .min(self.k2_rounds.len());
        self.config
            .k2_axis_order
            .iter()
            .copied()
            .filter(|&axis| {
                !self.k2_rounds[..earlier].iter().any(|round| {
                    round
                        .measurements
                        .get(axis)
                        .as_ref()
                        .is_some_and(|m| m.within_tolerance)
                })
            })
            .collect()
    }

    /// The one-step null from the latest observation, on a null step.
    pub(super) fn suggested_null(&self, step: StepId) -> Option<NullStep> {
        let StepId::Null { axis, .. } = step else {
            return None;
        };
        let observation = self.last_observation.as_ref()?;
        one_step_null(
            observation.dac[axis.index()],
            observation.reading_nt[axis.index()],
            *self.k1_in_force().get(axis),
            self.config.tolerances.measuring_range_nt,
        )
        .ok()
    }

    /// The current step: instruction, preconditions, inputs and hints.
    pub fn current_step(&self) -> Step {
        let id = self.current_step_id();
        let t = &self.config.tolerances;
        let preconditions = self
            .step_preconditions(id)
            .into_iter()
            .map(|(precondition, limit)| PreconditionSpec {
                precondition,
                name: precondition.describe(limit),
                limit,
            })
            .collect();
        let k2_plan = match id {
            StepId::K2Measure { axis, iteration } => self
                .k2_rounds
                .get(round_index(iteration))
                .and_then(|r| r.baseline.as_ref())
                .and_then(|b| *b.plans.get(axis)),
            _ => None,
        };
        let (instruction, inputs) = match id {
            StepId::FieldStability => (
                format!(
                    "Check for magnetic storms: send the reference magnetometer's total field \
                     for the recent past. Its range must not exceed {} nT.",
                    t.field_range_max_nt
                ),
                vec![InputKind::ReferenceSamples],
            ),
            StepId::Align { axis, position } => {
                let [a, b] = axis.transverse();
                let how = match position {
                    Position::Parallel => {
                        format!("with the {axis} axis parallel to the total field F")
                    }
                    Position::Antiparallel => format!(
                        "rotated 180° from the parallel position: the {axis} axis antiparallel to F"
                    ),
                };
                (
                    format!(
                        "Set DAC {a} and DAC {b} to 0. Mount the sensor {how} (≈ 800 nT per \
                         degree of misalignment). Adjust until {a} and {b} read within \
                         ±{} nT, then confirm.",
                        t.transverse_max_nt
                    ),
                    vec![InputKind::Observation, InputKind::SensorAlignedConfirmation],
                )
            }
            StepId::Null { axis, position } => (
                format!(
                    "Adjust DAC {axis} until the {axis} reading is within ±{} nT (one step: \
                     DAC ← DAC − round(R / K1); see the suggested code). Then record the {} \
                     position: the DAC codes, a {} s reading window after {} s settling, and \
                     the UT time.",
                    t.null_max_nt,
                    position.name(),
                    t.reading_window_s,
                    t.settling_s
                ),
                vec![InputKind::Observation, InputKind::PositionRecord],
            ),
            StepId::ReferenceField { axis } => (
                format!(
                    "Send the reference total field covering both {axis} positions: the mean \
                     over {} s centred on each position's UT time gives Ft1 and Ft2, and K1 of \
                     {axis}.",
                    t.reference_window_s
                ),
                vec![InputKind::ReferenceSamples],
            ),
            StepId::WriteK1 => (
                "Stop acquisition, write the K1 values (refined or the report's) into the \
                 instrument's coefficients, start acquisition again, and send the values \
                 written."
                    .to_string(),
                vec![InputKind::K1Written],
            ),
            StepId::K2Orient => (
                "Orient the sensor in the magnetic meridian (X towards north, rotate until Y ≈ \
                 0), level it, start acquisition (the firmware auto-compensates), then confirm."
                    .to_string(),
                vec![InputKind::SensorInMeridianConfirmation],
            ),
            StepId::K2Baseline { iteration } => {
                let mut text = format!(
                    "Read DAC0 of X, Y and Z and a reading window of each at DAC0. All three \
                     must read within ±{} nT; if not, adjust the DACs.",
                    t.part2_reading_max_nt
                );
                if iteration > t.k2_max_iterations {
                    text.push_str(&format!(
                        " The iteration limit ({}) is reached: re-measure an earlier step or \
                         abort.",
                        t.k2_max_iterations
                    ));
                }
                (text, vec![InputKind::Observation, InputKind::K2Baseline])
            }
            StepId::K2Measure { axis, .. } => {
                let codes = k2_plan
                    .map(|p| format!(" (DAC+ = {}, DAC− = {})", p.dac_plus, p.dac_minus))
                    .unwrap_or_default();
                (
                    format!(
                        "Set DAC {axis} to DAC0 + {step}{codes}, wait {} s, read B+; set DAC0 − \
                         {step}, wait, read B−; then return to DAC0 and send both windows.",
                        t.settling_s,
                        step = t.k2_step_codes
                    ),
                    vec![InputKind::Observation, InputKind::K2Measurement],
                )
            }
            StepId::WriteK2 { .. } => (
                "Stop acquisition, write K2_new = K2_old·K for the axes outside tolerance \
                 (keep the others), start acquisition again, and send the values written."
                    .to_string(),
                vec![InputKind::K2Written],
            ),
            StepId::VectorPosition { number } => {
                let total = self.config.vector.as_ref().map_or(0, |v| v.orientations);
                let words = self
                    .vector_position_of(number)
                    .map_or_else(|| "as listed".to_string(), |p| p.description());
                (
                    format!(
                        "Scalar calibration, position {number} of {total}: set the sensor on the \
                         level plate {words} (the headings from the magnetic-meridian mark), \
                         then record. The server restarts acquisition (the firmware \
                         compensates), nulls every axis within ±{} nT, waits {} s and averages \
                         {} s, with the reference F over the same window. The fit of offsets, \
                         scale factors and non-orthogonality is shown and exported, not written \
                         to the instrument. Skip leaves the remaining positions out.",
                        t.vector_null_max_nt, t.settling_s, t.reading_window_s
                    ),
                    vec![InputKind::VectorPosition],
                )
            }
            StepId::Comparison => (
                "Install the instrument next to the reference vector magnetometer and record \
                 the comparison interval (or skip part 3)."
                    .to_string(),
                vec![InputKind::ComparisonRecord],
            ),
            StepId::Done => ("The procedure is complete.".to_string(), Vec::new()),
            StepId::Aborted => ("The procedure was aborted.".to_string(), Vec::new()),
        };
        Step {
            id,
            part: id.part(),
            instruction,
            preconditions,
            inputs,
            suggested_null: self.suggested_null(id),
            k2_plan,
            vector_position: match id {
                StepId::VectorPosition { number } => self.vector_position_of(number),
                _ => None,
            },
        }
    }

    /// Preconditions of `step` with their limits (values come from observations or records).
    pub(super) fn step_preconditions(&self, step: StepId) -> Vec<(Precondition, f64)> {
        let t = &self.config.tolerances;
        let mut list = Vec::new();
        match step {
            StepId::FieldStability => list.push((Precondition::FieldRange, t.field_range_max_nt)),
            StepId::Align { axis, .. } | StepId::Null { axis, .. } => {
                for other in axis.transverse() {
                    list.push((Precondition::OtherDacZero { axis: other }, 0.0));
                }
                for other in axis.transverse() {
                    list.push((
                        Precondition::TransverseReading { axis: other },
                        t.transverse_max_nt,
                    ));
                }
                if matches!(step, StepId::Null { .. }) {
                    list.push((Precondition::NullReading { axis }, t.null_max_nt));
                } else {
                    list.push((
                        Precondition::ObservationFresh,
                        self.config.observation_max_age_s,
                    ));
                }
            }
            StepId::ReferenceField { .. } => {
                for position in Position::BOTH {
                    list.push((
                        Precondition::ReferenceSamples { position },
                        t.reference_min_samples as f64,
                    ));
                }
                list.push((Precondition::FieldRange, t.field_range_max_nt));
            }
            StepId::WriteK1 => {
                for axis in Axis::ALL {
                    list.push((
                        Precondition::CoefficientMatches {
                            axis,
                            coefficient: super::Coefficient::K1,
                        },
                        t.coefficient_match_rel,
                    ));
                }
            }
            StepId::K2Baseline { iteration } => {
                for axis in Axis::ALL {
                    list.push((Precondition::Part2Reading { axis }, t.part2_reading_max_nt));
                }
                for axis in self.k2_pending(iteration) {
                    for direction in [super::StepDirection::Plus, super::StepDirection::Minus] {
                        let code_limit = match direction {
                            super::StepDirection::Plus => f64::from(i16::MAX),
                            super::StepDirection::Minus => f64::from(i16::MIN),
                        };
                        list.push((Precondition::StepCode { axis, direction }, code_limit));
                        list.push((
                            Precondition::StepReading { axis, direction },
                            t.measuring_range_nt,
                        ));
                    }
                }
            }
            StepId::K2Measure { axis, .. } => {
                for other in axis.transverse() {
                    list.push((Precondition::DacAtBaseline { axis: other }, 0.0));
                }
                list.push((
                    Precondition::InMeasuringRange { axis },
                    t.measuring_range_nt,
                ));
                for direction in [super::StepDirection::Plus, super::StepDirection::Minus] {
                    list.push((Precondition::StepMatchesPlan { axis, direction }, 0.0));
                }
            }
            StepId::WriteK2 { .. } => {
                for axis in Axis::ALL {
                    list.push((
                        Precondition::CoefficientMatches {
                            axis,
                            coefficient: super::Coefficient::K2,
                        },
                        t.coefficient_match_rel,
                    ));
                }
            }
            StepId::VectorPosition { .. } => {
                for axis in Axis::ALL {
                    list.push((Precondition::VectorNull { axis }, t.vector_null_max_nt));
                }
                list.push((
                    Precondition::VectorReferenceSamples,
                    t.reference_min_samples as f64,
                ));
                list.push((Precondition::FieldRange, t.field_range_max_nt));
                if self.site_inclination_deg().is_some() {
                    list.push((Precondition::VectorDirection, t.vector_direction_max_deg));
                }
            }
            StepId::K2Orient | StepId::Comparison | StepId::Done | StepId::Aborted => {}
        }
        list
    }

    /// K1 of the calibrated axes (refined) and in force of the others: what part 2 expects to
    /// find in the instrument.
    pub(super) fn k1_results(&self) -> PerAxis<Option<crate::math::k1::K1Result>> {
        PerAxis::from_fn(|axis| self.k1.get(axis).reference.as_ref().map(|r| r.k1.clone()))
    }
}
