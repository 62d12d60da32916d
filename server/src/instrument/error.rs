//! Why a driver command failed, in words an operator can act on.

use taratura_shared::protocol::{AnswerError, CommandCode};
use thiserror::Error;

use super::command::DriverReply;

/// A failed [`DriverCommand`](super::DriverCommand).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InstrumentError {
    /// The port is closed or being reopened; nothing was sent.
    #[error("the instrument on {port} is not connected ({reason}); nothing was sent")]
    NotConnected { port: String, reason: String },
    /// The firmware only accepts this command while acquisition runs; nothing was sent.
    #[error("{0}")]
    NeedsRecording(&'static str),
    /// The command was sent `attempts` times without an answer.
    #[error("no answer to {command} after {attempts} attempts")]
    Timeout { command: CommandCode, attempts: u32 },
    /// Bytes came back where the answer was expected, but they are not a valid answer.
    #[error("bad answer to {command}: {error}")]
    BadAnswer {
        command: CommandCode,
        error: AnswerError,
    },
    /// The answer is valid but says something else than was asked (e.g. a different time
    /// echoed by "set time").
    #[error("unexpected answer to {command}: {detail}")]
    UnexpectedAnswer {
        command: CommandCode,
        detail: String,
    },
    /// Frames kept arriving after "stop acquisition" was sent `attempts` times.
    #[error("acquisition did not stop: frames still arrive after {attempts} stop commands")]
    StillRecording { attempts: u32 },
    /// "Start acquisition" was answered but no frame followed.
    #[error("acquisition was started but no frame arrived within {waited_ms} ms")]
    NoFramesAfterStart { waited_ms: u64 },
    /// A step of a multi-step operation failed; `restart` says what became of acquisition.
    #[error("{operation}: {step} failed: {source}{restart}")]
    StepFailed {
        operation: &'static str,
        step: Step,
        source: Box<InstrumentError>,
        restart: Restart,
    },
    /// The operation succeeded but starting acquisition again afterwards failed: the
    /// instrument is probably left stopped. `reply` is what the operation returned.
    #[error(
        "{operation} succeeded, but restarting acquisition (0x39) failed: {source}; start it by hand"
    )]
    RestartFailed {
        operation: &'static str,
        reply: DriverReply,
        source: Box<InstrumentError>,
    },
    /// An argument cannot be sent to the instrument; nothing was sent.
    #[error("invalid {what}: {detail}; nothing was sent")]
    InvalidArgument { what: &'static str, detail: String },
    /// The instrument no longer holds the set a write was checked against (changed from its
    /// own menu, or by another program): nothing was written.
    #[error(
        "the instrument's coefficients changed since they were checked ({detail}); nothing was \
         written: check the set now in the instrument and write again"
    )]
    CoefficientsChanged { detail: String },
    /// The serial line failed or closed while the command was in progress.
    #[error("the link to the instrument was lost during the command: {reason}")]
    LinkLost { reason: String },
    /// The driver task is gone (the server is shutting down).
    #[error("the instrument driver has stopped")]
    DriverStopped,
}

impl InstrumentError {
    /// Whether the instrument's coefficients are certainly unchanged by the failed command:
    /// it failed before "set coefficients 2" (0x35) was sent.
    pub fn wrote_nothing(&self) -> bool {
        match self {
            InstrumentError::StepFailed { step, .. } => {
                matches!(step, Step::StopAcquisition | Step::ReadBeforeWrite)
            }
            InstrumentError::NotConnected { .. }
            | InstrumentError::NeedsRecording(_)
            | InstrumentError::InvalidArgument { .. }
            | InstrumentError::DriverStopped => true,
            _ => false,
        }
    }

    /// The innermost error: what actually went wrong inside a [`Self::StepFailed`].
    pub fn root(&self) -> &InstrumentError {
        match self {
            InstrumentError::StepFailed { source, .. } => source.root(),
            other => other,
        }
    }
}

/// One step of an operation that needs acquisition stopped (stop → command → start).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Stopping acquisition (0x38) and waiting for the frames to cease.
    StopAcquisition,
    /// The command itself.
    Command(CommandCode),
    /// Reading the coefficients before writing, to check they are the backed-up set (0x36).
    ReadBeforeWrite,
    /// Reading the coefficients back after writing them (0x36).
    ReadBack,
}

impl std::fmt::Display for Step {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Step::StopAcquisition => f.write_str("stopping acquisition (0x38)"),
            Step::Command(code) => write!(f, "{code}"),
            Step::ReadBeforeWrite => {
                f.write_str("checking that the instrument holds the backed-up set (0x36)")
            }
            Step::ReadBack => f.write_str("reading the coefficients back (0x36)"),
        }
    }
}

/// What became of acquisition after a failed step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Restart {
    /// The instrument was not recording before, so it was left stopped.
    NotNeeded,
    /// Acquisition was still running (the stop itself failed).
    StillRunning,
    /// Acquisition was started again.
    Restarted,
    /// Starting again failed too; the instrument is probably stopped.
    Failed(String),
    /// The link was lost, so nothing more could be sent.
    LinkLost,
}

impl std::fmt::Display for Restart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Restart::NotNeeded => {
                f.write_str("; the instrument was not recording and stays stopped")
            }
            Restart::StillRunning => f.write_str("; acquisition is still running"),
            Restart::Restarted => f.write_str("; acquisition was restarted"),
            Restart::Failed(reason) => {
                write!(
                    f,
                    "; restarting acquisition failed too ({reason}): start it by hand"
                )
            }
            Restart::LinkLost => f.write_str("; the link was lost, acquisition state unknown"),
        }
    }
}
