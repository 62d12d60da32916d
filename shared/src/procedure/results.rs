//! The numbers a procedure has produced so far.

use serde::{Deserialize, Serialize};

use super::per_axis::PerAxis;
use super::record::{AbortRecord, ComparisonRecord};
use super::{Procedure, StepId};
use crate::math::k1::K1Result;
use crate::math::k2::K2Iteration;
use crate::math::window::FieldRangeCheck;

/// Part 2 of one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K2AxisResult {
    /// Every K measurement, in order.
    pub iterations: Vec<K2Iteration>,
    /// The last measurement is within tolerance.
    pub converged: bool,
    /// K of the last measurement.
    pub final_k: Option<f64>,
}

/// Everything computed so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcedureResults {
    pub current_step: StepId,
    /// The storm check before starting.
    pub field_stability: Option<FieldRangeCheck>,
    /// The storm check over every reference sample received.
    pub field_range: Option<FieldRangeCheck>,
    /// K1 of each calibrated axis (report's and refined, with uncertainty).
    pub k1: PerAxis<Option<K1Result>>,
    /// The K1 values written at the end of part 1.
    pub k1_written: Option<PerAxis<f64>>,
    pub k2: PerAxis<K2AxisResult>,
    /// Coefficients in the instrument now.
    pub k1_in_force: PerAxis<f64>,
    pub k2_in_force: PerAxis<f64>,
    /// The scalar calibration, when planned.
    #[serde(default)]
    pub vector: Option<super::VectorResults>,
    pub comparison: Option<ComparisonRecord>,
    pub aborted: Option<AbortRecord>,
}

impl Procedure {
    /// K1 per axis, K and K2 iterations per axis, and the coefficients now in force.
    pub fn results(&self) -> ProcedureResults {
        let k2 = PerAxis::from_fn(|axis| {
            let iterations: Vec<K2Iteration> = self
                .k2_rounds
                .iter()
                .filter_map(|r| r.measurements.get(axis).clone())
                .collect();
            let last = iterations.last();
            K2AxisResult {
                converged: last.is_some_and(|m| m.within_tolerance),
                final_k: last.map(|m| m.k),
                iterations,
            }
        });
        ProcedureResults {
            current_step: self.current_step_id(),
            field_stability: self.field_stability.clone(),
            field_range: self
                .field_extremes
                .as_ref()
                .map(|e| e.check(self.config.tolerances.field_range_max_nt)),
            k1: self.k1_results(),
            k1_written: self.k1_written.as_ref().map(|w| w.values),
            k2,
            k1_in_force: self.k1_in_force(),
            k2_in_force: self.k2_in_force(),
            vector: self.vector_results(),
            comparison: self.comparison.clone(),
            aborted: self.aborted.clone(),
        }
    }
}
