//! Why a command was not carried out.

use crate::instrument::InstrumentError;

#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    /// The request itself is refused (out of range, implausible, a change over 1 % not
    /// confirmed, the firmware would ignore it now): nothing was sent.
    #[error("{0}")]
    Refused(String),
    /// No instrument to talk to.
    #[error("{0}")]
    NotConnected(String),
    /// The instrument did not do what was asked (timeout, bad answer, read-back mismatch).
    #[error("{0}")]
    Instrument(String),
    #[error("internal error")]
    Internal(#[from] anyhow::Error),
}

impl From<InstrumentError> for CommandError {
    fn from(err: InstrumentError) -> Self {
        match err.root() {
            InstrumentError::NotConnected { .. } | InstrumentError::DriverStopped => {
                CommandError::NotConnected(err.to_string())
            }
            InstrumentError::NeedsRecording(_) | InstrumentError::InvalidArgument { .. } => {
                CommandError::Refused(err.to_string())
            }
            _ => CommandError::Instrument(err.to_string()),
        }
    }
}

impl From<crate::storage::StorageError> for CommandError {
    fn from(err: crate::storage::StorageError) -> Self {
        CommandError::Internal(anyhow::Error::new(err))
    }
}
