//! Translating between driver commands and protocol messages: which protocol command a
//! driver command sends, and what an answer means as a reply.

use std::time::Duration;

use chrono::TimeDelta;
use taratura_shared::protocol::{Answer, Command, InstrumentTime, RecorderState};

use super::command::{DriverCommand, DriverReply};
use super::error::InstrumentError;

/// The protocol command a driver command sends (first, for write coefficients). `elapsed` is
/// how long the command waited before sending, added to the time of "set time".
pub(super) fn to_protocol(
    command: &DriverCommand,
    elapsed: Duration,
) -> Result<Command, InstrumentError> {
    Ok(match *command {
        DriverCommand::SetDac { axis, code } => Command::SetDac { axis, code },
        DriverCommand::Start => Command::StartAcquisition,
        DriverCommand::Stop => Command::StopAcquisition,
        DriverCommand::ReadCoefficients => Command::ReadCoefficients2,
        DriverCommand::WriteCoefficients(block)
        | DriverCommand::ReplaceCoefficients { new: block, .. } => {
            if let Some((index, value)) = block.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(InstrumentError::InvalidArgument {
                    what: "coefficients",
                    detail: format!("value {index} of the block is {value}, not a finite number"),
                });
            }
            Command::SetCoefficients2(block)
        }
        DriverCommand::SetTime(time) => {
            let waited = TimeDelta::from_std(elapsed).unwrap_or(TimeDelta::zero());
            let at = time + waited;
            let clock = InstrumentTime::from_naive(&at.naive_utc()).map_err(|error| {
                InstrumentError::InvalidArgument {
                    what: "time",
                    detail: format!("{at}: {error}"),
                }
            })?;
            Command::SetTime(clock)
        }
        DriverCommand::ReadConfig => Command::ReadConfig,
        DriverCommand::ReadTime => Command::ReadTime,
        DriverCommand::ReadGps => Command::ReadGps,
        DriverCommand::CheckFlash => Command::CheckFlash,
        DriverCommand::SetAcquisitionMode(mode) => Command::SetAcquisitionMode(mode),
        DriverCommand::ReadRecorderStatus => Command::ReadCoefficients1,
    })
}

/// The reply an answer to `sent` gives; echoes are checked against what was sent.
pub(super) fn reply_of(sent: &Command, answer: Answer) -> Result<DriverReply, InstrumentError> {
    let command = sent.code();
    let unexpected = |detail: String| InstrumentError::UnexpectedAnswer { command, detail };
    if answer.code() != command {
        return Err(unexpected(format!("got the answer to {}", answer.code())));
    }
    Ok(match answer {
        Answer::Config { serial_number } => DriverReply::Config { serial_number },
        Answer::Time(time) => DriverReply::Time(time),
        Answer::TimeSet(echo) => {
            if let Command::SetTime(time) = sent
                && *time != echo
            {
                return Err(unexpected(format!(
                    "the clock echoed {echo}, but {time} was sent"
                )));
            }
            DriverReply::TimeSet(echo)
        }
        Answer::AcquisitionModeSet(mode) => {
            if let Command::SetAcquisitionMode(wanted) = sent
                && *wanted != mode
            {
                return Err(unexpected(format!(
                    "mode {mode:?} set, but {wanted:?} was sent"
                )));
            }
            DriverReply::AcquisitionModeSet(mode)
        }
        Answer::Coefficients1 {
            mode,
            supply_raw,
            state,
        } => DriverReply::RecorderStatus {
            mode,
            supply_v: f64::from(supply_raw) / 10.0,
            recording: state == RecorderState::Recording,
        },
        Answer::Coefficients2Set | Answer::Started => DriverReply::Done,
        Answer::Coefficients2(block) => DriverReply::Coefficients(block),
        Answer::Gps(position) => DriverReply::Gps(position),
        Answer::Flash { size_mb, free } => DriverReply::Flash { size_mb, free },
    })
}

#[cfg(test)]
mod tests {
    use chrono::{TimeZone, Utc};
    use taratura_shared::protocol::{AcquisitionMode, CommandCode};

    use super::*;

    #[test]
    fn set_time_adds_the_wait_and_drops_sub_seconds() {
        let time = Utc
            .with_ymd_and_hms(2025, 3, 14, 15, 9, 26)
            .single()
            .expect("valid date")
            + TimeDelta::milliseconds(500);
        let sent = to_protocol(&DriverCommand::SetTime(time), Duration::from_millis(1700))
            .expect("a time in 2025 is valid");
        // 26.5 s + 1.7 s = 28.2 s → 28.
        assert_eq!(
            sent,
            Command::SetTime(
                InstrumentTime::new(25, 3, 14, 15, 9, 28).expect("valid clock fields")
            )
        );
    }

    #[test]
    fn set_time_outside_the_two_digit_year_is_refused() {
        let time = Utc
            .with_ymd_and_hms(2100, 1, 1, 0, 0, 0)
            .single()
            .expect("valid date");
        let error = to_protocol(&DriverCommand::SetTime(time), Duration::ZERO)
            .expect_err("must be refused");
        assert!(
            matches!(&error, InstrumentError::InvalidArgument { what: "time", detail } if detail.contains("2100")),
            "{error}"
        );
    }

    #[test]
    fn non_finite_coefficients_are_refused_with_their_position() {
        let mut block = [1.0f32; 20];
        block[9] = f32::NAN;
        let error = to_protocol(&DriverCommand::WriteCoefficients(block), Duration::ZERO)
            .expect_err("must be refused");
        assert_eq!(
            error.to_string(),
            "invalid coefficients: value 9 of the block is NaN, not a finite number; nothing was sent"
        );
    }

    #[test]
    fn time_echo_must_match() {
        let sent = InstrumentTime::new(25, 3, 14, 15, 9, 28).expect("valid clock fields");
        let other = InstrumentTime::new(25, 3, 14, 15, 9, 29).expect("valid clock fields");
        assert_eq!(
            reply_of(&Command::SetTime(sent), Answer::TimeSet(sent)),
            Ok(DriverReply::TimeSet(sent))
        );
        let error =
            reply_of(&Command::SetTime(sent), Answer::TimeSet(other)).expect_err("must be refused");
        assert!(matches!(
            error,
            InstrumentError::UnexpectedAnswer {
                command: CommandCode::SetTime,
                ..
            }
        ));
    }

    #[test]
    fn recorder_status_is_in_volts() {
        let reply = reply_of(
            &Command::ReadCoefficients1,
            Answer::Coefficients1 {
                mode: AcquisitionMode::FlashAndPc,
                supply_raw: 124,
                state: RecorderState::Recording,
            },
        );
        assert_eq!(
            reply,
            Ok(DriverReply::RecorderStatus {
                mode: AcquisitionMode::FlashAndPc,
                supply_v: 12.4,
                recording: true
            })
        );
    }

    #[test]
    fn an_answer_to_another_command_is_refused() {
        let error = reply_of(&Command::ReadConfig, Answer::Started).expect_err("must be refused");
        assert_eq!(
            error.to_string(),
            "unexpected answer to read config (0x30): got the answer to start acquisition (0x39)"
        );
    }
}
