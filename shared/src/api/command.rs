//! Commands that change or query the instrument (operator only), and their outcomes.

use serde::{Deserialize, Serialize};

use crate::Axis;
use crate::coefficients::{CoefficientChange, Coefficients};
use crate::lean_de::tagged_enum;

tagged_enum! {
    /// `POST /api/instrument/commands` body.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "command", rename_all = "snake_case")]
    pub enum InstrumentCommand {
        /// Set one axis' compensation DAC code (only while recording, per the firmware).
        SetDac {
            axis: Axis,
            code: i32,
        },
        /// One-step null: set the DAC code that brings the axis' current reading to zero, computed
        /// with the instrument's K1 by the shared math.
        Null {
            axis: Axis,
        },
        StartAcquisition,
        StopAcquisition,
        /// Read the 20 coefficients (stop → read → start).
        ReadCoefficients,
        /// Write the 20 coefficients: the current set is saved first, then written, read back and
        /// compared. Values outside plausible bounds, or a change of more than 1 % in any
        /// coefficient, are refused unless `allow_large_change` is true.
        WriteCoefficients {
            coefficients: Coefficients,
            #[serde(default)]
            allow_large_change: bool,
            /// Where the set comes from, for the instrument's history: a `.def` import (the
            /// default), an edit, or a backup restored.
            #[serde(default)]
            origin: Option<crate::api::WriteOrigin>,
        },
        /// Set the instrument's clock from the server's (stop → set → start).
        SetTime,
    }
}

impl InstrumentCommand {
    /// Short name for logs and the audit trail.
    pub fn name(&self) -> &'static str {
        match self {
            InstrumentCommand::SetDac { .. } => "set_dac",
            InstrumentCommand::Null { .. } => "null",
            InstrumentCommand::StartAcquisition => "start_acquisition",
            InstrumentCommand::StopAcquisition => "stop_acquisition",
            InstrumentCommand::ReadCoefficients => "read_coefficients",
            InstrumentCommand::WriteCoefficients { .. } => "write_coefficients",
            InstrumentCommand::SetTime => "set_time",
        }
    }
}

/// A command with an optional note for the audit trail.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(not(feature = "lean-decode"), derive(Deserialize))]
pub struct CommandRequest {
    #[serde(flatten)]
    pub command: InstrumentCommand,
    #[serde(default)]
    pub note: Option<String>,
}

/// The browser's decoder (see `crate::lean_de`): the command and the note each decoded from the
/// object's text, instead of through serde's Content buffer, which `flatten` needs.
#[cfg(feature = "lean-decode")]
impl<'de> Deserialize<'de> for CommandRequest {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Note {
            #[serde(default)]
            note: Option<String>,
        }
        let raw = Box::<serde_json::value::RawValue>::deserialize(deserializer)?;
        let decode = || -> serde_json::Result<CommandRequest> {
            let Note { note } = crate::lean_de::from_str(raw.get())?;
            Ok(CommandRequest {
                command: crate::lean_de::from_str(raw.get())?,
                note,
            })
        };
        decode().map_err(serde::de::Error::custom)
    }
}

tagged_enum! {
    /// What a command did.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "outcome", rename_all = "snake_case")]
    pub enum CommandOutcome {
        DacSet {
            axis: Axis,
            code: i32,
        },
        Nulled {
            axis: Axis,
            from_code: i32,
            to_code: i32,
            reading_before_nt: f64,
            k1: f64,
        },
        Started,
        Stopped,
        Coefficients {
            coefficients: Coefficients,
        },
        /// Written and verified by read-back; `backup_id` names the snapshot taken before.
        CoefficientsWritten {
            backup_id: i64,
            changes: Vec<CoefficientChange>,
            read_back: Coefficients,
        },
        TimeSet {
            time: chrono::DateTime<chrono::Utc>,
        },
    }
}
