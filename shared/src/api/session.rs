//! A calibration session: one run of the guided procedure on one instrument, as stored by the
//! server and shown in the history.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use crate::coefficients::Coefficients;
use crate::procedure::Procedure;

/// Where a session stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SessionState {
    InProgress,
    Completed,
    Aborted,
}

/// Everything needed to resume a session, or to recompute and audit it years later.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSession {
    pub id: i64,
    /// Instrument identity, e.g. `LEMI025 station 3` (see the server's snapshots).
    pub instrument: String,
    /// Observatory, by IAGA code where it has one (e.g. `AQU`, `DUR`).
    pub observatory: String,
    /// The operator who started it.
    pub operator: String,
    pub started_at: DateTime<Utc>,
    pub state: SessionState,
    /// The instrument's coefficients at the start (the `.def` snapshot "before").
    pub coefficients_before: Coefficients,
    /// The coefficients in force at the end, when completed.
    pub coefficients_after: Option<Coefficients>,
    /// The procedure with every record so far; resumable from this serialised form.
    pub procedure: Procedure,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedure::{PerAxis, ProcedureConfig};

    #[test]
    fn a_session_survives_json_bit_for_bit() {
        let before = Coefficients::seed_example();
        let k1 = PerAxis {
            x: before.k1x,
            y: before.k1y,
            z: before.k1z,
        };
        let k2 = PerAxis {
            x: before.k2x,
            y: before.k2y,
            z: before.k2z,
        };
        let procedure = Procedure::new(ProcedureConfig::new(k1, k2)).expect("valid config");
        let session = CalibrationSession {
            id: 12,
            instrument: "LEMI025 station 3".into(),
            observatory: "AQU".into(),
            operator: "anna".into(),
            started_at: DateTime::from_timestamp(1_797_000_000, 0).expect("time"),
            state: SessionState::InProgress,
            coefficients_before: before,
            coefficients_after: None,
            procedure,
        };
        let json = serde_json::to_string(&session).expect("serialise");
        let back: CalibrationSession = serde_json::from_str(&json).expect("parse");
        assert_eq!(back, session);
        assert_eq!(
            back.procedure.current_step_id(),
            session.procedure.current_step_id()
        );
        assert!(json.contains("\"state\":\"in_progress\""));
    }
}
