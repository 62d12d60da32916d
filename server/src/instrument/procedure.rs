//! The firmware's rules for each command: what needs acquisition running, what needs it
//! stopped (stop → command → start), retries, and confirming that stop and start took effect.

use std::time::Duration;

use taratura_shared::coefficients::CoefficientKey;
use taratura_shared::protocol::command::COEFFICIENTS2_LEN;
use taratura_shared::protocol::{Answer, Command, CommandCode, Precondition};
use tokio::io::{AsyncRead, AsyncWrite};
use tokio::time::Instant;

use super::command::{DriverCommand, DriverReply};
use super::error::{InstrumentError, Restart, Step};
use super::reply::{reply_of, to_protocol};
use super::session::{Event, Session};

/// The coefficients whose bits differ, by `.def` name, as "K2x expected 0.00009487 holds 0.000095".
fn changed_coefficients(
    expected: &[f32; COEFFICIENTS2_LEN],
    held: &[f32; COEFFICIENTS2_LEN],
) -> Vec<String> {
    expected
        .iter()
        .zip(held)
        .zip(CoefficientKey::ALL)
        .filter(|((e, h), _)| e.to_bits() != h.to_bits())
        .map(|((e, h), key)| format!("{} expected {e} holds {h}", key.def_name()))
        .collect()
}

/// Why the firmware refuses a command while stopped, and what the operator should do.
fn needs_recording(code: CommandCode) -> &'static str {
    match code {
        CommandCode::SetDacX => {
            "set DAC X is only accepted while the instrument is recording: start acquisition first"
        }
        CommandCode::SetDacY => {
            "set DAC Y is only accepted while the instrument is recording: start acquisition first"
        }
        CommandCode::SetDacZ => {
            "set DAC Z is only accepted while the instrument is recording: start acquisition first"
        }
        _ => {
            "read coefficients 1 is only accepted while the instrument is recording: start acquisition first"
        }
    }
}

impl<T> Session<'_, T>
where
    T: AsyncRead + AsyncWrite + Unpin + Send,
{
    /// Runs one driver command. `issued_at` is when the caller asked (for "set time").
    pub(super) async fn execute(
        &mut self,
        command: DriverCommand,
        issued_at: Instant,
    ) -> Result<DriverReply, InstrumentError> {
        let recording = self.published.recording();
        match command {
            DriverCommand::SetDac { axis, code } => {
                self.require_recording(CommandCode::set_dac(axis))?;
                self.send(Command::SetDac { axis, code }).await?;
                Ok(DriverReply::Done)
            }
            DriverCommand::ReadRecorderStatus => {
                self.require_recording(CommandCode::ReadCoefficients1)?;
                let answer = self.transact(Command::ReadCoefficients1).await?;
                let reply = reply_of(&Command::ReadCoefficients1, answer)?;
                if let DriverReply::RecorderStatus { mode, supply_v, .. } = reply {
                    self.published.set_recorder_status(mode, supply_v);
                }
                Ok(reply)
            }
            DriverCommand::Start if recording => Ok(DriverReply::Done),
            DriverCommand::Start => self.start().await.map(|()| DriverReply::Done),
            DriverCommand::Stop if !recording => Ok(DriverReply::Done),
            DriverCommand::Stop => self
                .stop("acquisition stopped by command")
                .await
                .map(|()| DriverReply::Done),
            other => {
                // Refuse a bad argument before stopping anything.
                to_protocol(&other, Duration::ZERO)?;
                self.with_acquisition_stopped(other, issued_at).await
            }
        }
    }

    fn require_recording(&self, code: CommandCode) -> Result<(), InstrumentError> {
        if self.published.recording() {
            Ok(())
        } else {
            Err(InstrumentError::NeedsRecording(needs_recording(code)))
        }
    }

    /// Stop (if recording) → the command's steps → start again (if it was recording), even
    /// when a step failed.
    async fn with_acquisition_stopped(
        &mut self,
        command: DriverCommand,
        issued_at: Instant,
    ) -> Result<DriverReply, InstrumentError> {
        let operation = command.name();
        let was_recording = self.published.recording();
        self.stopped_during_command = false;
        if was_recording
            && let Err(error) = self
                .stop(&format!("acquisition stopped to {operation}"))
                .await
        {
            let restart = if self.failure.is_some() {
                Restart::LinkLost
            } else {
                Restart::StillRunning
            };
            return Err(InstrumentError::StepFailed {
                operation,
                step: Step::StopAcquisition,
                source: Box::new(error),
                restart,
            });
        }
        let result = self.stopped_steps(command, issued_at).await;
        let restart_needed = was_recording || self.stopped_during_command;
        let restart_error = if restart_needed && self.failure.is_none() {
            self.start().await.err()
        } else {
            None
        };
        let restart = match (&restart_error, restart_needed) {
            (_, false) => Restart::NotNeeded,
            (Some(error), true) => Restart::Failed(error.to_string()),
            (None, true) if self.failure.is_some() => Restart::LinkLost,
            (None, true) => Restart::Restarted,
        };
        match (result, restart_error) {
            (Ok(reply), None) => Ok(reply),
            (Ok(reply), Some(error)) => Err(InstrumentError::RestartFailed {
                operation,
                reply,
                source: Box::new(error),
            }),
            (Err((step, error)), _) => Err(InstrumentError::StepFailed {
                operation,
                step,
                source: Box::new(error),
                restart,
            }),
        }
    }

    /// The steps run while acquisition is stopped.
    async fn stopped_steps(
        &mut self,
        command: DriverCommand,
        issued_at: Instant,
    ) -> Result<DriverReply, (Step, InstrumentError)> {
        // Bytes of a frame cut short by the stop can never complete: drop them so they are
        // not mistaken for the start of one in front of the answer.
        self.codec.discard(&mut self.buf);
        if let DriverCommand::ReplaceCoefficients { expected, .. } = command {
            let held = self
                .read_coefficients()
                .await
                .map_err(|error| (Step::ReadBeforeWrite, error))?;
            let changed = changed_coefficients(&expected, &held);
            if !changed.is_empty() {
                return Err((
                    Step::ReadBeforeWrite,
                    InstrumentError::CoefficientsChanged {
                        detail: changed.join(", "),
                    },
                ));
            }
        }
        let first = to_protocol(&command, issued_at.elapsed())
            .map_err(|error| (Step::Command(command.code()), error))?;
        let step = Step::Command(first.code());
        if matches!(first, Command::SetCoefficients2(_)) {
            // From here the instrument may hold the new set, whatever happens next.
            self.published.forget_coefficients();
        }
        let answer = self.transact(first).await.map_err(|error| (step, error))?;
        let reply = reply_of(&first, answer).map_err(|error| (step, error))?;
        match (command, reply) {
            (
                DriverCommand::WriteCoefficients(_) | DriverCommand::ReplaceCoefficients { .. },
                _,
            ) => {
                let block = self
                    .read_coefficients()
                    .await
                    .map_err(|error| (Step::ReadBack, error))?;
                Ok(DriverReply::Coefficients(block))
            }
            (_, DriverReply::Coefficients(block)) => {
                self.published.set_coefficients(block);
                Ok(reply)
            }
            _ => Ok(reply),
        }
    }

    async fn read_coefficients(&mut self) -> Result<[f32; COEFFICIENTS2_LEN], InstrumentError> {
        let answer = self.transact(Command::ReadCoefficients2).await?;
        match reply_of(&Command::ReadCoefficients2, answer)? {
            DriverReply::Coefficients(block) => {
                self.published.set_coefficients(block);
                Ok(block)
            }
            other => Err(InstrumentError::UnexpectedAnswer {
                command: CommandCode::ReadCoefficients2,
                detail: format!("{other:?}"),
            }),
        }
    }

    /// Sends `command` and waits for its answer, up to `attempts` times. For "start", a frame
    /// arriving counts as the answer (the `3F 39` may have been lost in noise). For commands
    /// that need acquisition stopped, frames during an attempt mean it runs again: it is
    /// stopped before the next attempt.
    async fn transact(&mut self, command: Command) -> Result<Answer, InstrumentError> {
        let code = command.code();
        let attempts = self.config.attempts.max(1);
        let mut rejected = None;
        let mut frames_during_attempt = false;
        for _ in 0..attempts {
            if frames_during_attempt && code.precondition() == Precondition::Stopped {
                self.stop(&format!("acquisition stopped again for {}", code.name()))
                    .await?;
                self.stopped_during_command = true;
                self.codec.discard(&mut self.buf);
            }
            self.codec.expect(Some(code));
            self.send(command).await?;
            let frames_before = self.frames_received();
            let deadline = Instant::now() + self.config.answer_timeout;
            while let Some(event) = self.event(Some(deadline)).await? {
                match event {
                    Event::Answer(answer) => return Ok(answer),
                    Event::Rejected(_, error) => rejected = Some(error),
                    Event::Frame if code == CommandCode::StartAcquisition => {
                        self.codec.expect(None);
                        return Ok(Answer::Started);
                    }
                    Event::Frame => {}
                }
            }
            frames_during_attempt = self.frames_received() > frames_before;
        }
        self.codec.expect(None);
        Err(match rejected {
            Some(error) => InstrumentError::BadAnswer {
                command: code,
                error,
            },
            None => InstrumentError::Timeout {
                command: code,
                attempts,
            },
        })
    }

    /// Stops acquisition and confirms it: after the line goes quiet (the frame in flight is
    /// let through), no frame may arrive for [`stop_confirm`](super::SessionConfig).
    async fn stop(&mut self, reason: &str) -> Result<(), InstrumentError> {
        let attempts = self.config.attempts.max(1);
        for _ in 0..attempts {
            self.send(Command::StopAcquisition).await?;
            let in_flight_until = Instant::now() + self.config.quiet_period;
            self.wait_quiet().await?;
            if !self
                .frame_within(self.config.stop_confirm, in_flight_until)
                .await?
            {
                self.published.stopped(reason);
                return Ok(());
            }
        }
        Err(InstrumentError::StillRecording { attempts })
    }

    /// Starts acquisition: `3F 39`, then the first frame.
    async fn start(&mut self) -> Result<(), InstrumentError> {
        let frames_before = self.frames_received();
        self.transact(Command::StartAcquisition).await?;
        self.published.started();
        if self.frames_received() > frames_before {
            return Ok(());
        }
        let wait = self.config.frames_resume_timeout;
        let deadline = Instant::now() + wait;
        while let Some(event) = self.event(Some(deadline)).await? {
            if event == Event::Frame {
                return Ok(());
            }
        }
        Err(InstrumentError::NoFramesAfterStart {
            waited_ms: u64::try_from(wait.as_millis()).unwrap_or(u64::MAX),
        })
    }

    /// Waits until no byte has arrived for the quiet period, or the quiet maximum has passed.
    async fn wait_quiet(&mut self) -> Result<(), InstrumentError> {
        let give_up = Instant::now() + self.config.quiet_max;
        loop {
            let quiet_at = self.last_byte_at + self.config.quiet_period;
            let now = Instant::now();
            if now >= quiet_at || now >= give_up {
                return Ok(());
            }
            self.event(Some(quiet_at.min(give_up))).await?;
        }
    }

    /// Whether a frame completes within `window` (frames before `ignore_until` don't count).
    async fn frame_within(
        &mut self,
        window: Duration,
        ignore_until: Instant,
    ) -> Result<bool, InstrumentError> {
        let deadline = Instant::now() + window;
        while let Some(event) = self.event(Some(deadline)).await? {
            if event == Event::Frame && Instant::now() > ignore_until {
                return Ok(true);
            }
        }
        Ok(false)
    }
}
