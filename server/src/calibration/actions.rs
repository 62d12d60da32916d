//! What the operator asks of a session, checked against the current step before anything is
//! sent to the instrument. Short actions are done before the answer; long ones (a reading
//! window, a K sequence, a write) answer at once and run on, their progress in `busy`.

use std::sync::Arc;

use chrono::{DateTime, Utc};
use taratura_shared::api::{BusyView, CalibrationAction, CalibrationStatus};
use taratura_shared::procedure::{
    Confirmation, Event, Precondition, PreconditionStatus, ProcedureError, StepId,
};

use super::frames::observation_of;
use super::measure;
use super::ops::{dac_words, set_dacs, stream_error};
use super::session::{ActiveSession, ApplyError};
use super::write;
use crate::error::ApiError;
use crate::storage::PendingAction;

/// How an accepted action went on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accepted {
    /// Done before answering (200).
    Done,
    /// Running on (202); see `busy`.
    Running,
}

/// The long actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Long {
    Record,
    Null,
    /// A part-1 confirmation that first waits for a DAC change to settle.
    Align,
    Orient,
    Write {
        confirm_changed: bool,
    },
    /// Setting what the current step needs (other DACs to 0, …): after an event, a start or a
    /// restart.
    Prepare,
    /// Putting back the DAC codes of the start, after done or abort.
    Restore,
}

impl Long {
    fn name(self) -> &'static str {
        match self {
            Long::Record => "record",
            Long::Null => "null",
            Long::Align | Long::Orient => "confirm",
            Long::Write { .. } => "write",
            Long::Prepare => "prepare",
            Long::Restore => "restore",
        }
    }

    /// The action to start again after a restart, for those that must not be lost.
    fn pending(self) -> Option<CalibrationAction> {
        match self {
            Long::Record => Some(CalibrationAction::Record {}),
            Long::Null => Some(CalibrationAction::Null {}),
            Long::Align | Long::Orient => Some(CalibrationAction::Confirm {}),
            Long::Write { confirm_changed } => Some(CalibrationAction::Write { confirm_changed }),
            Long::Prepare | Long::Restore => None,
        }
    }
}

/// The time of the newest frame (instrument time), or the server's clock without one.
pub fn instrument_now(session: &ActiveSession) -> DateTime<Utc> {
    session
        .state
        .latest_frame()
        .and_then(|f| observation_of(&f))
        .map_or_else(Utc::now, |o| o.time)
}

/// What the refusal of a procedure event says: the step and the failed checks.
pub fn refusal(error: ApplyError) -> ApiError {
    match error {
        ApplyError::Procedure(e) => ApiError::Conflict(e.to_string()),
        ApplyError::Storage(e) => e.into(),
    }
}

/// Runs `action` for `user` (an operator holding control: the API checks).
pub async fn act(
    session: &Arc<ActiveSession>,
    user: &str,
    action: CalibrationAction,
) -> Result<Accepted, ApiError> {
    let record = session.record().await;
    if record.status != CalibrationStatus::Active {
        return Err(ApiError::Conflict(format!(
            "calibration session {} is {}: it takes no more actions",
            session.id,
            record.status.name()
        )));
    }
    if let CalibrationAction::Abort { reason } = action {
        return abort(session, user, reason).await;
    }
    if let Some(busy) = session.busy() {
        return Err(ApiError::Conflict(format!(
            "calibration session {} is busy: {} ({}); wait for it to finish, or abort",
            session.id, busy.action, busy.phase
        )));
    }
    let step = record.procedure.current_step_id();
    let time = instrument_now(session);
    match (&action, step) {
        (CalibrationAction::Confirm {}, StepId::Align { .. }) => {
            // The sensor has just been turned: check on a frame that came after the request.
            let instrument = session.state.instrument()?;
            let mut tap = super::frames::FrameTap::new(instrument);
            let fresh = tap.next().await.map_err(stream_error)?.observation();
            check_on(&record.procedure, step, &fresh)?;
            // A DAC change (the other axes just set to 0) must settle before the transverse
            // readings say anything about the mounting.
            let settling = record.procedure.config().tolerances.settling_s;
            let settled = session
                .last_change()
                .await
                .is_none_or(|c| c + super::measure::seconds(settling) <= time);
            if settled {
                confirm_alignment(session, user).await?;
                after_change(session, user).await;
                Ok(Accepted::Done)
            } else {
                spawn(session, user, Long::Align).await?;
                Ok(Accepted::Running)
            }
        }
        (CalibrationAction::Confirm {}, StepId::K2Orient) => {
            spawn(session, user, Long::Orient).await?;
            Ok(Accepted::Running)
        }
        (CalibrationAction::Null {}, StepId::Null { .. }) => {
            spawn(session, user, Long::Null).await?;
            Ok(Accepted::Running)
        }
        (
            CalibrationAction::Record {},
            StepId::FieldStability
            | StepId::Null { .. }
            | StepId::ReferenceField { .. }
            | StepId::K2Baseline { .. }
            | StepId::K2Measure { .. }
            | StepId::VectorPosition { .. },
        ) => {
            precheck(session, &record.procedure, step)?;
            spawn(session, user, Long::Record).await?;
            Ok(Accepted::Running)
        }
        (
            CalibrationAction::Write { confirm_changed },
            StepId::WriteK1 | StepId::WriteK2 { .. },
        ) => {
            write::check_unchanged(session, *confirm_changed).await?;
            spawn(
                session,
                user,
                Long::Write {
                    confirm_changed: *confirm_changed,
                },
            )
            .await?;
            Ok(Accepted::Running)
        }
        (
            CalibrationAction::Compare {
                before,
                after,
                note,
            },
            StepId::Comparison,
        ) => {
            if before.is_none() && after.is_none() {
                return Err(ApiError::BadRequest(
                    "compare needs the day before, the day after, or both".into(),
                ));
            }
            let before = match before {
                Some(day) => Some(Box::new(
                    super::compare::compare_day(&session.state, "the day before", day).await?,
                )),
                None => None,
            };
            let after = match after {
                Some(day) => Some(Box::new(
                    super::compare::compare_day(&session.state, "the day after", day).await?,
                )),
                None => None,
            };
            let reports: Vec<&taratura_shared::comparison::ComparisonReport> = before
                .iter()
                .chain(after.iter())
                .map(|b| b.as_ref())
                .collect();
            let Some((start, end)) = super::compare::interval(&reports) else {
                return Err(ApiError::BadRequest(
                    "the compared days cover no interval".into(),
                ));
            };
            let event = Event::ComparisonRecorded {
                start,
                end,
                note: note.clone().unwrap_or_default(),
                before,
                after,
            };
            session
                .apply(user, time, event, None, |_| {})
                .await
                .map_err(refusal)?;
            after_change(session, user).await;
            Ok(Accepted::Done)
        }
        (CalibrationAction::Skip {}, StepId::VectorPosition { .. }) => {
            session
                .apply(user, time, Event::SkipVector, None, |_| {})
                .await
                .map_err(refusal)?;
            after_change(session, user).await;
            Ok(Accepted::Done)
        }
        (CalibrationAction::Skip {}, StepId::Comparison) => {
            session
                .apply(user, time, Event::SkipComparison, None, |_| {})
                .await
                .map_err(refusal)?;
            after_change(session, user).await;
            Ok(Accepted::Done)
        }
        (CalibrationAction::Remeasure { step: target }, _) => {
            session
                .apply(user, time, Event::Remeasure { step: *target }, None, |_| {})
                .await
                .map_err(refusal)?;
            after_change(session, user).await;
            Ok(Accepted::Done)
        }
        (action, step) => Err(ApiError::Conflict(format!(
            "the step '{step}' does not take '{}': it takes {}",
            action.name(),
            takes(step)
        ))),
    }
}

/// The actions a step takes, in words.
fn takes(step: StepId) -> &'static str {
    match step {
        StepId::FieldStability | StepId::ReferenceField { .. } => "record",
        StepId::Align { .. } | StepId::K2Orient => "confirm",
        StepId::Null { .. } => "null and record",
        StepId::K2Baseline { .. } | StepId::K2Measure { .. } => "record",
        StepId::WriteK1 | StepId::WriteK2 { .. } => "write",
        StepId::VectorPosition { .. } => "record or skip",
        StepId::Comparison => "compare or skip",
        StepId::Done | StepId::Aborted => "nothing more",
    }
}

/// The step's live checks on the newest frame, except the one the action itself will
/// satisfy or judge on its own window (a null's reading is judged on the settled window).
fn precheck(
    session: &ActiveSession,
    procedure: &taratura_shared::procedure::Procedure,
    step: StepId,
) -> Result<(), ApiError> {
    let Some(observation) = session
        .state
        .latest_frame()
        .and_then(|f| observation_of(&f))
    else {
        return Err(ApiError::Unavailable(
            "no frame from the instrument yet: nothing to measure".into(),
        ));
    };
    check_on(procedure, step, &observation)
}

/// The step's live checks on `observation`, but for the null reading (judged on its window).
fn check_on(
    procedure: &taratura_shared::procedure::Procedure,
    step: StepId,
    observation: &taratura_shared::procedure::Observation,
) -> Result<(), ApiError> {
    let failed: Vec<PreconditionStatus> = procedure
        .check(observation)
        .into_iter()
        .filter(|s| !s.ok)
        .filter(|s| !matches!(s.precondition, Precondition::NullReading { .. }))
        .collect();
    if failed.is_empty() {
        return Ok(());
    }
    Err(ApiError::Conflict(
        ProcedureError::PreconditionFailed { step, failed }.to_string(),
    ))
}

/// Confirms a part-1 mounting on a fresh frame: the sensor may have just been turned.
async fn confirm_alignment(session: &Arc<ActiveSession>, user: &str) -> Result<(), ApiError> {
    let StepId::Align { axis, position } = session.record().await.procedure.current_step_id()
    else {
        return Err(ApiError::Conflict("the step is no alignment".into()));
    };
    let instrument = session.state.instrument()?;
    let mut tap = super::frames::FrameTap::new(instrument);
    let fresh = tap.next().await.map_err(stream_error)?;
    let observation = fresh.observation();
    let mut probe = session.record().await.procedure;
    probe
        .apply(Event::Observation(observation))
        .map_err(|e| ApiError::Conflict(e.to_string()))?;
    let confirm = Event::Confirm {
        confirmation: Confirmation::SensorAligned { axis, position },
        time: observation.time,
    };
    // The observation goes in first (the procedure checks the confirmation against it); both
    // are in the procedure JSON stored with the confirmation.
    probe
        .apply(confirm.clone())
        .map_err(|e| ApiError::Conflict(e.to_string()))?;
    session
        .apply(
            user,
            observation.time,
            Event::Observation(observation),
            None,
            |_| {},
        )
        .await
        .map_err(refusal)?;
    session
        .apply(user, observation.time, confirm, None, |_| {})
        .await
        .map_err(refusal)?;
    // The sensor was turned for this: readings settle from now.
    session.mark_change(observation.time).await;
    Ok(())
}

async fn abort(
    session: &Arc<ActiveSession>,
    user: &str,
    reason: Option<String>,
) -> Result<Accepted, ApiError> {
    let task = session
        .task
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .take();
    if let Some(task) = task {
        task.abort();
    }
    let busy = session.busy();
    session.set_busy(None);
    let reason = reason.unwrap_or_else(|| "aborted by the operator".to_string());
    let note = busy.map(|b| format!("{} ({}) was cut short by the abort", b.action, b.phase));
    let time = instrument_now(session);
    session
        .apply(
            user,
            time,
            Event::Abort {
                time,
                reason: reason.clone(),
            },
            note,
            |record| record.pending = None,
        )
        .await
        .map_err(refusal)?;
    tracing::info!(session = session.id, user, %reason, "calibration aborted");
    after_change(session, user).await;
    Ok(Accepted::Done)
}

/// After the step changed: set what the new step needs, or restore the DACs at the end.
/// (Boxed: a long action ends by calling this, which may start the next one.)
pub fn after_change<'a>(
    session: &'a Arc<ActiveSession>,
    user: &'a str,
) -> futures::future::BoxFuture<'a, ()> {
    Box::pin(async move {
        let record = session.record().await;
        let long = match record.status {
            CalibrationStatus::Active => match record.procedure.current_step_id() {
                StepId::Align { .. } | StepId::Null { .. } | StepId::K2Measure { .. } => {
                    Long::Prepare
                }
                _ => return,
            },
            _ => {
                session.state.calibrations.remove(session.id);
                // Ended: whole, on its way to the archive.
                crate::archive::outbox::enqueue_session(&session.state, session.id).await;
                Long::Restore
            }
        };
        if let Err(error) = spawn(session, user, long).await {
            tracing::warn!(session = session.id, %error, "cannot prepare the step");
        }
    })
}

/// Starts a long action: marks it busy (and, for those that must survive a crash, pending on
/// disk) before answering, then runs it in a task of its own.
pub async fn spawn(session: &Arc<ActiveSession>, user: &str, long: Long) -> Result<(), ApiError> {
    let now = Utc::now();
    if let Some(action) = long.pending() {
        let pending = PendingAction {
            action,
            user: user.to_string(),
            started: now,
        };
        session
            .update(|record| record.pending = Some(pending))
            .await?;
    }
    session.set_busy(Some(BusyView {
        action: long.name().to_string(),
        phase: "starting".into(),
        progress: 0.0,
        remaining_s: 0.0,
        settling_remaining_s: 0.0,
        user: user.to_string(),
        started: now,
    }));
    session.set_last_error(None).await;
    session.publish().await;
    let task_session = session.clone();
    let user = user.to_string();
    let handle = tokio::spawn(async move {
        let session = task_session;
        let result = run(&session, &user, long).await;
        let failed = result.as_ref().err().map(ToString::to_string);
        if let Some(message) = &failed {
            tracing::info!(session = session.id, action = long.name(), %message, "calibration action failed");
        }
        super::ops::audit(
            &session,
            &user,
            &format!("calibration {} finished", long.name()),
            serde_json::json!({}),
            result.as_ref().map(|_| ()).map_err(ToString::to_string),
        )
        .await;
        // The error is in place before the session stops looking busy: whoever sees it idle
        // sees how the action ended.
        session.set_last_error(failed).await;
        if long.pending().is_some()
            && let Err(error) = session.update(|record| record.pending = None).await
        {
            tracing::error!(session = session.id, %error, "cannot clear the pending action");
        }
        // The next step's preparation starts while this action still shows as busy, so no
        // client sees an idle moment in between and acts too early.
        if result.is_ok() && !matches!(long, Long::Prepare | Long::Restore | Long::Null) {
            after_change(&session, &user).await;
        }
        if session
            .busy()
            .is_some_and(|b| b.action == long.name() && b.started == now)
        {
            session.set_busy(None);
        }
        session.publish().await;
    });
    *session
        .task
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(handle);
    Ok(())
}

async fn run(session: &Arc<ActiveSession>, user: &str, long: Long) -> Result<(), ApiError> {
    match long {
        Long::Record => measure::record(session, user).await,
        Long::Null => measure::null(session, user).await,
        Long::Align => {
            measure::settle(session).await?;
            confirm_alignment(session, user).await
        }
        Long::Orient => measure::orient(session, user).await,
        Long::Write { confirm_changed } => write::write(session, user, confirm_changed).await,
        Long::Prepare => prepare(session, user).await,
        Long::Restore => restore(session, user).await,
    }
}

/// Sets the DAC codes the current step needs: in part 1 the two other axes at 0 (the report's
/// precondition) and, on a null step, the code the session last set; in a K measurement every
/// axis at its DAC0. Says so in the session's history when it changed anything.
pub async fn prepare(session: &Arc<ActiveSession>, user: &str) -> Result<(), ApiError> {
    let record = session.record().await;
    let step = record.procedure.current_step_id();
    let mut target = [None; 3];
    let why = match step {
        StepId::Align { axis, .. } | StepId::Null { axis, .. } => {
            for other in axis.transverse() {
                target[other.index()] = Some(0);
            }
            if let (StepId::Null { .. }, Some(expected)) = (step, record.expected_dac) {
                target[axis.index()] = Some(expected[axis.index()]);
            }
            format!("part 1 of {axis}: the other two DACs at 0 (the report's precondition)")
        }
        StepId::K2Measure { iteration, .. } => {
            let Some(dac0) = record
                .procedure
                .k2_rounds()
                .get((iteration as usize).saturating_sub(1))
                .and_then(|r| r.baseline.as_ref())
                .map(|b| b.dac0)
            else {
                return Ok(());
            };
            for (slot, code) in target.iter_mut().zip(dac0) {
                *slot = i16::try_from(code).ok();
            }
            format!("K2 round {iteration}: every axis at its DAC0")
        }
        _ => return Ok(()),
    };
    let instrument = session.state.instrument()?;
    let mut tap = super::frames::FrameTap::new(instrument);
    let before = tap.next().await.map_err(stream_error)?.dac;
    session
        .progress("setting the DAC codes", 0.5, 0.0, 0.0)
        .await;
    let after = set_dacs(session, &mut tap, user, target, &why).await?.dac;
    if after != before {
        let time = instrument_now(session);
        session
            .note(
                user,
                time,
                format!(
                    "{why}: DAC codes {} → {}",
                    dac_words(before),
                    dac_words(after)
                ),
                |record| record.expected_dac = Some(after),
            )
            .await?;
    }
    Ok(())
}

/// After done or abort: the DAC codes of the start back, unless the operator chose otherwise.
async fn restore(session: &Arc<ActiveSession>, user: &str) -> Result<(), ApiError> {
    let record = session.record().await;
    let time = instrument_now(session);
    if !record.restore_dac {
        session
            .note(
                user,
                time,
                "DAC codes left as they are (the session was started with restore_dac false)"
                    .into(),
                |_| {},
            )
            .await?;
        return Ok(());
    }
    let instrument = session.state.instrument()?;
    let mut tap = super::frames::FrameTap::new(instrument);
    let target = record.dac_at_start.map(Some);
    let after = set_dacs(
        session,
        &mut tap,
        user,
        target,
        "restore the DAC codes of the start",
    )
    .await?
    .dac;
    session
        .note(
            user,
            instrument_now(session),
            format!(
                "DAC codes restored to those of the start: {}",
                dac_words(after)
            ),
            |record| record.expected_dac = Some(after),
        )
        .await?;
    Ok(())
}
