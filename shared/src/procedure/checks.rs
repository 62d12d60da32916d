//! Evaluating a step's preconditions on DAC codes and readings (an observation, or the window
//! means of a record).

use super::precondition::{Precondition, PreconditionStatus};
use super::round_index;
use super::{Procedure, StepDirection, StepId};

impl Procedure {
    /// The preconditions of `step` that depend on DAC codes and readings, evaluated on `dac`
    /// and `reading_nt` (instrument order).
    pub(super) fn observation_checks(
        &self,
        step: StepId,
        dac: &[i32; 3],
        reading_nt: &[f64; 3],
    ) -> Vec<PreconditionStatus> {
        let t = &self.config.tolerances;
        let k1 = self.k1_in_force();
        let baseline_dac0 = match step {
            StepId::K2Measure { iteration, .. } => self
                .k2_rounds
                .get(round_index(iteration))
                .and_then(|r| r.baseline.as_ref())
                .map(|b| b.dac0),
            _ => None,
        };
        let step_codes = f64::from(t.k2_step_codes);
        self.step_preconditions(step)
            .into_iter()
            .filter_map(|(p, limit)| {
                let value = match p {
                    Precondition::OtherDacZero { axis } => f64::from(dac[axis.index()]).abs(),
                    Precondition::TransverseReading { axis }
                    | Precondition::NullReading { axis }
                    | Precondition::Part2Reading { axis }
                    | Precondition::InMeasuringRange { axis } => reading_nt[axis.index()].abs(),
                    Precondition::StepCode { axis, direction } => {
                        let code = f64::from(dac[axis.index()]);
                        match direction {
                            StepDirection::Plus => code + step_codes,
                            StepDirection::Minus => code - step_codes,
                        }
                    }
                    Precondition::StepReading { axis, direction } => {
                        let change = k1.get(axis) * step_codes;
                        let r = reading_nt[axis.index()];
                        match direction {
                            StepDirection::Plus => (r + change).abs(),
                            StepDirection::Minus => (r - change).abs(),
                        }
                    }
                    Precondition::DacAtBaseline { axis } => {
                        let dac0 = baseline_dac0?;
                        (i64::from(dac[axis.index()]) - i64::from(dac0[axis.index()])).abs() as f64
                    }
                    // Checked by the event handlers, not on observations.
                    Precondition::FieldRange
                    | Precondition::ReferenceSamples { .. }
                    | Precondition::StepMatchesPlan { .. }
                    | Precondition::CoefficientMatches { .. }
                    | Precondition::ObservationFresh
                    // Judged on the position's own window: live, a turned sensor reads at the
                    // edge of the range until the record nulls it.
                    | Precondition::VectorNull { .. }
                    | Precondition::VectorDirection
                    | Precondition::VectorReferenceSamples => return None,
                };
                Some(p.status(value, limit))
            })
            .collect()
    }
}
