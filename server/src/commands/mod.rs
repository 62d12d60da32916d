//! Instrument commands with the server's policy on top of the driver: range checks, the
//! one-step null from the shared math, and safe coefficient writes (backup first, plausibility
//! and the 1 % rule, write, read back, compare).
//!
//! Who may send them (operators holding control) and the audit trail are the API's job
//! (`api::instrument`); this module is what a command *does*.

pub mod coefficients;
mod error;
mod null;

use taratura_shared::api::{CommandOutcome, InstrumentCommand, InstrumentStatus};
use taratura_shared::coefficients::Coefficients;

pub use error::CommandError;

use crate::AppState;
use crate::history::{self, SetOrigin};
use crate::instrument::{DriverCommand, DriverReply, InstrumentHandle};

/// Runs one command for `user` against the instrument.
pub async fn run_command(
    state: &AppState,
    user: &str,
    command: &InstrumentCommand,
) -> Result<CommandOutcome, CommandError> {
    let instrument = state.instrument.as_ref().ok_or_else(|| {
        CommandError::NotConnected("no instrument is configured on this server".into())
    })?;
    match command {
        InstrumentCommand::SetDac { axis, code } => {
            let code = dac_code(*axis, *code)?;
            instrument
                .execute(DriverCommand::SetDac { axis: *axis, code })
                .await?;
            Ok(CommandOutcome::DacSet {
                axis: *axis,
                code: i32::from(code),
            })
        }
        InstrumentCommand::Null { axis } => null::null_axis(state, instrument, *axis).await,
        InstrumentCommand::StartAcquisition => {
            instrument.execute(DriverCommand::Start).await?;
            Ok(CommandOutcome::Started)
        }
        InstrumentCommand::StopAcquisition => {
            instrument.execute(DriverCommand::Stop).await?;
            Ok(CommandOutcome::Stopped)
        }
        InstrumentCommand::ReadCoefficients => {
            let coefficients = read_coefficients(instrument).await?;
            history::record_set(state, instrument, &coefficients, SetOrigin::read(), user).await;
            Ok(CommandOutcome::Coefficients { coefficients })
        }
        InstrumentCommand::WriteCoefficients {
            coefficients,
            allow_large_change,
            origin,
        } => {
            coefficients::write(
                state,
                instrument,
                user,
                coefficients,
                *allow_large_change,
                SetOrigin::of_write(origin.as_ref()),
            )
            .await
        }
        InstrumentCommand::SetTime => {
            let time = chrono::Utc::now();
            instrument.execute(DriverCommand::SetTime(time)).await?;
            Ok(CommandOutcome::TimeSet { time })
        }
    }
}

/// The DAC code as the instrument takes it (int16), or a refusal naming the range.
pub fn dac_code(axis: taratura_shared::Axis, code: i32) -> Result<i16, CommandError> {
    i16::try_from(code).map_err(|_| {
        CommandError::Refused(format!(
            "DAC code {code} for axis {axis} is out of range: the DAC takes −32768 … 32767"
        ))
    })
}

/// Reads the 20 coefficients (the driver stops and restarts acquisition around it).
pub async fn read_coefficients(
    instrument: &InstrumentHandle,
) -> Result<Coefficients, CommandError> {
    match instrument.execute(DriverCommand::ReadCoefficients).await? {
        DriverReply::Coefficients(block) => Ok(Coefficients::from_protocol_block(block)),
        other => Err(CommandError::Instrument(format!(
            "reading the coefficients returned {other:?} instead of the 20 values"
        ))),
    }
}

/// The name under which an instrument's snapshots are kept.
pub fn instrument_id(status: &InstrumentStatus) -> String {
    match status.station {
        Some(station) => format!("LEMI025 station {station}"),
        None => format!("LEMI025 on {}", status.port),
    }
}
