//! Why the procedure refused an event or a configuration.

use thiserror::Error;

use super::precondition::PreconditionStatus;
use super::step::{InputKind, StepId};
use crate::Axis;
use crate::math::MathError;

/// Why [`super::Procedure::apply`] refused an event (the procedure is then unchanged).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProcedureError {
    #[error("{step}: precondition failed: {}", list(.failed))]
    PreconditionFailed {
        step: StepId,
        failed: Vec<PreconditionStatus>,
    },
    #[error("event {event} does not belong to the current step ({current})")]
    WrongStep {
        current: StepId,
        event: &'static str,
    },
    #[error("{step}: missing input {input:?}: {detail}")]
    MissingInput {
        step: StepId,
        input: InputKind,
        detail: String,
    },
    #[error("{step}: the event is about {got} but the step is about {expected}")]
    WrongTarget {
        step: StepId,
        expected: String,
        got: String,
    },
    #[error("{step}: {source}")]
    Math {
        step: StepId,
        #[source]
        source: MathError,
    },
    #[error("{step} has not been recorded, so it cannot be re-measured")]
    NotRecorded { step: StepId },
    #[error("K2 of {axis} is still outside tolerance after {iterations} iterations")]
    K2IterationLimit { axis: Axis, iterations: u32 },
    #[error("the procedure was aborted: {reason}")]
    Aborted { reason: String },
    #[error("invalid procedure configuration: {0}")]
    InvalidConfig(String),
}

fn list(failed: &[PreconditionStatus]) -> String {
    failed
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}
