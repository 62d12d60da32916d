//! Answers from the instrument: `0x3F`, the code of the command answered, then the payload.
//!
//! Answers have a fixed length per command ([`CommandCode::answer_len`]), so
//! [`decode_answer`] needs to know which command was sent. It expects the answer at the start of
//! the bytes it is given and reports [`AnswerError::Incomplete`] when more bytes are needed.

use thiserror::Error;

use super::bcd::{bcd_digits, first_invalid_bcd};
use super::command::{
    ANSWER_START, COEFFICIENTS2_LEN, CommandCode, read_f32_block, time_error_index,
};
use super::frame::AcquisitionMode;
use super::time::{DateOrder, InstrumentTime};

/// The answer code the protocol sheet prints for "read config" (0x37, likely a typo for 0x30):
/// accepted as well when a config answer is expected.
const CONFIG_ANSWER_CODE_IN_SHEET: u8 = 0x37;

/// The model marker in the config answer.
const CONFIG_MODEL: [u8; 4] = *b"025 ";

/// Whether the instrument is in its menu or recording (`mode1` of coefficients 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecorderState {
    /// 0: in the menu, acquisition stopped.
    Menu,
    /// 1: recording.
    Recording,
}

impl RecorderState {
    /// The state of its wire byte, if it is 0 or 1.
    pub const fn from_byte(byte: u8) -> Option<Self> {
        match byte {
            0 => Some(RecorderState::Menu),
            1 => Some(RecorderState::Recording),
            _ => None,
        }
    }
    /// Its wire byte.
    pub const fn byte(self) -> u8 {
        match self {
            RecorderState::Menu => 0,
            RecorderState::Recording => 1,
        }
    }
}

/// The position answered by "read GPS", kept as the BCD digits the instrument sends: latitude 5
/// bytes (10 digits), longitude 6 (12), altitude 3 (6). How the digits split into degrees,
/// minutes, hemisphere and metres is not documented (to be confirmed on an instrument).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GpsPosition {
    latitude: [u8; 5],
    longitude: [u8; 6],
    altitude: [u8; 3],
}

impl GpsPosition {
    /// A position from its raw BCD bytes; the error is the index (0‥=13, across the three
    /// fields in order) and value of the first byte that is not BCD.
    pub fn from_bcd(
        latitude: [u8; 5],
        longitude: [u8; 6],
        altitude: [u8; 3],
    ) -> Result<Self, (usize, u8)> {
        let mut all = [0u8; 14];
        all[..5].copy_from_slice(&latitude);
        all[5..11].copy_from_slice(&longitude);
        all[11..].copy_from_slice(&altitude);
        match first_invalid_bcd(&all) {
            Some(bad) => Err(bad),
            None => Ok(Self {
                latitude,
                longitude,
                altitude,
            }),
        }
    }
    /// The 5 latitude bytes as sent.
    pub fn latitude_bcd(&self) -> [u8; 5] {
        self.latitude
    }
    /// The 6 longitude bytes as sent.
    pub fn longitude_bcd(&self) -> [u8; 6] {
        self.longitude
    }
    /// The 3 altitude bytes as sent.
    pub fn altitude_bcd(&self) -> [u8; 3] {
        self.altitude
    }
    /// The 10 latitude digits, most significant first.
    pub fn latitude_digits(&self) -> String {
        bcd_digits(&self.latitude).unwrap_or_default()
    }
    /// The 12 longitude digits.
    pub fn longitude_digits(&self) -> String {
        bcd_digits(&self.longitude).unwrap_or_default()
    }
    /// The 6 altitude digits.
    pub fn altitude_digits(&self) -> String {
        bcd_digits(&self.altitude).unwrap_or_default()
    }
}

/// A decoded answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Answer {
    /// 0x30: `3F 30 '0' '2' '5' ' ' SN`. The serial number byte is kept as sent (whether it is
    /// binary or BCD is not documented).
    Config {
        /// The byte after the model marker.
        serial_number: u8,
    },
    /// 0x31: the instrument clock.
    Time(InstrumentTime),
    /// 0x32: the echo of the time that was set.
    TimeSet(InstrumentTime),
    /// 0x33: `3F 33 00 mode`, the mode now set.
    AcquisitionModeSet(AcquisitionMode),
    /// 0x34: `3F 34 00 mode UIN×10 mode1`.
    Coefficients1 {
        /// Where the instrument stores data.
        mode: AcquisitionMode,
        /// Supply voltage in tenths of a volt.
        supply_raw: u8,
        /// Menu or recording.
        state: RecorderState,
    },
    /// 0x35: `3F 35`, coefficients 2 stored.
    Coefficients2Set,
    /// 0x36: `3F 36 XX XX` + the 20 floats in protocol order (see
    /// [`super::command::COEFFICIENTS2_NAMES`]).
    Coefficients2([f32; COEFFICIENTS2_LEN]),
    /// 0x37: the GPS position.
    Gps(GpsPosition),
    /// 0x39: `3F 39`, acquisition started.
    Started,
    /// 0x3A: flash card size in MB and free space (percent in the data frame; the unit here is
    /// not documented).
    Flash {
        /// Card size in MB.
        size_mb: u16,
        /// Free space as reported.
        free: u8,
    },
}

/// Why bytes are not the expected answer. Offsets are byte positions in the answer.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AnswerError {
    /// More bytes are needed (or, at the end of input, the answer is truncated).
    #[error("truncated answer to {expected_command}: expected {expected} bytes, got {got}")]
    Incomplete {
        expected_command: CommandCode,
        expected: usize,
        got: usize,
    },
    #[error("{0} has no answer")]
    NoAnswer(CommandCode),
    #[error("answer starts with 0x{found:02X}, expected 0x3F")]
    WrongLeadingByte { found: u8 },
    #[error("answer code is 0x{found:02X}, expected 0x{:02X} ({expected})", expected.byte())]
    UnexpectedCode { expected: CommandCode, found: u8 },
    #[error("byte {offset} is 0x{byte:02X}, not a BCD number")]
    InvalidBcd { offset: usize, byte: u8 },
    #[error("byte {offset} ({field}) is 0x{byte:02X}, which is not a valid value")]
    InvalidField {
        offset: usize,
        field: &'static str,
        byte: u8,
    },
}

/// Decodes the answer to `expected` at the start of `bytes`, time fields in the sheet's
/// order. Returns the answer and the number of bytes it took.
pub fn decode_answer(expected: CommandCode, bytes: &[u8]) -> Result<(Answer, usize), AnswerError> {
    decode_answer_with(expected, bytes, DateOrder::default())
}

/// [`decode_answer`] with the given order of the time fields.
pub fn decode_answer_with(
    expected: CommandCode,
    bytes: &[u8],
    order: DateOrder,
) -> Result<(Answer, usize), AnswerError> {
    let len = expected
        .answer_len()
        .ok_or(AnswerError::NoAnswer(expected))?;
    // Check what is already there before asking for more.
    if let Some(&first) = bytes.first()
        && first != ANSWER_START
    {
        return Err(AnswerError::WrongLeadingByte { found: first });
    }
    if let Some(&code) = bytes.get(1) {
        let accepted = code == expected.byte()
            || (expected == CommandCode::ReadConfig && code == CONFIG_ANSWER_CODE_IN_SHEET);
        if !accepted {
            return Err(AnswerError::UnexpectedCode {
                expected,
                found: code,
            });
        }
    }
    let message = bytes.get(..len).ok_or(AnswerError::Incomplete {
        expected_command: expected,
        expected: len,
        got: bytes.len(),
    })?;
    let answer = match expected {
        CommandCode::ReadConfig => {
            if message[2..6] != CONFIG_MODEL {
                let offset = (2..6)
                    .find(|&i| message[i] != CONFIG_MODEL[i - 2])
                    .unwrap_or(2);
                return Err(AnswerError::InvalidField {
                    offset,
                    field: "model \"025 \"",
                    byte: message[offset],
                });
            }
            Answer::Config {
                serial_number: message[6],
            }
        }
        CommandCode::ReadTime => Answer::Time(time_at(message, order)?),
        CommandCode::SetTime => Answer::TimeSet(time_at(message, order)?),
        CommandCode::SetCoefficients1 => Answer::AcquisitionModeSet(mode_at(message, 3)?),
        CommandCode::ReadCoefficients1 => {
            let state = RecorderState::from_byte(message[5]).ok_or(AnswerError::InvalidField {
                offset: 5,
                field: "mode1 (0 menu, 1 recording)",
                byte: message[5],
            })?;
            Answer::Coefficients1 {
                mode: mode_at(message, 3)?,
                supply_raw: message[4],
                state,
            }
        }
        CommandCode::SetCoefficients2 => Answer::Coefficients2Set,
        CommandCode::ReadCoefficients2 => Answer::Coefficients2(read_f32_block(&message[4..])),
        CommandCode::ReadGps => {
            let mut latitude = [0u8; 5];
            let mut longitude = [0u8; 6];
            let mut altitude = [0u8; 3];
            latitude.copy_from_slice(&message[2..7]);
            longitude.copy_from_slice(&message[7..13]);
            altitude.copy_from_slice(&message[13..16]);
            let position =
                GpsPosition::from_bcd(latitude, longitude, altitude).map_err(|(index, byte)| {
                    AnswerError::InvalidBcd {
                        offset: 2 + index,
                        byte,
                    }
                })?;
            Answer::Gps(position)
        }
        CommandCode::StartAcquisition => Answer::Started,
        CommandCode::CheckFlash => Answer::Flash {
            size_mb: u16::from_le_bytes([message[2], message[3]]),
            free: message[4],
        },
        // answer_len() is None for these, handled above.
        CommandCode::StopAcquisition
        | CommandCode::SetDacX
        | CommandCode::SetDacY
        | CommandCode::SetDacZ => return Err(AnswerError::NoAnswer(expected)),
    };
    Ok((answer, len))
}

fn time_at(message: &[u8], order: DateOrder) -> Result<InstrumentTime, AnswerError> {
    let mut bytes = [0u8; 6];
    bytes.copy_from_slice(&message[2..8]);
    InstrumentTime::decode_bcd(&bytes, order).map_err(|error| {
        let offset = 2 + time_error_index(&error);
        AnswerError::InvalidBcd {
            offset,
            byte: message[offset],
        }
    })
}

fn mode_at(message: &[u8], offset: usize) -> Result<AcquisitionMode, AnswerError> {
    AcquisitionMode::from_byte(message[offset]).ok_or(AnswerError::InvalidField {
        offset,
        field: "mode (1 FLASH, 2 PC, 3 FLASH+PC)",
        byte: message[offset],
    })
}

impl Answer {
    /// The command this answers.
    pub fn code(&self) -> CommandCode {
        match self {
            Answer::Config { .. } => CommandCode::ReadConfig,
            Answer::Time(_) => CommandCode::ReadTime,
            Answer::TimeSet(_) => CommandCode::SetTime,
            Answer::AcquisitionModeSet(_) => CommandCode::SetCoefficients1,
            Answer::Coefficients1 { .. } => CommandCode::ReadCoefficients1,
            Answer::Coefficients2Set => CommandCode::SetCoefficients2,
            Answer::Coefficients2(_) => CommandCode::ReadCoefficients2,
            Answer::Gps(_) => CommandCode::ReadGps,
            Answer::Started => CommandCode::StartAcquisition,
            Answer::Flash { .. } => CommandCode::CheckFlash,
        }
    }

    /// The bytes the instrument sends (for a simulated instrument), sheet time order.
    pub fn encode(&self) -> Vec<u8> {
        self.encode_with(DateOrder::default())
    }

    /// [`Self::encode`] with the given time order. Don't-care bytes are sent as 0x00.
    pub fn encode_with(&self, order: DateOrder) -> Vec<u8> {
        let code = self.code();
        let mut bytes = Vec::with_capacity(code.answer_len().unwrap_or(2));
        bytes.extend_from_slice(&[ANSWER_START, code.byte()]);
        match self {
            Answer::Config { serial_number } => {
                bytes.extend_from_slice(&CONFIG_MODEL);
                bytes.push(*serial_number);
            }
            Answer::Time(time) | Answer::TimeSet(time) => {
                bytes.extend_from_slice(&time.encode_bcd(order));
            }
            Answer::AcquisitionModeSet(mode) => bytes.extend_from_slice(&[0, mode.byte()]),
            Answer::Coefficients1 {
                mode,
                supply_raw,
                state,
            } => bytes.extend_from_slice(&[0, mode.byte(), *supply_raw, state.byte()]),
            Answer::Coefficients2(values) => {
                bytes.extend_from_slice(&[0, 0]);
                for value in values {
                    bytes.extend_from_slice(&value.to_le_bytes());
                }
            }
            Answer::Gps(position) => {
                bytes.extend_from_slice(&position.latitude);
                bytes.extend_from_slice(&position.longitude);
                bytes.extend_from_slice(&position.altitude);
            }
            Answer::Flash { size_mb, free } => {
                bytes.extend_from_slice(&size_mb.to_le_bytes());
                bytes.push(*free);
            }
            Answer::Coefficients2Set | Answer::Started => {}
        }
        bytes
    }
}
