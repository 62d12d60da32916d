//! Part 2: the event handlers that complete K2 steps.

use chrono::{DateTime, Utc};

use super::part1::{math, means, relative_difference, require};
use super::precondition::{Coefficient, Precondition};
use super::record::{CoefficientWrite, ConfirmRecord, K2BaselineRecord, K2Round};
use super::round_index;
use super::{Confirmation, InputKind, PerAxis, Procedure, ProcedureError, StepDirection, StepId};
use crate::Axis;
use crate::math::drift::K2DriftWindows;
use crate::math::k2::{K2IterationInput, k2_iteration, k2_step_plan};
use crate::math::window::WindowStats;

impl Procedure {
    pub(super) fn orient(
        &mut self,
        confirmation: Confirmation,
        time: DateTime<Utc>,
    ) -> Result<(), ProcedureError> {
        if confirmation != Confirmation::SensorInMeridian {
            return Err(ProcedureError::WrongTarget {
                step: StepId::K2Orient,
                expected: format!("{:?}", Confirmation::SensorInMeridian),
                got: format!("{confirmation:?}"),
            });
        }
        self.k2_oriented = Some(ConfirmRecord {
            time,
            observation: self.last_observation,
        });
        Ok(())
    }

    pub(super) fn k2_baseline(
        &mut self,
        iteration: u32,
        time: DateTime<Utc>,
        dac0: [i32; 3],
        readings: [WindowStats; 3],
    ) -> Result<(), ProcedureError> {
        let step = StepId::K2Baseline { iteration };
        let t = self.config.tolerances.clone();
        let pending = self.k2_pending(iteration);
        if iteration > t.k2_max_iterations
            && let Some(&axis) = pending.first()
        {
            return Err(ProcedureError::K2IterationLimit {
                axis,
                iterations: t.k2_max_iterations,
            });
        }
        let reading_nt = means(step, &readings)?;
        require(step, &self.observation_checks(step, &dac0, &reading_nt))?;
        let k1 = self.k1_in_force();
        let mut plans = PerAxis::default();
        for axis in pending {
            let i = axis.index();
            let plan = k2_step_plan(
                dac0[i],
                reading_nt[i],
                *k1.get(axis),
                t.k2_step_codes,
                t.measuring_range_nt,
            )
            .map_err(math(step))?;
            *plans.get_mut(axis) = Some(plan);
        }
        let baseline = K2BaselineRecord {
            time,
            dac0,
            readings,
            k1,
            k2: self.k2_in_force(),
            plans,
        };
        let index = round_index(iteration);
        if self.k2_rounds.len() == index {
            self.k2_rounds.push(K2Round {
                iteration,
                baseline: None,
                measurements: PerAxis::default(),
                written: None,
            });
        }
        match self.k2_rounds.get_mut(index) {
            Some(round) => round.baseline = Some(baseline),
            None => {
                return Err(ProcedureError::MissingInput {
                    step,
                    input: InputKind::K2Baseline,
                    detail: format!("round {iteration} follows rounds that are not recorded"),
                });
            }
        }
        Ok(())
    }

    /// Records a K measurement: `[DAC+, DAC−]`, the windows `[B+, B−]`, and the DAC0 windows
    /// around them when the run was `DAC0 → DAC+ → DAC0 → DAC− → DAC0`.
    pub(super) fn k2_measure(
        &mut self,
        axis: Axis,
        iteration: u32,
        measured: Axis,
        [dac_plus, dac_minus]: [i32; 2],
        [b_plus, b_minus]: [WindowStats; 2],
        drift: Option<K2DriftWindows>,
    ) -> Result<(), ProcedureError> {
        let step = StepId::K2Measure { axis, iteration };
        if measured != axis {
            return Err(ProcedureError::WrongTarget {
                step,
                expected: format!("axis {axis}"),
                got: format!("axis {measured}"),
            });
        }
        let t = self.config.tolerances.clone();
        let baseline = self
            .k2_rounds
            .get(round_index(iteration))
            .and_then(|r| r.baseline.clone())
            .ok_or_else(|| ProcedureError::MissingInput {
                step,
                input: InputKind::K2Baseline,
                detail: format!("no baseline for round {iteration}"),
            })?;
        let dac0 = baseline.dac0[axis.index()];
        let step_codes = i64::from(t.k2_step_codes);
        let mut statuses = Vec::new();
        for (direction, code, expected) in [
            (StepDirection::Plus, dac_plus, i64::from(dac0) + step_codes),
            (
                StepDirection::Minus,
                dac_minus,
                i64::from(dac0) - step_codes,
            ),
        ] {
            statuses.push(
                Precondition::StepMatchesPlan { axis, direction }
                    .status((i64::from(code) - expected).abs() as f64, 0.0),
            );
        }
        let baselines = drift.iter().flat_map(|d| [&d.before, &d.between, &d.after]);
        for window in [&b_plus, &b_minus].into_iter().chain(baselines) {
            let largest = window.min_nt.abs().max(window.max_nt.abs());
            statuses.push(
                Precondition::InMeasuringRange { axis }.status(largest, t.measuring_range_nt),
            );
        }
        require(step, &statuses)?;
        let record = k2_iteration(K2IterationInput {
            iteration,
            k1_nt_per_code: *baseline.k1.get(axis),
            k2_old: *baseline.k2.get(axis),
            dac0,
            dac_plus,
            dac_minus,
            b0: Some(baseline.readings[axis.index()].clone()),
            b_plus,
            b_minus,
            k_tolerance: t.k_tolerance,
            drift,
        })
        .map_err(math(step))?;
        if let Some(round) = self.k2_rounds.get_mut(round_index(iteration)) {
            *round.measurements.get_mut(axis) = Some(record);
        }
        Ok(())
    }

    pub(super) fn write_k2(
        &mut self,
        iteration: u32,
        time: DateTime<Utc>,
        written: PerAxis<f64>,
    ) -> Result<(), ProcedureError> {
        let step = StepId::WriteK2 { iteration };
        let limit = self.config.tolerances.coefficient_match_rel;
        let in_force = self.k2_in_force();
        let Some(round) = self.k2_rounds.get(round_index(iteration)) else {
            return Err(ProcedureError::MissingInput {
                step,
                input: InputKind::K2Measurement,
                detail: format!("no measurements in round {iteration}"),
            });
        };
        let statuses: Vec<_> = Axis::ALL
            .iter()
            .map(|&axis| {
                // Axes outside tolerance take K2_old·K; the others keep what they have.
                let expected = match round.measurements.get(axis) {
                    Some(m) if !m.within_tolerance => m.k2_new,
                    _ => *in_force.get(axis),
                };
                Precondition::CoefficientMatches {
                    axis,
                    coefficient: Coefficient::K2,
                }
                .status(relative_difference(*written.get(axis), expected), limit)
            })
            .collect();
        require(step, &statuses)?;
        let write = CoefficientWrite {
            time,
            coefficient: Coefficient::K2,
            values: written,
        };
        self.coefficient_writes.push(write.clone());
        if let Some(round) = self.k2_rounds.get_mut(round_index(iteration)) {
            round.written = Some(write);
        }
        Ok(())
    }
}
