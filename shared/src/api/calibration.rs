//! A calibration session hosted by the server: what starts one, what an operator asks of it,
//! and the view every browser and script receives (`GET /api/calibrations/{id}` and the
//! `{"type": "calibration", …}` live message).
//!
//! The names here are a contract: scripts and other observatories' tools call them.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use crate::Axis;
use crate::coefficients::Coefficients;
use crate::lean_de::tagged_enum;
use crate::procedure::{
    Event, Outcome, PreconditionStatus, ProcedureResults, SiteDifference, Step, StepId,
};

/// Where a session stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CalibrationStatus {
    Active,
    Done,
    Aborted,
}

impl CalibrationStatus {
    pub fn name(self) -> &'static str {
        match self {
            CalibrationStatus::Active => "active",
            CalibrationStatus::Done => "done",
            CalibrationStatus::Aborted => "aborted",
        }
    }

    /// Parses [`CalibrationStatus::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "active" => Some(CalibrationStatus::Active),
            "done" => Some(CalibrationStatus::Done),
            "aborted" => Some(CalibrationStatus::Aborted),
            _ => None,
        }
    }
}

/// The instrument a session calibrates, as the instrument itself reported it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InstrumentIdentity {
    /// `"LEMI-025"`.
    pub model: String,
    /// The serial-number byte of the configuration answer (0x30).
    pub serial_number: Option<u8>,
    /// The station number in the data frames.
    pub station: Option<u8>,
    /// The serial port (or the simulator's pty) it was reached on.
    pub port: String,
}

impl InstrumentIdentity {
    /// The key under which one instrument's sessions are kept: at most one active per key.
    pub fn key(&self) -> String {
        match (self.serial_number, self.station) {
            (Some(serial), Some(station)) => format!("LEMI-025 #{serial} station {station}"),
            (Some(serial), None) => format!("LEMI-025 #{serial}"),
            (None, Some(station)) => format!("LEMI-025 station {station}"),
            (None, None) => format!("LEMI-025 on {}", self.port),
        }
    }
}

/// Partial tolerances: every key optional, the rest the report's defaults.
pub type PartialTolerances = serde_json::Map<String, serde_json::Value>;

/// `POST /api/calibrations` body; every key is optional.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartCalibration {
    #[serde(default)]
    pub note: Option<String>,
    /// Keys of [`crate::settings::Tolerances`]; a missing key keeps its default.
    #[serde(default)]
    pub tolerances: Option<PartialTolerances>,
    #[serde(default)]
    pub site_difference: Option<SiteDifference>,
    /// Axes of part 1, in order (default Z, X, Y).
    #[serde(default)]
    pub k1_axes: Option<Vec<Axis>>,
    /// Axes of part 2, in order (default X, Y, Z).
    #[serde(default)]
    pub k2_axes: Option<Vec<Axis>>,
    /// Plan part 3 (default true; it can be skipped).
    #[serde(default)]
    pub comparison: Option<bool>,
    /// Start with the storm check on recent reference data (default true).
    #[serde(default)]
    pub check_field_before_start: Option<bool>,
    /// After `done` or `abort`, put back the DAC codes the instrument had at the start
    /// (default true).
    #[serde(default)]
    pub restore_dac: Option<bool>,
    /// Plan the scalar calibration after part 2 (default: not planned): offsets, scale factors
    /// and non-orthogonality from `orientations` level positions, shown and exported, not
    /// written to the instrument.
    #[serde(default)]
    pub vector_calibration: Option<VectorCalibrationRequest>,
}

fn cube_rotations() -> usize {
    24
}

/// The `vector_calibration` key of a start body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VectorCalibrationRequest {
    /// 12, 24 (the cube rotations, the default) or 48 level positions.
    #[serde(default = "cube_rotations")]
    pub orientations: usize,
}

tagged_enum! {
    /// `POST /api/calibrations/{id}/actions` body.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "action", rename_all = "snake_case", deny_unknown_fields)]
    pub enum CalibrationAction {
        // Empty braces, not unit variants: serde ignores unknown keys beside the tag of a unit
        // variant, and `{"action": "null", "axis": "x"}` must be refused, not null the step's axis.
        /// `align`, `k2_orient`: the sensor is mounted as asked.
        Confirm {},
        /// `null`: the one-step null of the step's axis.
        Null {},
        /// `field_stability`, `null`, `reference_field`, `k2_baseline`, `k2_measure`: measure;
        /// `vector_position`: the sensor is in the named position — null every axis and measure.
        Record {},
        /// `write_k1`, `write_k2`: write what this procedure computed.
        Write {
            /// Write even though the instrument's set changed since the session read it.
            #[serde(default)]
            confirm_changed: bool,
        },
        /// `comparison`: record part 3, the day before and/or the day after compared with the
        /// reference vector magnetometer; at least one of the two.
        Compare {
            #[serde(default)]
            before: Option<ComparisonDay>,
            #[serde(default)]
            after: Option<ComparisonDay>,
            #[serde(default)]
            note: Option<String>,
        },
        /// `comparison`: leave part 3 out; `vector_position`: leave the remaining positions of the
        /// scalar calibration out (those recorded are fitted).
        Skip {},
        /// Go back to `step` and measure it again.
        Remeasure { step: StepId },
        /// Stop the session.
        Abort {
            #[serde(default)]
            reason: Option<String>,
        },
    }
}

impl CalibrationAction {
    /// The action's name, as in the JSON.
    pub fn name(&self) -> &'static str {
        match self {
            CalibrationAction::Confirm {} => "confirm",
            CalibrationAction::Null {} => "null",
            CalibrationAction::Record {} => "record",
            CalibrationAction::Write { .. } => "write",
            CalibrationAction::Compare { .. } => "compare",
            CalibrationAction::Skip {} => "skip",
            CalibrationAction::Remeasure { .. } => "remeasure",
            CalibrationAction::Abort { .. } => "abort",
        }
    }
}

/// One day of part 3: a day the server recorded (its name in `GET /api/recordings`) against
/// the reference magnetometer's IAGA-2002 file of the same day. The recording is converted at
/// the reference's cadence (1 min for 60 s or coarser, else 1 s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonDay {
    pub recording: String,
    /// The reference's IAGA-2002 text.
    pub reference_iaga: String,
    /// Which reference element is compared with which recorded one (`H`/`X`…); default:
    /// every element both have values of.
    #[serde(default)]
    pub pairs: Vec<crate::comparison::ElementPair>,
}

/// A long action in progress (a reading window, a K sequence, a write).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BusyView {
    /// `"record"`, `"null"`, `"write"`, `"confirm"`.
    pub action: String,
    /// What it is doing now, in words (e.g. "settling after DAC+ of X").
    pub phase: String,
    /// 0 … 1 over the whole action.
    pub progress: f64,
    /// Seconds of instrument time still to go (settling, window, reference data).
    pub remaining_s: f64,
    /// Seconds of settling still to wait in the current phase (0 once averaging).
    #[serde(default)]
    pub settling_remaining_s: f64,
    /// Who started it.
    pub user: String,
    pub started: DateTime<Utc>,
}

/// One entry of a session's history: an applied procedure event, or something the server did
/// or found on its own (DACs zeroed or restored, a restart, an instrument not as left).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationEventView {
    pub time: DateTime<Utc>,
    pub user: String,
    /// The shared procedure event; `null` for a server note.
    pub event: Option<Event>,
    /// What applying it did; `null` for a note.
    pub outcome: Option<Outcome>,
    /// The server's words, for notes (and for events that need explaining).
    #[serde(default)]
    pub note: Option<String>,
}

/// The session view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationView {
    pub id: i64,
    pub status: CalibrationStatus,
    pub instrument: InstrumentIdentity,
    pub operator: String,
    pub started: DateTime<Utc>,
    pub finished: Option<DateTime<Utc>>,
    pub note: Option<String>,
    pub step: Step,
    /// The current step's preconditions on the latest observation (live green/red list).
    pub checks: Vec<PreconditionStatus>,
    pub results: ProcedureResults,
    pub busy: Option<BusyView>,
    /// The last failure of an action (shown beside the button that failed), if any.
    #[serde(default)]
    pub last_error: Option<String>,
    /// The instrument's coefficients when the session started.
    pub coefficients_before: Coefficients,
    /// The instrument's coefficients as the session last knew them (after its writes).
    pub coefficients_now: Coefficients,
    /// DAC codes at the start (restored at the end when `restore_dac`).
    pub dac_at_start: [i16; 3],
    pub restore_dac: bool,
    /// The session's history, oldest first. `GET` gives all of it; a live message only the
    /// newest [`LIVE_EVENTS`] (a reference-F record holds minutes of samples, and observers on
    /// a mobile link get a view every second).
    pub events: Vec<CalibrationEventView>,
    /// How many entries the history has in all.
    #[serde(default)]
    pub events_total: usize,
    /// The IAGA code of the observatory it ran at, when known.
    #[serde(default)]
    pub observatory: Option<String>,
}

/// History entries in a live `calibration` message.
pub const LIVE_EVENTS: usize = 20;

/// One line of `GET /api/calibrations` (newest first).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSummary {
    pub id: i64,
    pub status: CalibrationStatus,
    pub instrument: InstrumentIdentity,
    pub operator: String,
    pub started: DateTime<Utc>,
    pub finished: Option<DateTime<Utc>>,
    /// The step it is at (or ended at).
    pub step: StepId,
    /// The IAGA code of the observatory it ran at, when known.
    #[serde(default)]
    pub observatory: Option<String>,
    /// The UUID it is kept under in every database it reaches (the archive's too).
    #[serde(default)]
    pub uuid: Option<String>,
    /// This server's own session (`id` is its number here), or one found in the shared
    /// archive (`id` is its number at the observatory that ran it; open it by `uuid`).
    #[serde(default)]
    pub source: super::RecordSource,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_are_tagged_by_name_and_refuse_unknown_keys() {
        let a: CalibrationAction =
            serde_json::from_str(r#"{"action":"write","confirm_changed":true}"#).expect("write");
        assert_eq!(
            a,
            CalibrationAction::Write {
                confirm_changed: true
            }
        );
        let r: CalibrationAction = serde_json::from_str(
            r#"{"action":"remeasure","step":{"step":"null","axis":"z","position":"parallel"}}"#,
        )
        .expect("remeasure");
        assert_eq!(r.name(), "remeasure");
        assert!(serde_json::from_str::<CalibrationAction>(r#"{"action":"fly"}"#).is_err());
        assert!(
            serde_json::from_str::<CalibrationAction>(r#"{"action":"null","axis":"x"}"#).is_err()
        );
        let abort: CalibrationAction =
            serde_json::from_str(r#"{"action":"abort"}"#).expect("abort");
        assert_eq!(abort, CalibrationAction::Abort { reason: None });
    }

    #[test]
    fn a_start_body_may_be_empty_and_names_every_key() {
        let s: StartCalibration = serde_json::from_str("{}").expect("empty body");
        assert_eq!(s, StartCalibration::default());
        let s: StartCalibration = serde_json::from_str(
            r#"{"note":"n","tolerances":{"k_tolerance":0.0002},"site_difference":{"delta_f_nt":1.5,"u_nt":0.2},
                "k1_axes":["z","x","y"],"k2_axes":["x"],"comparison":false,"check_field_before_start":false}"#,
        )
        .expect("full body");
        assert_eq!(s.k2_axes, Some(vec![Axis::X]));
        assert_eq!(s.vector_calibration, None);
        assert!(serde_json::from_str::<StartCalibration>(r#"{"notes":"typo"}"#).is_err());
        let s: StartCalibration =
            serde_json::from_str(r#"{"vector_calibration":{"orientations":48}}"#).expect("opt-in");
        assert_eq!(
            s.vector_calibration,
            Some(VectorCalibrationRequest { orientations: 48 })
        );
        let s: StartCalibration =
            serde_json::from_str(r#"{"vector_calibration":{}}"#).expect("default count");
        assert_eq!(s.vector_calibration.map(|v| v.orientations), Some(24));
        assert!(
            serde_json::from_str::<StartCalibration>(r#"{"vector_calibration":{"positions":24}}"#)
                .is_err()
        );
    }

    #[test]
    fn instrument_keys_use_what_the_instrument_said() {
        let id = InstrumentIdentity {
            model: "LEMI-025".into(),
            serial_number: Some(25),
            station: Some(3),
            port: "/dev/ttyUSB0".into(),
        };
        assert_eq!(id.key(), "LEMI-025 #25 station 3");
        for status in [
            CalibrationStatus::Active,
            CalibrationStatus::Done,
            CalibrationStatus::Aborted,
        ] {
            assert_eq!(CalibrationStatus::from_name(status.name()), Some(status));
        }
    }
}
