//! What callers ask the driver to do, and what it answers.

use chrono::{DateTime, Utc};
use taratura_shared::Axis;
use taratura_shared::protocol::command::COEFFICIENTS2_LEN;
use taratura_shared::protocol::{AcquisitionMode, CommandCode, GpsPosition, InstrumentTime};

/// A command for the instrument. The driver takes care of the firmware's rules (which
/// commands need acquisition running or stopped, stop → command → start, retries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriverCommand {
    /// Set an axis' compensation DAC (only while recording).
    SetDac { axis: Axis, code: i16 },
    /// Start acquisition (0x39); a no-op if it already runs.
    Start,
    /// Stop acquisition (0x38), confirmed by the frames ceasing; a no-op if stopped.
    Stop,
    /// Read the 20 coefficients (0x36), stopping acquisition around it if it runs.
    ReadCoefficients,
    /// Write the 20 coefficients (0x35), then read them back (0x36): replies with the
    /// read-back block.
    WriteCoefficients([f32; COEFFICIENTS2_LEN]),
    /// Within one stop: read the coefficients (0x36) and go on only if the instrument still
    /// holds `expected` bit for bit — the set the caller checked and backed up — then write
    /// `new` (0x35) and read it back (0x36). Replies with the read-back block; one stop/start
    /// cycle instead of two (a backup read, then the write).
    ReplaceCoefficients {
        expected: [f32; COEFFICIENTS2_LEN],
        new: [f32; COEFFICIENTS2_LEN],
    },
    /// Set the instrument clock (0x32). The time is what the clock should read when the
    /// command is issued: the time spent stopping acquisition first is added to it.
    SetTime(DateTime<Utc>),
    /// Read model and serial number (0x30).
    ReadConfig,
    /// Read the instrument clock (0x31).
    ReadTime,
    /// Read the GPS position (0x37).
    ReadGps,
    /// Read the flash card size and free space (0x3A).
    CheckFlash,
    /// Set where the instrument stores data (0x33).
    SetAcquisitionMode(AcquisitionMode),
    /// Read mode, supply voltage and menu/recording state (0x34, only while recording).
    ReadRecorderStatus,
}

impl DriverCommand {
    /// The protocol command that does it (for write coefficients: the write, 0x35).
    pub fn code(&self) -> CommandCode {
        match self {
            DriverCommand::SetDac { axis, .. } => CommandCode::set_dac(*axis),
            DriverCommand::Start => CommandCode::StartAcquisition,
            DriverCommand::Stop => CommandCode::StopAcquisition,
            DriverCommand::ReadCoefficients => CommandCode::ReadCoefficients2,
            DriverCommand::WriteCoefficients(_) | DriverCommand::ReplaceCoefficients { .. } => {
                CommandCode::SetCoefficients2
            }
            DriverCommand::SetTime(_) => CommandCode::SetTime,
            DriverCommand::ReadConfig => CommandCode::ReadConfig,
            DriverCommand::ReadTime => CommandCode::ReadTime,
            DriverCommand::ReadGps => CommandCode::ReadGps,
            DriverCommand::CheckFlash => CommandCode::CheckFlash,
            DriverCommand::SetAcquisitionMode(_) => CommandCode::SetCoefficients1,
            DriverCommand::ReadRecorderStatus => CommandCode::ReadCoefficients1,
        }
    }

    /// Short name for messages and logs.
    pub fn name(&self) -> &'static str {
        match self {
            DriverCommand::SetDac { .. } => "set DAC",
            DriverCommand::Start => "start acquisition",
            DriverCommand::Stop => "stop acquisition",
            DriverCommand::ReadCoefficients => "read coefficients",
            DriverCommand::WriteCoefficients(_) | DriverCommand::ReplaceCoefficients { .. } => {
                "write coefficients"
            }
            DriverCommand::SetTime(_) => "set time",
            DriverCommand::ReadConfig => "read config",
            DriverCommand::ReadTime => "read time",
            DriverCommand::ReadGps => "read GPS",
            DriverCommand::CheckFlash => "check FLASH",
            DriverCommand::SetAcquisitionMode(_) => "set acquisition mode",
            DriverCommand::ReadRecorderStatus => "read recorder status",
        }
    }
}

/// What a successful [`DriverCommand`] returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriverReply {
    /// Set DAC, start, stop: done (the DAC code shows in the next frames).
    Done,
    /// The coefficients block as read from the instrument (after a write: as read back).
    Coefficients([f32; COEFFICIENTS2_LEN]),
    /// The serial-number byte of the config answer, as sent.
    Config { serial_number: u8 },
    /// The instrument clock.
    Time(InstrumentTime),
    /// The time the instrument echoed after "set time" (checked equal to what was sent).
    TimeSet(InstrumentTime),
    /// The GPS position.
    Gps(GpsPosition),
    /// Flash card size in MB and free space as reported.
    Flash { size_mb: u16, free: u8 },
    /// The acquisition mode now set.
    AcquisitionModeSet(AcquisitionMode),
    /// Coefficients 1: mode, supply voltage, whether the recorder says it is recording.
    RecorderStatus {
        mode: AcquisitionMode,
        supply_v: f64,
        recording: bool,
    },
}
