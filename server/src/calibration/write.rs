//! Writing what the procedure computed — and only that — through the server's safe write
//! (backup of the instrument's set, the same-stop check that it is still that set, write,
//! read-back compared bit for bit).

use crate::history::SetOrigin;
use std::sync::Arc;

use serde_json::json;
use taratura_shared::Axis;
use taratura_shared::api::CommandOutcome;
use taratura_shared::coefficients::Coefficients;
use taratura_shared::procedure::{Event, PerAxis, Procedure, StepId};

use super::actions::{instrument_now, refusal};
use super::ops::audit;
use super::session::ActiveSession;
use crate::commands::{self, CommandError};
use crate::error::ApiError;

/// The coefficients the write step would leave in the instrument: the session's known set
/// with K1 (part 1) or K2 (part 2) replaced by what the procedure computed.
pub fn planned(procedure: &Procedure, now: &Coefficients) -> Result<Coefficients, ApiError> {
    let mut next = *now;
    match procedure.current_step_id() {
        StepId::WriteK1 => {
            let results = procedure.results();
            let in_force = procedure.k1_in_force();
            for axis in Axis::ALL {
                let k1 = results
                    .k1
                    .get(axis)
                    .as_ref()
                    .map_or(*in_force.get(axis), |r| r.k1);
                next.set_k1(axis, k1);
            }
        }
        StepId::WriteK2 { iteration } => {
            let in_force = procedure.k2_in_force();
            let round = procedure
                .k2_rounds()
                .get((iteration as usize).saturating_sub(1))
                .ok_or_else(|| ApiError::Conflict(format!("K2 round {iteration} is missing")))?;
            for axis in Axis::ALL {
                // Axes outside tolerance take K2_old·K; the others keep what they have.
                let k2 = match round.measurements.get(axis) {
                    Some(m) if !m.within_tolerance => m.k2_new,
                    _ => *in_force.get(axis),
                };
                next.set_k2(axis, k2);
            }
        }
        step => {
            return Err(ApiError::Conflict(format!(
                "the step '{step}' writes no coefficients"
            )));
        }
    }
    Ok(next)
}

/// Refuses (409) when the instrument's set is not the one the session last knew, unless the
/// operator confirmed the change.
pub async fn check_unchanged(
    session: &ActiveSession,
    confirm_changed: bool,
) -> Result<(), ApiError> {
    let record = session.record().await;
    let instrument = session.state.instrument()?;
    let Some(held) = instrument.status().coefficients else {
        return Ok(());
    };
    let known = record.coefficients_now;
    let changes = known.diff(&held);
    if changes.is_empty() || confirm_changed {
        return Ok(());
    }
    let list: Vec<String> = changes
        .iter()
        .map(|c| format!("{} {} → {}", c.key.def_name(), c.old, c.new))
        .collect();
    Err(ApiError::Conflict(format!(
        "the instrument's coefficients changed since the session read them ({}); nothing was \
         written: send \"confirm_changed\": true to write over them",
        list.join(", ")
    )))
}

/// The write step.
pub async fn write(
    session: &Arc<ActiveSession>,
    user: &str,
    confirm_changed: bool,
) -> Result<(), ApiError> {
    check_unchanged(session, confirm_changed).await?;
    let record = session.record().await;
    let step = record.procedure.current_step_id();
    // Against what the instrument holds (the same when unchanged; the operator confirmed
    // otherwise): only the procedure's coefficients change.
    let instrument = session.state.instrument()?;
    let base = instrument
        .status()
        .coefficients
        .unwrap_or(record.coefficients_now);
    let next = planned(&record.procedure, &base)?;
    session
        .progress(
            "writing (stop → check → write → read back → start)",
            0.3,
            0.0,
            0.0,
        )
        .await;
    let result = commands::coefficients::write(
        &session.state,
        instrument,
        user,
        &next,
        false,
        SetOrigin::calibration(session.id),
    )
    .await;
    let arguments = json!({"step": step, "coefficients": next});
    audit(
        session,
        user,
        "write_coefficients",
        arguments,
        result.as_ref().map(|_| ()).map_err(ToString::to_string),
    )
    .await;
    let read_back = match result {
        Ok(CommandOutcome::CoefficientsWritten { read_back, .. }) => read_back,
        // In a session a refused write conflicts with the step's state (409).
        Err(CommandError::Refused(message)) => return Err(ApiError::Conflict(message)),
        Err(other) => return Err(other.into()),
        Ok(other) => {
            return Err(ApiError::Instrument(format!(
                "the write answered {other:?} instead of the read-back"
            )));
        }
    };
    let time = instrument_now(session);
    let event = match step {
        StepId::WriteK1 => Event::K1Written {
            time,
            k1: PerAxis::from_fn(|axis| read_back.k1(axis)),
        },
        StepId::WriteK2 { .. } => Event::K2Written {
            time,
            k2: PerAxis::from_fn(|axis| read_back.k2(axis)),
        },
        step => {
            return Err(ApiError::Conflict(format!(
                "the step '{step}' writes nothing"
            )));
        }
    };
    // Acquisition stopped and started for the write: readings settle from now.
    session.mark_change(time).await;
    let applied = session
        .apply(user, time, event, None, |record| {
            record.coefficients_now = read_back
        })
        .await;
    if let Err(error) = applied {
        // The instrument holds the new set whatever the procedure says: keep knowing it.
        let message = refusal(error).to_string();
        session
            .note(
                user,
                time,
                format!("the coefficients were written and read back, but the procedure refused them: {message}"),
                |record| record.coefficients_now = read_back,
            )
            .await?;
        return Err(ApiError::Conflict(message));
    }
    Ok(())
}
