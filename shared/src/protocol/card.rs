//! The LEMI-025's compact-flash card files (`*.B*`): 512-byte blocks, each a 32-byte caption
//! and 30 readings of 16 bytes (3 s at 10 Hz). Little-endian, like the serial frame.
//!
//! | bytes | field | encoding |
//! |---|---|---|
//! | 0–3 | tag `L025` | ASCII |
//! | 4 | station number | uint8 |
//! | 5–10 | year (2000+), month, day, hour, minute, second of the GPS time mark | BCD |
//! | 11–15, 16–21 | latitude (5 bytes), longitude (6 bytes) | BCD, kept as recorded |
//! | 22 | GPS status `A`/`P`/`O`/`S` | ASCII |
//! | 23 | reserved | |
//! | 24 | supply (battery) voltage × 10 | uint8 |
//! | 25–30 | bias (compensation) field X, Y, Z × 400, µT | int16 |
//! | 31 | service byte | |
//! | 32 + 16·i | reading i (0‥=29): BX, BY, BZ variation µT, TF × 100, TE × 100 °C | 3 float32, 2 int16 |
//!
//! The layout is MagPy's `readLEMIBIN1` (`<4cb6B11Bcbbhhhb` + 30 × `<3f2h`). Reading *i* is
//! stamped at the mark + *i*·0.1 s, less the same shift as the serial frames' (0.3 s, a
//! parameter of the conversion). A block that cannot be believed is named by its index and
//! byte offset and left out; the others are read ([`read_card`]).

use thiserror::Error;

use super::bcd::encode_bcd;
use super::time::{DateOrder, InstrumentTime};
use crate::Axis;

/// Length of a block.
pub const CARD_BLOCK_LEN: usize = 512;
/// Readings per block.
pub const CARD_READINGS: usize = 30;
const CAPTION_LEN: usize = 32;
const READING_LEN: usize = 16;
/// Largest variation believed, µT (as for the serial frames).
const MAX_ABS_VARIATION_UT: f32 = 100.0;

/// One reading of a block, as recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CardReading {
    /// Variation BX, BY, BZ, µT.
    pub variation_ut: [f32; 3],
    /// Sensor temperature TF × 100, °C.
    pub temp_sensor_raw: i16,
    /// Electronics temperature TE × 100, °C.
    pub temp_electronics_raw: i16,
}

/// One 512-byte block, every field as recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CardBlock {
    pub station: u8,
    /// GPS time mark of the first reading (before the shift).
    pub time_mark: InstrumentTime,
    /// Latitude and longitude as the GPS receiver gave them (BCD; meaning of the digits not
    /// documented, so not interpreted).
    pub latitude_bcd: [u8; 5],
    pub longitude_bcd: [u8; 6],
    /// GPS status letter as recorded.
    pub gps: u8,
    pub reserved: u8,
    /// Supply voltage × 10.
    pub supply_raw: u8,
    /// Bias field X, Y, Z in units of 1/400 µT (2.5 nT).
    pub bias_raw: [i16; 3],
    pub service: u8,
    pub readings: [CardReading; CARD_READINGS],
}

/// Why a block is not believed. Offsets are byte positions within the block.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CardBlockError {
    #[error("starts with {found:02X?}, not the tag \"L025\"")]
    BadTag { found: [u8; 4] },
    #[error("byte {offset} ({field} of the time mark) is 0x{byte:02X}, not a BCD number")]
    InvalidBcd {
        offset: usize,
        field: &'static str,
        byte: u8,
    },
    #[error("its time mark {0} is not a calendar date and time")]
    NotACalendarTime(InstrumentTime),
    #[error(
        "reading {reading} axis {axis} (byte {offset}) is {value} µT, not a finite value within ±100 µT"
    )]
    ImplausibleReading {
        reading: usize,
        axis: Axis,
        offset: usize,
        value: f32,
    },
}

fn i16_at(bytes: &[u8], at: usize) -> i16 {
    i16::from_le_bytes([bytes[at], bytes[at + 1]])
}

impl CardBlock {
    /// Decodes a block and checks that it can be believed: the tag, a BCD time mark that is a
    /// calendar time, finite readings within ±100 µT.
    pub fn decode(bytes: &[u8; CARD_BLOCK_LEN]) -> Result<Self, CardBlockError> {
        let tag = [bytes[0], bytes[1], bytes[2], bytes[3]];
        if &tag != b"L025" {
            return Err(CardBlockError::BadTag { found: tag });
        }
        let mut time = [0u8; 6];
        time.copy_from_slice(&bytes[5..11]);
        let time_mark = InstrumentTime::decode_bcd(&time, DateOrder::YearMonthDay).map_err(
            |error| match error {
                super::time::TimeError::InvalidBcd { index, field, byte } => {
                    CardBlockError::InvalidBcd {
                        offset: 5 + index,
                        field,
                        byte,
                    }
                }
                _ => CardBlockError::InvalidBcd {
                    offset: 5,
                    field: "year",
                    byte: bytes[5],
                },
            },
        )?;
        if !time_mark.is_calendar_time() {
            return Err(CardBlockError::NotACalendarTime(time_mark));
        }
        let mut readings = [CardReading {
            variation_ut: [0.0; 3],
            temp_sensor_raw: 0,
            temp_electronics_raw: 0,
        }; CARD_READINGS];
        for (index, reading) in readings.iter_mut().enumerate() {
            let at = CAPTION_LEN + index * READING_LEN;
            for (axis, value) in reading.variation_ut.iter_mut().enumerate() {
                let offset = at + 4 * axis;
                let v = f32::from_le_bytes([
                    bytes[offset],
                    bytes[offset + 1],
                    bytes[offset + 2],
                    bytes[offset + 3],
                ]);
                if !(v.is_finite() && v.abs() <= MAX_ABS_VARIATION_UT) {
                    return Err(CardBlockError::ImplausibleReading {
                        reading: index,
                        axis: Axis::ALL[axis],
                        offset,
                        value: v,
                    });
                }
                *value = v;
            }
            reading.temp_sensor_raw = i16_at(bytes, at + 12);
            reading.temp_electronics_raw = i16_at(bytes, at + 14);
        }
        let mut latitude_bcd = [0u8; 5];
        latitude_bcd.copy_from_slice(&bytes[11..16]);
        let mut longitude_bcd = [0u8; 6];
        longitude_bcd.copy_from_slice(&bytes[16..22]);
        Ok(Self {
            station: bytes[4],
            time_mark,
            latitude_bcd,
            longitude_bcd,
            gps: bytes[22],
            reserved: bytes[23],
            supply_raw: bytes[24],
            bias_raw: [i16_at(bytes, 25), i16_at(bytes, 27), i16_at(bytes, 29)],
            service: bytes[31],
            readings,
        })
    }

    /// The block's bytes: the exact inverse of [`Self::decode`] (for test data and tools).
    pub fn encode(&self) -> [u8; CARD_BLOCK_LEN] {
        let mut bytes = [0u8; CARD_BLOCK_LEN];
        bytes[..4].copy_from_slice(b"L025");
        bytes[4] = self.station;
        let t = &self.time_mark;
        let fields = [
            t.year_of_century(),
            t.month(),
            t.day(),
            t.hour(),
            t.minute(),
            t.second(),
        ];
        for (slot, value) in bytes[5..11].iter_mut().zip(fields) {
            // Every field of an InstrumentTime is at most 99.
            *slot = encode_bcd(value).unwrap_or(0);
        }
        bytes[11..16].copy_from_slice(&self.latitude_bcd);
        bytes[16..22].copy_from_slice(&self.longitude_bcd);
        bytes[22] = self.gps;
        bytes[23] = self.reserved;
        bytes[24] = self.supply_raw;
        for (axis, raw) in self.bias_raw.iter().enumerate() {
            bytes[25 + 2 * axis..27 + 2 * axis].copy_from_slice(&raw.to_le_bytes());
        }
        bytes[31] = self.service;
        for (index, reading) in self.readings.iter().enumerate() {
            let at = CAPTION_LEN + index * READING_LEN;
            for (axis, value) in reading.variation_ut.iter().enumerate() {
                bytes[at + 4 * axis..at + 4 * axis + 4].copy_from_slice(&value.to_le_bytes());
            }
            bytes[at + 12..at + 14].copy_from_slice(&reading.temp_sensor_raw.to_le_bytes());
            bytes[at + 14..at + 16].copy_from_slice(&reading.temp_electronics_raw.to_le_bytes());
        }
        bytes
    }

    /// Bias field X, Y, Z in nT (raw × 2.5, exact).
    pub fn bias_nt(&self) -> [f64; 3] {
        self.bias_raw.map(|raw| f64::from(raw) * 2.5)
    }

    /// Supply voltage, V.
    pub fn supply_v(&self) -> f64 {
        f64::from(self.supply_raw) / 10.0
    }
}

/// A block left out of a card file, and why.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CardProblem {
    #[error("block {index} (byte {offset}) {source}; left out")]
    Bad {
        index: usize,
        offset: usize,
        source: CardBlockError,
    },
    #[error(
        "block {index} (byte {offset}) is truncated: {got} of {CARD_BLOCK_LEN} bytes; left out"
    )]
    Truncated {
        index: usize,
        offset: usize,
        got: usize,
    },
}

/// What a card file holds: the believable blocks with their index, and the others named.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CardFile {
    pub blocks: Vec<(usize, CardBlock)>,
    pub problems: Vec<CardProblem>,
}

/// Reads every block of a card file held in memory. Never fails: a bad or truncated block is
/// a [`CardProblem`] and the reading goes on with the next 512 bytes.
pub fn read_card(bytes: &[u8]) -> CardFile {
    let mut file = CardFile::default();
    for (index, chunk) in bytes.chunks(CARD_BLOCK_LEN).enumerate() {
        let offset = index * CARD_BLOCK_LEN;
        let Ok(block) = <&[u8; CARD_BLOCK_LEN]>::try_from(chunk) else {
            file.problems.push(CardProblem::Truncated {
                index,
                offset,
                got: chunk.len(),
            });
            continue;
        };
        match CardBlock::decode(block) {
            Ok(block) => file.blocks.push((index, block)),
            Err(source) => file.problems.push(CardProblem::Bad {
                index,
                offset,
                source,
            }),
        }
    }
    file
}

/// Whether bytes look like a card file: a first block with the tag, a BCD time mark and a GPS
/// letter where the caption has it (a raw stream of serial frames has its GPS letter at byte
/// 151 and 0 at byte 27 instead).
pub fn looks_like_card(bytes: &[u8]) -> bool {
    bytes.len() >= CAPTION_LEN
        && bytes.starts_with(b"L025")
        && matches!(bytes[22], b'A' | b'P' | b'O' | b'S')
        && bytes[5..11]
            .iter()
            .all(|&b| super::bcd::decode_bcd(b).is_some())
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn block(second: u8) -> CardBlock {
        let mut readings = [CardReading {
            variation_ut: [0.0; 3],
            temp_sensor_raw: 2150,
            temp_electronics_raw: 2875,
        }; CARD_READINGS];
        for (i, r) in readings.iter_mut().enumerate() {
            r.variation_ut = [-23.4 + i as f32 * 1e-4, 0.25, -1.5];
        }
        CardBlock {
            station: 22,
            time_mark: InstrumentTime::new(26, 12, 11, 1, 0, second).expect("valid"),
            latitude_bcd: [0x42, 0x23, 0x00, 0x00, 0x00],
            longitude_bcd: [0x01, 0x33, 0x19, 0x00, 0x00, 0x00],
            gps: b'A',
            reserved: 0,
            supply_raw: 121,
            bias_raw: [-17_760, 124, 17_336],
            service: 0,
            readings,
        }
    }

    #[test]
    fn a_block_decodes_to_its_fields() {
        let bytes = block(3).encode();
        assert_eq!(&bytes[..4], b"L025");
        assert_eq!(bytes[10], 0x03);
        assert_eq!(bytes[22], b'A');
        assert_eq!(i16::from_le_bytes([bytes[25], bytes[26]]), -17_760);
        let first = f32::from_le_bytes([bytes[32], bytes[33], bytes[34], bytes[35]]);
        assert_eq!(first, -23.4);
        assert_eq!(i16::from_le_bytes([bytes[44], bytes[45]]), 2150);
        let decoded = CardBlock::decode(&bytes).expect("believable");
        assert_eq!(decoded, block(3));
        assert_eq!(decoded.bias_nt(), [-44_400.0, 310.0, 43_340.0]);
        assert_eq!(decoded.supply_v(), 12.1);
    }

    #[test]
    fn a_bad_block_is_named_and_the_others_kept() {
        let mut bytes = Vec::new();
        for second in [0, 3, 6, 9] {
            bytes.extend_from_slice(&block(second).encode());
        }
        bytes[512] = b'X'; // block 1's tag
        bytes[3 * 512 + 5] = 0x1A; // block 3's year
        bytes.extend_from_slice(&block(12).encode()[..100]);
        let file = read_card(&bytes);
        let indices: Vec<usize> = file.blocks.iter().map(|(i, _)| *i).collect();
        assert_eq!(indices, [0, 2]);
        let messages: Vec<String> = file.problems.iter().map(ToString::to_string).collect();
        assert_eq!(
            messages,
            [
                "block 1 (byte 512) starts with [58, 30, 32, 35], not the tag \"L025\"; left out",
                "block 3 (byte 1536) byte 5 (year of the time mark) is 0x1A, not a BCD number; left out",
                "block 4 (byte 2048) is truncated: 100 of 512 bytes; left out",
            ]
        );
        let mut nan = block(0).encode();
        nan[32 + 16 * 7 + 4..32 + 16 * 7 + 8].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(matches!(
            CardBlock::decode(&nan),
            Err(CardBlockError::ImplausibleReading {
                reading: 7,
                axis: Axis::Y,
                offset: 148,
                ..
            })
        ));
        assert!(looks_like_card(&bytes));
        assert!(!looks_like_card(b"LemiBin LEMI025 ..."));
    }

    proptest! {
        #[test]
        fn any_bytes_are_read_without_panic(bytes in prop::collection::vec(any::<u8>(), 0..1600)) {
            let file = read_card(&bytes);
            prop_assert_eq!(file.blocks.len() + file.problems.len(), bytes.len().div_ceil(512));
        }

        #[test]
        fn a_block_round_trips(
            station in any::<u8>(),
            second in 0u8..60,
            gps in any::<u8>(),
            supply in any::<u8>(),
            bias in any::<[i16; 3]>(),
            values in prop::collection::vec(-100f32..100.0, 90),
            temps in prop::collection::vec(any::<i16>(), 60),
        ) {
            let mut b = block(second);
            b.station = station;
            b.gps = gps;
            b.supply_raw = supply;
            b.bias_raw = bias;
            for (i, r) in b.readings.iter_mut().enumerate() {
                r.variation_ut = [values[3 * i], values[3 * i + 1], values[3 * i + 2]];
                r.temp_sensor_raw = temps[2 * i];
                r.temp_electronics_raw = temps[2 * i + 1];
            }
            prop_assert_eq!(CardBlock::decode(&b.encode()), Ok(b));
        }
    }
}
