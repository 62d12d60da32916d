//! The 153-byte data frame the instrument sends once a second: header, ten readings of the three
//! axes, status, check byte. All numbers little-endian.
//!
//! [`DataFrame`] keeps every field as sent (float µT, int16 codes, scaled integers) so that
//! encoding gives back the received bytes exactly; the accessors convert to physical units.

use thiserror::Error;

use super::bcd::{decode_bcd, encode_bcd};
use super::checksum::ChecksumAlgorithm;
use super::time::InstrumentTime;
use crate::Axis;

/// Length of a data frame in bytes.
pub const FRAME_LEN: usize = 153;
/// The tag every frame starts with.
pub const FRAME_TAG: [u8; 4] = *b"L025";
/// Readings per frame (10 Hz, one frame a second).
pub const READINGS_PER_FRAME: usize = 10;

pub(crate) const STATION_OFFSET: usize = 4;
const TIME_OFFSET: usize = 5;
const TEMP_SENSOR_OFFSET: usize = 11;
const TEMP_ELECTRONICS_OFFSET: usize = 13;
const DAC_OFFSET: usize = 15;
const BIAS_OFFSET: usize = 21;
const RESERVED_OFFSET: usize = 27;
pub(crate) const READINGS_OFFSET: usize = 28;
const READINGS_END: usize = READINGS_OFFSET + READINGS_PER_FRAME * 3 * 4;
const MODE_OFFSET: usize = 148;
const FREE_FLASH_OFFSET: usize = 149;
const SUPPLY_OFFSET: usize = 150;
const GPS_OFFSET: usize = 151;
pub(crate) const CHECKSUM_OFFSET: usize = 152;

const TIME_FIELDS: [&str; 6] = ["year", "month", "day", "hour", "minute", "second"];

/// Where the instrument stores what it measures (byte 148; also the argument of command 0x33).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AcquisitionMode {
    /// 1: the internal compact-flash card only.
    Flash = 1,
    /// 2: the serial line only.
    Pc = 2,
    /// 3: both.
    FlashAndPc = 3,
}

impl AcquisitionMode {
    /// The mode of its wire byte, if it is 1, 2 or 3.
    pub const fn from_byte(byte: u8) -> Option<Self> {
        match byte {
            1 => Some(AcquisitionMode::Flash),
            2 => Some(AcquisitionMode::Pc),
            3 => Some(AcquisitionMode::FlashAndPc),
            _ => None,
        }
    }
    /// Its wire byte.
    pub const fn byte(self) -> u8 {
        self as u8
    }
}

/// State of the GPS receiver (byte 151, an ASCII letter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GpsStatus {
    /// `A`: active, time marks are GPS-disciplined.
    Active,
    /// `P`: passive, no fix.
    Passive,
    /// `O`: no antenna.
    NoAntenna,
    /// `S`: antenna cable shorted.
    ShortedAntenna,
}

impl GpsStatus {
    /// The status of its letter, if it is `A`, `P`, `O` or `S`.
    pub const fn from_byte(byte: u8) -> Option<Self> {
        match byte {
            b'A' => Some(GpsStatus::Active),
            b'P' => Some(GpsStatus::Passive),
            b'O' => Some(GpsStatus::NoAntenna),
            b'S' => Some(GpsStatus::ShortedAntenna),
            _ => None,
        }
    }
    /// Its letter.
    pub const fn letter(self) -> char {
        match self {
            GpsStatus::Active => 'A',
            GpsStatus::Passive => 'P',
            GpsStatus::NoAntenna => 'O',
            GpsStatus::ShortedAntenna => 'S',
        }
    }
    /// Its letter as the wire byte.
    pub const fn byte(self) -> u8 {
        self.letter() as u8
    }
}

/// Limits a frame must respect to be believed. Real frames always pass; the limits exist so that
/// a false `L025` (inside the float payload, or in line noise) is not taken for a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plausibility {
    /// Largest magnitude of a variation reading, in µT. Readings must also be finite.
    pub max_abs_variation_ut: f32,
}

impl Default for Plausibility {
    /// 100 µT: above any geomagnetic field, so real data never trips it.
    fn default() -> Self {
        Self {
            max_abs_variation_ut: 100.0,
        }
    }
}

/// Why 153 bytes are not a believable data frame. Offsets are byte positions in the frame.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FrameError {
    #[error("frame starts with {found:02X?}, not the tag \"L025\"")]
    BadTag { found: [u8; 4] },
    #[error("byte {offset} (GPS time mark {field}) is 0x{byte:02X}, not a BCD number")]
    InvalidBcd {
        offset: usize,
        field: &'static str,
        byte: u8,
    },
    #[error("GPS time mark {0} is not a calendar date and time")]
    NotACalendarTime(InstrumentTime),
    #[error("byte 27 (reserved) is 0x{0:02X}, expected 0x00")]
    ReservedNotZero(u8),
    #[error("byte 148 (mode) is {0}, expected 1 (FLASH), 2 (PC) or 3 (FLASH+PC)")]
    BadMode(u8),
    #[error("byte 151 (GPS status) is 0x{0:02X}, expected 'A', 'P', 'O' or 'S'")]
    BadGpsStatus(u8),
    #[error(
        "reading {reading} axis {axis} (byte {offset}) is {value} µT, not a finite value within ±{limit} µT"
    )]
    ImplausibleReading {
        reading: usize,
        axis: Axis,
        offset: usize,
        value: f32,
        limit: f32,
    },
}

/// One data frame, every field as sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataFrame {
    /// Station number (byte 4), 1‥=255.
    pub station: u8,
    /// GPS time mark the frame is assigned to (bytes 5–10, BCD, year-month-day order).
    pub time_mark: InstrumentTime,
    /// Sensor temperature TF in hundredths of °C.
    pub temp_sensor_raw: i16,
    /// Electronics temperature TE in hundredths of °C.
    pub temp_electronics_raw: i16,
    /// DAC codes of the compensation (bias) unit, X, Y, Z.
    pub dac_codes: [i16; 3],
    /// Compensation (bias) field X, Y, Z in units of 1/400 µT (2.5 nT).
    pub bias_raw: [i16; 3],
    /// Byte 27, reserved; always 0 in a believable frame.
    pub reserved: u8,
    /// The ten readings of the variations BX, BY, BZ in µT, oldest first.
    pub readings_ut: [[f32; 3]; READINGS_PER_FRAME],
    /// Acquisition mode (byte 148).
    pub mode: AcquisitionMode,
    /// Free space on the flash card, percent.
    pub free_flash_percent: u8,
    /// Supply voltage in tenths of a volt.
    pub supply_raw: u8,
    /// GPS receiver state.
    pub gps: GpsStatus,
    /// Check byte as received (algorithm unknown, see [`ChecksumAlgorithm`]).
    pub checksum: u8,
}

#[inline]
fn i16_at(bytes: &[u8; FRAME_LEN], at: usize) -> i16 {
    i16::from_le_bytes([bytes[at], bytes[at + 1]])
}

#[inline]
fn i16_triple(bytes: &[u8; FRAME_LEN], at: usize) -> [i16; 3] {
    [
        i16_at(bytes, at),
        i16_at(bytes, at + 2),
        i16_at(bytes, at + 4),
    ]
}

impl DataFrame {
    /// Decodes and checks a frame with the default [`Plausibility`].
    pub fn decode(bytes: &[u8; FRAME_LEN]) -> Result<Self, FrameError> {
        Self::decode_with(bytes, &Plausibility::default())
    }

    /// Decodes a frame and checks that it is believable: tag, BCD time mark that is a calendar
    /// time, reserved byte 0, mode 1‥=3, GPS letter A/P/O/S, finite readings within the limit.
    /// The check byte is not looked at here (see [`ChecksumAlgorithm`]).
    pub fn decode_with(
        bytes: &[u8; FRAME_LEN],
        plausibility: &Plausibility,
    ) -> Result<Self, FrameError> {
        let tag = [bytes[0], bytes[1], bytes[2], bytes[3]];
        if tag != FRAME_TAG {
            return Err(FrameError::BadTag { found: tag });
        }
        // Cheap integer checks first: they reject almost every false tag.
        let reserved = bytes[RESERVED_OFFSET];
        if reserved != 0 {
            return Err(FrameError::ReservedNotZero(reserved));
        }
        let mode = AcquisitionMode::from_byte(bytes[MODE_OFFSET])
            .ok_or(FrameError::BadMode(bytes[MODE_OFFSET]))?;
        let gps = GpsStatus::from_byte(bytes[GPS_OFFSET])
            .ok_or(FrameError::BadGpsStatus(bytes[GPS_OFFSET]))?;
        let time_mark = decode_time_mark(bytes)?;

        let limit = plausibility.max_abs_variation_ut;
        let mut readings_ut = [[0f32; 3]; READINGS_PER_FRAME];
        let payload = &bytes[READINGS_OFFSET..READINGS_END];
        for (reading, (slot, chunk)) in readings_ut
            .iter_mut()
            .zip(payload.chunks_exact(12))
            .enumerate()
        {
            for (axis, (value, b)) in slot.iter_mut().zip(chunk.chunks_exact(4)).enumerate() {
                let v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                let plausible = v.is_finite() && v.abs() <= limit;
                if !plausible {
                    return Err(FrameError::ImplausibleReading {
                        reading,
                        axis: Axis::ALL[axis],
                        offset: READINGS_OFFSET + reading * 12 + axis * 4,
                        value: v,
                        limit,
                    });
                }
                *value = v;
            }
        }

        Ok(Self {
            station: bytes[STATION_OFFSET],
            time_mark,
            temp_sensor_raw: i16_at(bytes, TEMP_SENSOR_OFFSET),
            temp_electronics_raw: i16_at(bytes, TEMP_ELECTRONICS_OFFSET),
            dac_codes: i16_triple(bytes, DAC_OFFSET),
            bias_raw: i16_triple(bytes, BIAS_OFFSET),
            reserved,
            readings_ut,
            mode,
            free_flash_percent: bytes[FREE_FLASH_OFFSET],
            supply_raw: bytes[SUPPLY_OFFSET],
            gps,
            checksum: bytes[CHECKSUM_OFFSET],
        })
    }

    /// The frame's bytes, check byte as stored: the exact inverse of [`Self::decode`].
    pub fn encode(&self) -> [u8; FRAME_LEN] {
        let mut bytes = [0u8; FRAME_LEN];
        bytes[..4].copy_from_slice(&FRAME_TAG);
        bytes[STATION_OFFSET] = self.station;
        bytes[TIME_OFFSET..TIME_OFFSET + 6].copy_from_slice(&self.time_mark_bcd());
        let mut put_i16 = |at: usize, value: i16| {
            bytes[at..at + 2].copy_from_slice(&value.to_le_bytes());
        };
        put_i16(TEMP_SENSOR_OFFSET, self.temp_sensor_raw);
        put_i16(TEMP_ELECTRONICS_OFFSET, self.temp_electronics_raw);
        for axis in 0..3 {
            put_i16(DAC_OFFSET + 2 * axis, self.dac_codes[axis]);
            put_i16(BIAS_OFFSET + 2 * axis, self.bias_raw[axis]);
        }
        bytes[RESERVED_OFFSET] = self.reserved;
        let payload = &mut bytes[READINGS_OFFSET..READINGS_END];
        for (chunk, value) in payload
            .chunks_exact_mut(4)
            .zip(self.readings_ut.iter().flatten())
        {
            chunk.copy_from_slice(&value.to_le_bytes());
        }
        bytes[MODE_OFFSET] = self.mode.byte();
        bytes[FREE_FLASH_OFFSET] = self.free_flash_percent;
        bytes[SUPPLY_OFFSET] = self.supply_raw;
        bytes[GPS_OFFSET] = self.gps.byte();
        bytes[CHECKSUM_OFFSET] = self.checksum;
        bytes
    }

    /// The same frame with its check byte set by `algorithm` (for simulators and recordings
    /// made up in tests).
    pub fn with_checksum(mut self, algorithm: ChecksumAlgorithm) -> Self {
        self.checksum = algorithm.compute(&self.encode());
        self
    }

    /// Whether the stored check byte is what `algorithm` gives.
    pub fn checksum_matches(&self, algorithm: ChecksumAlgorithm) -> bool {
        algorithm.matches(&self.encode())
    }

    fn time_mark_bcd(&self) -> [u8; 6] {
        let t = &self.time_mark;
        // InstrumentTime fields never exceed 99, so encoding cannot fail.
        [
            t.year_of_century(),
            t.month(),
            t.day(),
            t.hour(),
            t.minute(),
            t.second(),
        ]
        .map(|value| encode_bcd(value).unwrap_or(0))
    }

    /// Sensor temperature TF in °C.
    pub fn temp_sensor_c(&self) -> f64 {
        f64::from(self.temp_sensor_raw) / 100.0
    }

    /// Electronics temperature TE in °C.
    pub fn temp_electronics_c(&self) -> f64 {
        f64::from(self.temp_electronics_raw) / 100.0
    }

    /// Supply voltage in V.
    pub fn supply_v(&self) -> f64 {
        f64::from(self.supply_raw) / 10.0
    }

    /// Compensation (bias) field X, Y, Z in nT (raw / 400 µT).
    pub fn bias_nt(&self) -> [f64; 3] {
        // raw / 400 × 1000 = raw × 2.5, exact in f64.
        self.bias_raw.map(|raw| f64::from(raw) * 2.5)
    }

    /// The variation readings in nT, oldest first. Exact: an f32 times 1000 fits an f64.
    pub fn variations_nt(&self) -> [[f64; 3]; READINGS_PER_FRAME] {
        self.readings_ut
            .map(|reading| reading.map(|ut| f64::from(ut) * 1000.0))
    }
}

fn decode_time_mark(bytes: &[u8; FRAME_LEN]) -> Result<InstrumentTime, FrameError> {
    let mut fields = [0u8; 6];
    for (index, (slot, field)) in fields.iter_mut().zip(TIME_FIELDS).enumerate() {
        let offset = TIME_OFFSET + index;
        let byte = bytes[offset];
        *slot = decode_bcd(byte).ok_or(FrameError::InvalidBcd {
            offset,
            field,
            byte,
        })?;
    }
    let [year, month, day, hour, minute, second] = fields;
    // Fields decoded from BCD are at most 99, which is all `new` checks.
    let time = InstrumentTime::new(year, month, day, hour, minute, second).map_err(|_| {
        FrameError::InvalidBcd {
            offset: TIME_OFFSET,
            field: "year",
            byte: bytes[TIME_OFFSET],
        }
    })?;
    if !time.is_calendar_time() {
        return Err(FrameError::NotACalendarTime(time));
    }
    Ok(time)
}
