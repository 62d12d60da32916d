//! Instrument control: at most one operator at a time may change the instrument.

use serde::{Deserialize, Serialize};

/// `GET /api/control` and the answer of take/release: who holds control, if anyone.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ControlStatus {
    pub holder: Option<String>,
}

/// `POST /api/control/take` body (optional). `force` takes control from another operator who
/// holds it (e.g. left without releasing); it is recorded in the audit trail.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TakeControl {
    #[serde(default)]
    pub force: bool,
}
