//! Commands from the PC to the instrument: `0x3D`, the command code, then the payload.
//!
//! Where the protocol sheet shows `XX XX` (don't care) the encoder sends `00 00`. Commands whose
//! row shows no payload are sent as the two bytes `3D code` alone.

use thiserror::Error;

use super::frame::AcquisitionMode;
use super::time::{DateOrder, InstrumentTime, TimeError};
use crate::Axis;

/// First byte of every command.
pub const COMMAND_START: u8 = 0x3D;
/// First byte of every answer.
pub const ANSWER_START: u8 = 0x3F;
/// Number of float32 in the coefficients-2 block (commands 0x35 and 0x36).
pub const COEFFICIENTS2_LEN: usize = 20;

/// Names of the coefficients-2 block in protocol order (the `.def` file calls positions 3–8
/// Ax2 Ay2 Az2 Kxy Kyz Kxz; whether they are the same quantities is to be confirmed).
pub const COEFFICIENTS2_NAMES: [&str; COEFFICIENTS2_LEN] = [
    "Ax1", "Ay1", "Az1", "Beta", "Gamma", "Xi", "Exy", "Eyz", "Exz", "K1x", "K1y", "K1z", "K2x",
    "K2y", "K2z", "KTF", "KTE", "KTF0", "KTE0", "KVBAT",
];

/// The command codes of the protocol sheet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CommandCode {
    /// Read the configuration (model and serial number).
    ReadConfig = 0x30,
    /// Read the instrument clock.
    ReadTime = 0x31,
    /// Set the instrument clock.
    SetTime = 0x32,
    /// Set coefficients 1: the acquisition mode.
    SetCoefficients1 = 0x33,
    /// Read coefficients 1: mode, supply voltage, menu/recording.
    ReadCoefficients1 = 0x34,
    /// Set coefficients 2: the 20-float block.
    SetCoefficients2 = 0x35,
    /// Read coefficients 2: the 20-float block.
    ReadCoefficients2 = 0x36,
    /// Read the GPS position.
    ReadGps = 0x37,
    /// Stop acquisition (no answer).
    StopAcquisition = 0x38,
    /// Start acquisition.
    StartAcquisition = 0x39,
    /// Check the flash card: size and free space.
    CheckFlash = 0x3A,
    /// Set the X compensation DAC (no answer).
    SetDacX = 0x3D,
    /// Set the Y compensation DAC (no answer).
    SetDacY = 0x3E,
    /// Set the Z compensation DAC (no answer).
    SetDacZ = 0x3F,
}

/// The instrument state a command needs (firmware precondition).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Precondition {
    /// Acquisition stopped (the instrument in its menu).
    Stopped,
    /// Acquisition running (frames streaming).
    Recording,
}

impl CommandCode {
    /// Every code, in code order.
    pub const ALL: [CommandCode; 14] = [
        CommandCode::ReadConfig,
        CommandCode::ReadTime,
        CommandCode::SetTime,
        CommandCode::SetCoefficients1,
        CommandCode::ReadCoefficients1,
        CommandCode::SetCoefficients2,
        CommandCode::ReadCoefficients2,
        CommandCode::ReadGps,
        CommandCode::StopAcquisition,
        CommandCode::StartAcquisition,
        CommandCode::CheckFlash,
        CommandCode::SetDacX,
        CommandCode::SetDacY,
        CommandCode::SetDacZ,
    ];

    /// The code byte.
    pub const fn byte(self) -> u8 {
        self as u8
    }

    /// The code of a byte, if it is one.
    pub fn from_byte(byte: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|code| code.byte() == byte)
    }

    /// The set-DAC command of an axis.
    pub const fn set_dac(axis: Axis) -> Self {
        match axis {
            Axis::X => CommandCode::SetDacX,
            Axis::Y => CommandCode::SetDacY,
            Axis::Z => CommandCode::SetDacZ,
        }
    }

    /// State the instrument must be in for this command. DAC changes and reading
    /// coefficients 1 happen while the stream runs; everything else needs stop → command →
    /// start.
    pub const fn precondition(self) -> Precondition {
        match self {
            CommandCode::ReadCoefficients1
            | CommandCode::StopAcquisition
            | CommandCode::SetDacX
            | CommandCode::SetDacY
            | CommandCode::SetDacZ => Precondition::Recording,
            _ => Precondition::Stopped,
        }
    }

    /// Length in bytes of the command as sent, start byte and code included.
    pub const fn request_len(self) -> usize {
        match self {
            CommandCode::ReadConfig
            | CommandCode::SetCoefficients1
            | CommandCode::ReadGps
            | CommandCode::SetDacX
            | CommandCode::SetDacY
            | CommandCode::SetDacZ => 4,
            CommandCode::SetTime => 8,
            CommandCode::SetCoefficients2 => 4 + 4 * COEFFICIENTS2_LEN,
            _ => 2,
        }
    }

    /// Exact length of the answer (start byte and code included), or `None` if the
    /// instrument does not answer (stop, set DAC).
    pub const fn answer_len(self) -> Option<usize> {
        match self {
            // 3F code '0' '2' '5' ' ' SN
            CommandCode::ReadConfig => Some(7),
            // 3F code + 6 BCD (read: the clock; set: the echo)
            CommandCode::ReadTime | CommandCode::SetTime => Some(8),
            // 3F 33 00 mode
            CommandCode::SetCoefficients1 => Some(4),
            // 3F 34 00 mode UIN×10 mode1
            CommandCode::ReadCoefficients1 => Some(6),
            // 3F 35
            CommandCode::SetCoefficients2 | CommandCode::StartAcquisition => Some(2),
            // 3F 36 XX XX + 20 float32
            CommandCode::ReadCoefficients2 => Some(4 + 4 * COEFFICIENTS2_LEN),
            // 3F 37 + latitude 5 BCD + longitude 6 + altitude 3
            CommandCode::ReadGps => Some(16),
            // 3F 3A + size MB uint16 + free uint8
            CommandCode::CheckFlash => Some(5),
            CommandCode::StopAcquisition
            | CommandCode::SetDacX
            | CommandCode::SetDacY
            | CommandCode::SetDacZ => None,
        }
    }

    /// Whether the instrument answers this command.
    pub const fn expects_answer(self) -> bool {
        self.answer_len().is_some()
    }

    /// Human-readable name.
    pub const fn name(self) -> &'static str {
        match self {
            CommandCode::ReadConfig => "read config",
            CommandCode::ReadTime => "read time",
            CommandCode::SetTime => "set time",
            CommandCode::SetCoefficients1 => "set coefficients 1",
            CommandCode::ReadCoefficients1 => "read coefficients 1",
            CommandCode::SetCoefficients2 => "set coefficients 2",
            CommandCode::ReadCoefficients2 => "read coefficients 2",
            CommandCode::ReadGps => "read GPS",
            CommandCode::StopAcquisition => "stop acquisition",
            CommandCode::StartAcquisition => "start acquisition",
            CommandCode::CheckFlash => "check FLASH",
            CommandCode::SetDacX => "set DAC X",
            CommandCode::SetDacY => "set DAC Y",
            CommandCode::SetDacZ => "set DAC Z",
        }
    }
}

impl std::fmt::Display for CommandCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} (0x{:02X})", self.name(), self.byte())
    }
}

/// A command with its payload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// 0x30.
    ReadConfig,
    /// 0x31.
    ReadTime,
    /// Set the instrument clock.
    SetTime(InstrumentTime),
    /// Set coefficients 1: where the instrument stores data.
    SetAcquisitionMode(AcquisitionMode),
    /// 0x34.
    ReadCoefficients1,
    /// Set coefficients 2: the 20 floats in protocol order ([`COEFFICIENTS2_NAMES`]).
    SetCoefficients2([f32; COEFFICIENTS2_LEN]),
    /// 0x36.
    ReadCoefficients2,
    /// 0x37.
    ReadGps,
    /// 0x38.
    StopAcquisition,
    /// 0x39.
    StartAcquisition,
    /// 0x3A.
    CheckFlash,
    /// 0x3D/0x3E/0x3F: set the compensation DAC of an axis to a code.
    SetDac {
        /// Which DAC.
        axis: Axis,
        /// The new code (int16 LE on the wire).
        code: i16,
    },
}

/// Why bytes are not a command.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CommandError {
    #[error("command starts with 0x{found:02X}, expected 0x3D")]
    WrongLeadingByte { found: u8 },
    #[error("0x{found:02X} is not a command code")]
    UnknownCode { found: u8 },
    #[error("truncated {code}: expected {expected} bytes, got {got}")]
    Incomplete {
        code: CommandCode,
        expected: usize,
        got: usize,
    },
    #[error("empty input: a command has at least 2 bytes")]
    Empty,
    #[error("byte {offset}: {source}")]
    Time {
        offset: usize,
        #[source]
        source: TimeError,
    },
    #[error("byte 3 (mode) is {0}, expected 1 (FLASH), 2 (PC) or 3 (FLASH+PC)")]
    BadMode(u8),
}

impl Command {
    /// Its command code.
    pub fn code(&self) -> CommandCode {
        match self {
            Command::ReadConfig => CommandCode::ReadConfig,
            Command::ReadTime => CommandCode::ReadTime,
            Command::SetTime(_) => CommandCode::SetTime,
            Command::SetAcquisitionMode(_) => CommandCode::SetCoefficients1,
            Command::ReadCoefficients1 => CommandCode::ReadCoefficients1,
            Command::SetCoefficients2(_) => CommandCode::SetCoefficients2,
            Command::ReadCoefficients2 => CommandCode::ReadCoefficients2,
            Command::ReadGps => CommandCode::ReadGps,
            Command::StopAcquisition => CommandCode::StopAcquisition,
            Command::StartAcquisition => CommandCode::StartAcquisition,
            Command::CheckFlash => CommandCode::CheckFlash,
            Command::SetDac { axis, .. } => CommandCode::set_dac(*axis),
        }
    }

    /// The bytes to send, time fields in the sheet's order (`YY DD MM hh mm ss`).
    pub fn encode(&self) -> Vec<u8> {
        self.encode_with(DateOrder::default())
    }

    /// The bytes to send, time fields in the given order.
    pub fn encode_with(&self, order: DateOrder) -> Vec<u8> {
        let code = self.code();
        let mut bytes = Vec::with_capacity(code.request_len());
        bytes.extend_from_slice(&[COMMAND_START, code.byte()]);
        match self {
            Command::ReadConfig | Command::ReadGps => bytes.extend_from_slice(&[0, 0]),
            Command::SetTime(time) => bytes.extend_from_slice(&time.encode_bcd(order)),
            Command::SetAcquisitionMode(mode) => bytes.extend_from_slice(&[0, mode.byte()]),
            Command::SetCoefficients2(values) => {
                bytes.extend_from_slice(&[0, 0]);
                for value in values {
                    bytes.extend_from_slice(&value.to_le_bytes());
                }
            }
            Command::SetDac { code, .. } => bytes.extend_from_slice(&code.to_le_bytes()),
            Command::ReadTime
            | Command::ReadCoefficients1
            | Command::ReadCoefficients2
            | Command::StopAcquisition
            | Command::StartAcquisition
            | Command::CheckFlash => {}
        }
        bytes
    }

    /// Reads a command at the start of `bytes` (for a simulated instrument), sheet time order.
    /// Returns the command and the bytes it took.
    pub fn decode(bytes: &[u8]) -> Result<(Command, usize), CommandError> {
        Self::decode_with(bytes, DateOrder::default())
    }

    /// [`Self::decode`] with the given time order. Don't-care bytes are not checked.
    pub fn decode_with(bytes: &[u8], order: DateOrder) -> Result<(Command, usize), CommandError> {
        let (&first, rest) = bytes.split_first().ok_or(CommandError::Empty)?;
        if first != COMMAND_START {
            return Err(CommandError::WrongLeadingByte { found: first });
        }
        let &code_byte = rest.first().ok_or(CommandError::Empty)?;
        let code = CommandCode::from_byte(code_byte)
            .ok_or(CommandError::UnknownCode { found: code_byte })?;
        let len = code.request_len();
        let Some(message) = bytes.get(..len) else {
            return Err(CommandError::Incomplete {
                code,
                expected: len,
                got: bytes.len(),
            });
        };
        let command = match code {
            CommandCode::ReadConfig => Command::ReadConfig,
            CommandCode::ReadTime => Command::ReadTime,
            CommandCode::SetTime => {
                let mut time = [0u8; 6];
                time.copy_from_slice(&message[2..8]);
                let time = InstrumentTime::decode_bcd(&time, order).map_err(|source| {
                    CommandError::Time {
                        offset: 2 + time_error_index(&source),
                        source,
                    }
                })?;
                Command::SetTime(time)
            }
            CommandCode::SetCoefficients1 => Command::SetAcquisitionMode(
                AcquisitionMode::from_byte(message[3]).ok_or(CommandError::BadMode(message[3]))?,
            ),
            CommandCode::ReadCoefficients1 => Command::ReadCoefficients1,
            CommandCode::SetCoefficients2 => {
                Command::SetCoefficients2(read_f32_block(&message[4..]))
            }
            CommandCode::ReadCoefficients2 => Command::ReadCoefficients2,
            CommandCode::ReadGps => Command::ReadGps,
            CommandCode::StopAcquisition => Command::StopAcquisition,
            CommandCode::StartAcquisition => Command::StartAcquisition,
            CommandCode::CheckFlash => Command::CheckFlash,
            CommandCode::SetDacX | CommandCode::SetDacY | CommandCode::SetDacZ => {
                let axis = match code {
                    CommandCode::SetDacX => Axis::X,
                    CommandCode::SetDacY => Axis::Y,
                    _ => Axis::Z,
                };
                Command::SetDac {
                    axis,
                    code: i16::from_le_bytes([message[2], message[3]]),
                }
            }
        };
        Ok((command, len))
    }
}

/// Position within the six time bytes that a time error is about.
pub(crate) fn time_error_index(error: &TimeError) -> usize {
    match error {
        TimeError::InvalidBcd { index, .. } => *index,
        _ => 0,
    }
}

/// The 20 float32 of a coefficients-2 block; `bytes` holds at least 80 bytes.
pub(crate) fn read_f32_block(bytes: &[u8]) -> [f32; COEFFICIENTS2_LEN] {
    let mut values = [0f32; COEFFICIENTS2_LEN];
    for (value, chunk) in values.iter_mut().zip(bytes.chunks_exact(4)) {
        *value = f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
    }
    values
}
