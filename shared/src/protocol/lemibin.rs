//! "LemiBin", the raw recording format of MagPy (`LEMIBIN`) and its MARTAS collector: one ASCII
//! header line, then one 169-byte record per frame = the 153 frame bytes as received + the PC
//! reception time (six int16: year − 2000, month, day, hour, minute, second; one uint32:
//! microseconds; little-endian). Writing this layout lets an observatory's MagPy tools read our
//! recordings as they are.

use chrono::{DateTime, Datelike, NaiveDate, Timelike, Utc};
use thiserror::Error;

use super::frame::{DataFrame, FRAME_LEN, FrameError, Plausibility};

/// Length of one record.
pub const RECORD_LEN: usize = FRAME_LEN + 6 * 2 + 4;

/// MagPy reads the first 60 bytes as ASCII to recognise the file: the header line must be at
/// least this long so no frame byte falls inside them.
pub const MIN_HEADER_LEN: usize = 60;

/// Longest header line the parser looks for (real ones are about 130 bytes).
const MAX_HEADER_LEN: usize = 1024;

const MAGIC: &str = "LemiBin";

/// Everything after the sensor id, as MARTAS writes it.
const HEADER_TAIL: &str = " [x,y,z,t1,t2] [X,Y,Z,T_sensor,T_elec] [nT,nT,nT,deg_C,deg_C] \
[0.001,0.001,0.001,100,100] <4cb6B8hb30f3BcBcc5hL 169\n";

/// Why a LemiBin file or record cannot be read or written.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LemiBinError {
    #[error("no header line: no newline in the first {0} bytes")]
    NoHeaderLine(usize),
    #[error("header line is not ASCII")]
    HeaderNotAscii,
    #[error("not a LemiBin file: header starts with {0:?}")]
    NotLemiBin(String),
    #[error("header has no sensor id")]
    MissingSensorId,
    #[error("sensor id {0:?} must be non-empty printable ASCII without spaces")]
    BadSensorId(String),
    #[error("header declares {0}-byte records, only {RECORD_LEN} is supported")]
    UnsupportedRecordLength(usize),
    #[error("truncated record at byte offset {offset}: expected {RECORD_LEN} bytes, got {got}")]
    Truncated { offset: usize, got: usize },
    #[error("record at byte offset {offset}: {source}")]
    BadFrame {
        offset: usize,
        #[source]
        source: FrameError,
    },
    #[error("PC time year {0} is outside what the record can hold")]
    YearOutOfRange(i32),
    #[error("PC time {0:?} is not a calendar time")]
    InvalidPcTime(PcTime),
}

/// The header of a LemiBin file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LemiBinHeader {
    /// Sensor id, e.g. `LEMI025_22_0003`.
    pub sensor_id: String,
}

impl LemiBinHeader {
    /// A header for a sensor id, checked (non-empty printable ASCII, no spaces).
    pub fn new(sensor_id: &str) -> Result<Self, LemiBinError> {
        let valid = !sensor_id.is_empty() && sensor_id.bytes().all(|b| b.is_ascii_graphic());
        if !valid {
            return Err(LemiBinError::BadSensorId(sensor_id.into()));
        }
        Ok(Self {
            sensor_id: sensor_id.into(),
        })
    }

    /// The header line exactly as MARTAS writes it, `\n` included (always longer than
    /// [`MIN_HEADER_LEN`]).
    pub fn encode(&self) -> String {
        format!("{MAGIC} {}{HEADER_TAIL}", self.sensor_id)
    }

    /// Reads the header line at the start of a file; returns it and its length in bytes
    /// (`\n` included), where the first record starts. Only the `LemiBin` word and the sensor
    /// id are required; a record length, if the last word declares one, must be 169.
    pub fn parse(bytes: &[u8]) -> Result<(Self, usize), LemiBinError> {
        let window = &bytes[..bytes.len().min(MAX_HEADER_LEN)];
        let end = window
            .iter()
            .position(|&b| b == b'\n')
            .ok_or(LemiBinError::NoHeaderLine(MAX_HEADER_LEN))?;
        let line = std::str::from_utf8(&window[..end])
            .ok()
            .filter(|line| line.is_ascii())
            .ok_or(LemiBinError::HeaderNotAscii)?;
        let mut words = line.split_ascii_whitespace();
        let magic = words.next().unwrap_or_default();
        if magic != MAGIC {
            return Err(LemiBinError::NotLemiBin(line.chars().take(20).collect()));
        }
        let sensor_id = words.next().ok_or(LemiBinError::MissingSensorId)?;
        if let Some(declared) = words.last().and_then(|word| word.parse::<usize>().ok())
            && declared != RECORD_LEN
        {
            return Err(LemiBinError::UnsupportedRecordLength(declared));
        }
        Ok((Self::new(sensor_id)?, end + 1))
    }
}

/// When the PC received a frame, as the record stores it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PcTime {
    /// Year − 2000.
    pub year_since_2000: i16,
    /// Month, 1‥=12.
    pub month: i16,
    /// Day of the month.
    pub day: i16,
    /// Hour (UTC).
    pub hour: i16,
    /// Minute.
    pub minute: i16,
    /// Second.
    pub second: i16,
    /// Microseconds within the second.
    pub microsecond: u32,
}

impl PcTime {
    /// The stored form of a UTC time (microsecond resolution, the rest truncated).
    pub fn from_utc(time: &DateTime<Utc>) -> Result<Self, LemiBinError> {
        let year = time.year();
        let year_since_2000 =
            i16::try_from(year - 2000).map_err(|_| LemiBinError::YearOutOfRange(year))?;
        // Month, day, hour, minute, second are all below 60: the casts cannot truncate.
        Ok(Self {
            year_since_2000,
            month: time.month() as i16,
            day: time.day() as i16,
            hour: time.hour() as i16,
            minute: time.minute() as i16,
            second: time.second() as i16,
            // A leap second shows as nanoseconds ≥ 10⁹: keep it within the second.
            microsecond: (time.nanosecond() / 1000).min(999_999),
        })
    }

    /// The time, if the fields make one.
    pub fn to_utc(&self) -> Result<DateTime<Utc>, LemiBinError> {
        let field = |value: i16| u32::try_from(value).ok();
        let naive = (|| {
            NaiveDate::from_ymd_opt(
                2000 + i32::from(self.year_since_2000),
                field(self.month)?,
                field(self.day)?,
            )?
            .and_hms_micro_opt(
                field(self.hour)?,
                field(self.minute)?,
                field(self.second)?,
                self.microsecond,
            )
        })();
        naive
            .map(|naive| naive.and_utc())
            .ok_or(LemiBinError::InvalidPcTime(*self))
    }

    fn encode_into(&self, out: &mut [u8; 16]) {
        let shorts = [
            self.year_since_2000,
            self.month,
            self.day,
            self.hour,
            self.minute,
            self.second,
        ];
        for (chunk, value) in out.chunks_exact_mut(2).zip(shorts) {
            chunk.copy_from_slice(&value.to_le_bytes());
        }
        out[12..16].copy_from_slice(&self.microsecond.to_le_bytes());
    }

    fn decode(bytes: &[u8]) -> Self {
        let short = |at: usize| i16::from_le_bytes([bytes[at], bytes[at + 1]]);
        Self {
            year_since_2000: short(0),
            month: short(2),
            day: short(4),
            hour: short(6),
            minute: short(8),
            second: short(10),
            microsecond: u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]),
        }
    }
}

/// One record: a frame and when the PC received it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LemiBinRecord {
    /// The frame as received.
    pub frame: DataFrame,
    /// When the PC received it.
    pub pc_time: PcTime,
}

impl LemiBinRecord {
    /// The 169 bytes of the record.
    pub fn encode(&self) -> [u8; RECORD_LEN] {
        let mut bytes = [0u8; RECORD_LEN];
        bytes[..FRAME_LEN].copy_from_slice(&self.frame.encode());
        let mut time = [0u8; 16];
        self.pc_time.encode_into(&mut time);
        bytes[FRAME_LEN..].copy_from_slice(&time);
        bytes
    }

    /// Reads a record; the frame must be believable.
    pub fn decode(
        bytes: &[u8; RECORD_LEN],
        plausibility: &Plausibility,
    ) -> Result<Self, FrameError> {
        let mut frame = [0u8; FRAME_LEN];
        frame.copy_from_slice(&bytes[..FRAME_LEN]);
        Ok(Self {
            frame: DataFrame::decode_with(&frame, plausibility)?,
            pc_time: PcTime::decode(&bytes[FRAME_LEN..]),
        })
    }
}

/// Reads the records of a whole LemiBin file held in memory.
///
/// Yields one `Result` per record; a truncated last record is an error naming its offset, after
/// which the reader ends. A record whose frame is not believable is an error too (the file
/// should only hold frames that were accepted when recorded), but reading goes on after it.
#[derive(Debug, Clone)]
pub struct LemiBinReader<'a> {
    header: LemiBinHeader,
    bytes: &'a [u8],
    offset: usize,
    plausibility: Plausibility,
}

impl<'a> LemiBinReader<'a> {
    /// Parses the header; records follow.
    pub fn new(bytes: &'a [u8]) -> Result<Self, LemiBinError> {
        Self::with_plausibility(bytes, Plausibility::default())
    }

    /// [`Self::new`] with other plausibility limits for the frames.
    pub fn with_plausibility(
        bytes: &'a [u8],
        plausibility: Plausibility,
    ) -> Result<Self, LemiBinError> {
        let (header, offset) = LemiBinHeader::parse(bytes)?;
        Ok(Self {
            header,
            bytes,
            offset,
            plausibility,
        })
    }

    /// The file's header.
    pub fn header(&self) -> &LemiBinHeader {
        &self.header
    }

    /// Byte offset in the file of the next record.
    pub fn offset(&self) -> usize {
        self.offset
    }
}

impl Iterator for LemiBinReader<'_> {
    type Item = Result<LemiBinRecord, LemiBinError>;

    fn next(&mut self) -> Option<Self::Item> {
        let offset = self.offset;
        let rest = self.bytes.get(offset..).filter(|rest| !rest.is_empty())?;
        let Some(record) = rest
            .get(..RECORD_LEN)
            .and_then(|bytes| <&[u8; RECORD_LEN]>::try_from(bytes).ok())
        else {
            self.offset = self.bytes.len();
            return Some(Err(LemiBinError::Truncated {
                offset,
                got: rest.len(),
            }));
        };
        self.offset += RECORD_LEN;
        Some(
            LemiBinRecord::decode(record, &self.plausibility)
                .map_err(|source| LemiBinError::BadFrame { offset, source }),
        )
    }
}
