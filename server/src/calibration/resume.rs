//! After a restart — a crash included — the active sessions come back where their records
//! left them. The instrument is checked against what the session last set (DAC codes,
//! acquisition, coefficients) and told again what the step needs; a measurement that was
//! running starts again from its beginning (it had applied nothing).

use std::sync::Arc;

use taratura_shared::api::{BusyView, CalibrationAction, InstrumentStatus};

use super::actions::{self, Long, instrument_now};
use super::ops::dac_words;
use super::session::ActiveSession;
use crate::AppState;

/// Loads the active sessions and resumes each in a task of its own.
pub async fn resume_all(state: &Arc<AppState>) -> anyhow::Result<usize> {
    let stored = state.storage.active_calibrations().await?;
    let count = stored.len();
    for stored in stored {
        let session = ActiveSession::new(state.clone(), stored);
        // Busy from the first request on: nothing may act on the session before it has
        // checked the instrument, and a client sees that it is being resumed.
        session.set_busy(Some(BusyView {
            action: "resume".into(),
            phase: "waiting for the instrument after the restart".into(),
            progress: 0.0,
            remaining_s: 0.0,
            settling_remaining_s: 0.0,
            user: session.record().await.operator,
            started: chrono::Utc::now(),
        }));
        state.calibrations.insert(session.clone());
        super::session::spawn_ticker(session.clone());
        tracing::info!(session = session.id, "resuming a calibration session");
        tokio::spawn(async move {
            let resumed = resume(&session).await;
            if session.busy().is_some_and(|b| b.action == "resume") {
                session.set_busy(None);
            }
            if let Err(error) = resumed {
                tracing::error!(session = session.id, %error, "cannot resume the session");
                session
                    .set_last_error(Some(format!("resuming after the restart failed: {error}")))
                    .await;
                session.publish().await;
            }
        });
    }
    Ok(count)
}

/// Waits for the instrument to stream with known coefficients (the server reads them at
/// start), then compares and resumes.
async fn resume(session: &Arc<ActiveSession>) -> anyhow::Result<()> {
    let instrument = session.state.instrument()?.clone();
    let mut status = instrument.status_changes();
    let ready = |s: &InstrumentStatus| s.recording && s.coefficients.is_some();
    let record = session.record().await;
    let mut started_acquisition = false;
    loop {
        let now = status.borrow_and_update().clone();
        if ready(&now) {
            break;
        }
        // Connected but not streaming: acquisition was stopped while the server was down
        // (or by the crash in the middle of a write's stop/start). The session needs it.
        if !started_acquisition
            && !now.recording
            && matches!(now.link, taratura_shared::api::LinkState::Connected { .. })
        {
            tokio::time::sleep(std::time::Duration::from_secs(3)).await;
            if !instrument.status().recording {
                started_acquisition = true;
                let result = super::ops::execute(
                    session,
                    &record.operator,
                    crate::instrument::DriverCommand::Start,
                    serde_json::json!({"why": "resume after a restart"}),
                )
                .await;
                let text = match &result {
                    Ok(()) => "acquisition was stopped when the session resumed: started again"
                        .to_string(),
                    Err(e) => format!(
                        "acquisition was stopped when the session resumed, and starting it failed: {e}"
                    ),
                };
                session
                    .note(&record.operator, chrono::Utc::now(), text, |_| {})
                    .await?;
                // The server's start-up read of the coefficients waits for the stream too.
            }
            continue;
        }
        status.changed().await?;
    }
    let step = record.procedure.current_step_id();
    let user = record
        .pending
        .as_ref()
        .map_or(record.operator.clone(), |p| p.user.clone());
    let now = instrument.status();
    let mut notes = vec![format!(
        "the server restarted; the session resumes at '{step}' with every completed step"
    )];
    if let Some(held) = now.coefficients {
        let changes = record.coefficients_now.diff(&held);
        if !changes.is_empty() {
            let list: Vec<String> = changes
                .iter()
                .map(|c| format!("{} {} → {}", c.key.def_name(), c.old, c.new))
                .collect();
            notes.push(format!(
                "the instrument's coefficients are not those the session left ({}): a write \
                 will ask for confirm_changed",
                list.join(", ")
            ));
        }
    }
    if let (Some(expected), Some(dac)) = (record.expected_dac, now.dac)
        && expected != dac
    {
        notes.push(format!(
            "the instrument's DAC codes are {}, the session left {}: the step's codes are set again",
            dac_words(dac),
            dac_words(expected)
        ));
    }
    let time = instrument_now(session);
    for note in notes {
        session.note(&user, time, note, |_| {}).await?;
    }
    actions::prepare(session, &user).await?;
    if let Some(pending) = record.pending {
        let name = pending.action.name();
        let long = match pending.action {
            CalibrationAction::Record {} => Long::Record,
            CalibrationAction::Null {} => Long::Null,
            CalibrationAction::Confirm {} => match step {
                taratura_shared::procedure::StepId::Align { .. } => Long::Align,
                _ => Long::Orient,
            },
            CalibrationAction::Write { confirm_changed } => Long::Write { confirm_changed },
            other => {
                tracing::warn!(
                    action = other.name(),
                    "a pending action that cannot be resumed"
                );
                return Ok(());
            }
        };
        session
            .note(
                &pending.user,
                instrument_now(session),
                format!(
                    "the {name} that was running when the server stopped starts again from its \
                     beginning"
                ),
                |_| {},
            )
            .await?;
        // Takes over the busy state from the resume.
        actions::spawn(session, &pending.user, long).await?;
    } else {
        session.set_busy(None);
        session.publish().await;
    }
    Ok(())
}
