//! The conditions a step checks, live on observations and again on the record completing it.

use serde::{Deserialize, Serialize};

use super::step::{Position, StepDirection};
use crate::Axis;
use crate::lean_de::tagged_enum;

/// Which instrument coefficient a write check is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coefficient {
    K1,
    K2,
}

tagged_enum! {
    /// A condition of the procedure. Each is compared as `value ≤ limit` except where noted.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
    #[serde(tag = "kind", rename_all = "snake_case")]
    pub enum Precondition {
        /// Part 1: `|DAC|` of an axis other than the one calibrated is 0.
        OtherDacZero { axis: Axis },
        /// Part 1: `|reading|` of a transverse axis ≤ transverse tolerance (±100 nT).
        TransverseReading { axis: Axis },
        /// Part 1: `|reading|` of the calibrated axis ≤ null tolerance (±1 nT).
        NullReading { axis: Axis },
        /// Range of the reference F over the procedure ≤ 2000 nT.
        FieldRange,
        /// Number of reference samples in a position's window ≥ the minimum (`value ≥ limit`).
        ReferenceSamples { position: Position },
        /// Part 2: `|reading|` at DAC0 ≤ 100 nT.
        Part2Reading { axis: Axis },
        /// Part 2: DAC± inside int16 (`≤ 32767` for +, `≥ −32768` for −).
        StepCode {
            axis: Axis,
            direction: StepDirection,
        },
        /// Part 2: `|expected reading|` at DAC± ≤ the measuring range (±4000 nT).
        StepReading {
            axis: Axis,
            direction: StepDirection,
        },
        /// `|reading|` (or the largest `|sample|` of a window) ≤ the measuring range.
        InMeasuringRange { axis: Axis },
        /// Part 2: `|DAC − DAC0|` of an axis not being stepped is 0.
        DacAtBaseline { axis: Axis },
        /// Part 2: `|DAC± − (DAC0 ± step)|` is 0.
        StepMatchesPlan {
            axis: Axis,
            direction: StepDirection,
        },
        /// Relative difference between the written and the computed coefficient ≤ the match
        /// tolerance (float32 rounding in the instrument).
        CoefficientMatches {
            axis: Axis,
            coefficient: Coefficient,
        },
        /// Age of the last observation (s) ≤ the limit: an alignment is confirmed on fresh data.
        ObservationFresh,
        /// Scalar calibration: `|mean reading|` of an axis over the position's window ≤ the
        /// vector null tolerance (every axis nulled).
        VectorNull { axis: Axis },
        /// Scalar calibration: the angle (degrees) between the measured field direction and the
        /// named position's at the site's inclination ≤ the limit.
        VectorDirection,
        /// Scalar calibration: reference samples in the position's window ≥ the minimum
        /// (`value ≥ limit`).
        VectorReferenceSamples,
    }
}

impl Precondition {
    /// Whether `value` passes against `limit`.
    fn passes(&self, value: f64, limit: f64) -> bool {
        match self {
            Precondition::ReferenceSamples { .. }
            | Precondition::VectorReferenceSamples
            | Precondition::StepCode {
                direction: StepDirection::Minus,
                ..
            } => value >= limit,
            _ => value <= limit,
        }
    }

    /// Human name, in English, with the limit.
    pub fn describe(&self, limit: f64) -> String {
        match self {
            Precondition::OtherDacZero { axis } => format!("DAC {axis} at 0"),
            Precondition::TransverseReading { axis } => {
                format!("transverse {axis} reading within ±{limit} nT")
            }
            Precondition::NullReading { axis } => format!("{axis} reading within ±{limit} nT"),
            Precondition::FieldRange => {
                format!("total-field range over the procedure ≤ {limit} nT")
            }
            Precondition::ReferenceSamples { position } => format!(
                "at least {limit} reference samples in the {} window",
                position.name()
            ),
            Precondition::Part2Reading { axis } => {
                format!("{axis} reading at DAC0 within ±{limit} nT")
            }
            Precondition::StepCode { axis, direction } => match direction {
                StepDirection::Plus => format!("DAC+ of {axis} ≤ {limit} (int16)"),
                StepDirection::Minus => format!("DAC− of {axis} ≥ {limit} (int16)"),
            },
            Precondition::StepReading { axis, direction } => format!(
                "expected {axis} reading at DAC{} within ±{limit} nT",
                direction.sign()
            ),
            Precondition::InMeasuringRange { axis } => {
                format!("{axis} reading within the ±{limit} nT measuring range")
            }
            Precondition::DacAtBaseline { axis } => format!("DAC {axis} unchanged from DAC0"),
            Precondition::StepMatchesPlan { axis, direction } => format!(
                "DAC{} of {axis} equals DAC0 {} step",
                direction.sign(),
                direction.sign()
            ),
            Precondition::CoefficientMatches { axis, coefficient } => format!(
                "written {coefficient:?}{} matches the expected value (relative {limit})",
                axis.name().to_lowercase()
            ),
            Precondition::ObservationFresh => format!("last observation at most {limit} s old"),
            Precondition::VectorNull { axis } => {
                format!("{axis} nulled: window mean within ±{limit} nT")
            }
            Precondition::VectorDirection => {
                format!("field direction within {limit}° of the named position's")
            }
            Precondition::VectorReferenceSamples => {
                format!("at least {limit} reference samples in the position's window")
            }
        }
    }

    /// Evaluate against a measured `value`.
    pub fn status(self, value: f64, limit: f64) -> PreconditionStatus {
        PreconditionStatus {
            precondition: self,
            name: self.describe(limit),
            // NaN fails every comparison: an unknown value never passes.
            ok: self.passes(value, limit),
            value,
            limit,
        }
    }
}

/// A precondition evaluated on data: what a UI shows green or red.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreconditionStatus {
    pub precondition: Precondition,
    pub name: String,
    pub ok: bool,
    pub value: f64,
    pub limit: f64,
}

impl std::fmt::Display for PreconditionStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}: value {}, limit {})",
            self.name,
            if self.ok { "ok" } else { "failed" },
            self.value,
            self.limit
        )
    }
}

/// The statuses that failed.
pub fn failures(statuses: &[PreconditionStatus]) -> Vec<PreconditionStatus> {
    statuses.iter().filter(|s| !s.ok).cloned().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparisons_go_the_documented_way() {
        let p = Precondition::NullReading { axis: Axis::Z };
        assert!(p.status(1.0, 1.0).ok);
        assert!(!p.status(1.000_1, 1.0).ok);
        assert!(!p.status(f64::NAN, 1.0).ok);
        let minus = Precondition::StepCode {
            axis: Axis::X,
            direction: StepDirection::Minus,
        };
        assert!(minus.status(-32_768.0, -32_768.0).ok);
        assert!(!minus.status(-32_769.0, -32_768.0).ok);
        let count = Precondition::ReferenceSamples {
            position: Position::Parallel,
        };
        assert!(count.status(2.0, 2.0).ok);
        assert!(!count.status(1.0, 2.0).ok);
    }

    #[test]
    fn names_say_what_and_the_limit() {
        let s = Precondition::TransverseReading { axis: Axis::Y }.status(120.0, 100.0);
        assert_eq!(s.name, "transverse Y reading within ±100 nT");
        assert!(s.to_string().contains("failed: value 120, limit 100"));
    }
}
