//! What a session does to the instrument, each action audited under the operator's name with
//! the session's id: DAC codes, acquisition start/stop.

use chrono::Utc;
use serde_json::json;
use taratura_shared::Axis;

use super::frames::{FrameTap, Second};
use super::session::ActiveSession;
use crate::commands::CommandError;
use crate::error::ApiError;
use crate::instrument::DriverCommand;
use crate::storage::NewAuditEntry;

/// Writes an audit entry for something the session did on the instrument.
pub async fn audit(
    session: &ActiveSession,
    user: &str,
    command: &str,
    arguments: serde_json::Value,
    outcome: Result<(), String>,
) {
    let mut arguments = arguments;
    if let Some(map) = arguments.as_object_mut() {
        map.insert("calibration".into(), json!(session.id));
    }
    let entry = NewAuditEntry {
        time: Utc::now(),
        user: user.to_string(),
        command: command.to_string(),
        arguments,
        ok: outcome.is_ok(),
        outcome: outcome.err().unwrap_or_else(|| "ok".to_string()),
    };
    if let Err(error) = session.state.storage.append_audit(entry).await {
        tracing::error!(%error, session = session.id, "cannot audit a calibration command");
    }
}

/// Sends one driver command, audited.
pub async fn execute(
    session: &ActiveSession,
    user: &str,
    command: DriverCommand,
    arguments: serde_json::Value,
) -> Result<(), ApiError> {
    let instrument = session.state.instrument()?;
    let result = instrument
        .execute(command)
        .await
        .map(|_| ())
        .map_err(|e| ApiError::from(CommandError::from(e)));
    let name = match command {
        DriverCommand::SetDac { .. } => "set_dac",
        DriverCommand::Start => "start_acquisition",
        DriverCommand::Stop => "stop_acquisition",
        _ => command.name(),
    };
    audit(
        session,
        user,
        name,
        arguments,
        result.as_ref().map(|_| ()).map_err(ToString::to_string),
    )
    .await;
    result
}

/// Sets the DAC codes of `target` (None: leave that axis), waits until the frames show all of
/// them and marks that frame's time as the change a reading must settle after. Returns that
/// frame. `why` goes to the audit trail.
pub async fn set_dacs(
    session: &ActiveSession,
    tap: &mut FrameTap,
    user: &str,
    target: [Option<i16>; 3],
    why: &str,
) -> Result<Second, ApiError> {
    let now = tap.next().await.map_err(stream_error)?;
    let mut wanted = now.dac;
    let mut changed = false;
    for axis in Axis::ALL {
        let Some(code) = target[axis.index()] else {
            continue;
        };
        wanted[axis.index()] = code;
        if now.dac[axis.index()] == code {
            continue;
        }
        changed = true;
        execute(
            session,
            user,
            DriverCommand::SetDac { axis, code },
            json!({"axis": axis, "code": code, "why": why}),
        )
        .await?;
    }
    if !changed {
        return Ok(now);
    }
    let applied = tap.until_dac(wanted).await.map_err(stream_error)?;
    session.mark_change(applied.time).await;
    Ok(applied)
}

pub fn stream_error(error: super::frames::StreamError) -> ApiError {
    ApiError::Unavailable(error.to_string())
}

/// Codes in words, for notes: `X 0, Y 0, Z −21970`.
pub fn dac_words(dac: [i16; 3]) -> String {
    Axis::ALL
        .iter()
        .map(|a| format!("{a} {}", dac[a.index()]))
        .collect::<Vec<_>>()
        .join(", ")
}
