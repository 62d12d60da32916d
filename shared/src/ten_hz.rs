//! The 10 Hz readings of any of the LEMI-025's files — a LemiBin recording, a compact-flash
//! card file, a 10 Hz text file — in one form, for converting to IAGA-2002, ImagCDF or
//! LemiBin. The format is told by the content ([`InputFormat::detect`]).

use chrono::{DateTime, TimeDelta, Utc};
use thiserror::Error;

use crate::convert::{FieldSample, TemperatureSample};
use crate::protocol::card::{CARD_READINGS, looks_like_card, read_card};
use crate::protocol::text::{looks_like_text, read_text};
use crate::protocol::{
    AcquisitionMode, ChecksumAlgorithm, DataFrame, GpsStatus, InstrumentTime, LemiBinError,
    LemiBinHeader, LemiBinReader, LemiBinRecord, PcTime, READINGS_PER_FRAME, TimeError,
};

/// The instrument's files this reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputFormat {
    /// MagPy's raw recording (what the server records).
    LemiBin,
    /// The compact-flash card's 512-byte blocks.
    Card,
    /// The vendor program's 10 Hz text lines.
    Text,
}

impl InputFormat {
    /// The format of a file's bytes, if it is one of the three.
    pub fn detect(bytes: &[u8]) -> Option<InputFormat> {
        if bytes.starts_with(b"LemiBin") {
            Some(InputFormat::LemiBin)
        } else if looks_like_card(bytes) {
            Some(InputFormat::Card)
        } else if looks_like_text(bytes) {
            Some(InputFormat::Text)
        } else {
            None
        }
    }

    /// Seconds between a time as the file gives it and the reading: 0.3 s for the GPS marks
    /// of LemiBin frames and card blocks (the vendor's shift), 0 for the text files, whose
    /// times the vendor's program wrote (whether it had applied the shift is to be confirmed
    /// on a real file).
    pub fn default_time_shift_s(self) -> f64 {
        match self {
            InputFormat::LemiBin | InputFormat::Card => 0.3,
            InputFormat::Text => 0.0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            InputFormat::LemiBin => "LemiBin recording",
            InputFormat::Card => "compact-flash card file",
            InputFormat::Text => "10 Hz text file",
        }
    }
}

/// One 10 Hz reading in physical units with the status the file gives with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// When it was measured (the file's time, less the shift).
    pub time: DateTime<Utc>,
    /// Variation X, Y, Z, nT (for a text file: its values).
    pub variation_nt: [f64; 3],
    /// Compensation (bias) field X, Y, Z, nT (0 for a text file, which has none).
    pub bias_nt: [f64; 3],
    /// Sensor (TF) and electronics (TE) temperatures, °C.
    pub temperature_c: [f64; 2],
    /// Supply voltage, V.
    pub supply_v: f64,
    /// GPS status letter.
    pub gps: u8,
    /// The station number, if the file has one.
    pub station: Option<u8>,
    /// DAC codes, if the file has them (only LemiBin frames do).
    pub dac_codes: Option<[i16; 3]>,
}

impl Reading {
    /// Full field along each axis: variation − bias (MagPy's convention).
    pub fn field_nt(&self) -> [f64; 3] {
        [0, 1, 2].map(|axis| self.variation_nt[axis] - self.bias_nt[axis])
    }
}

/// Why a file gives no readings.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TenHzError {
    #[error("the time shift {0} s must be a number of seconds within ±3600")]
    BadTimeShift(f64),
    #[error("not a LemiBin recording: {0}")]
    LemiBin(#[from] LemiBinError),
    #[error("the time mark {time_mark}: {source}")]
    Time {
        time_mark: String,
        source: TimeError,
    },
    #[error("no readable {format}: {first}")]
    NothingReadable { format: &'static str, first: String },
    #[error("not a LemiBin recording, compact-flash card file or 10 Hz text file of the LEMI-025")]
    Unknown,
}

/// The readings of one file.
#[derive(Debug, Clone, PartialEq)]
pub struct TenHzRecording {
    pub format: InputFormat,
    /// The LemiBin header's sensor id, if the file has one.
    pub sensor_id: Option<String>,
    pub readings: Vec<Reading>,
    /// Parts of the file left out (bad or truncated card blocks, lines that are not readings),
    /// each named; the rest was read.
    pub problems: Vec<String>,
}

fn shift_of(time_shift_s: f64) -> Result<TimeDelta, TenHzError> {
    if !time_shift_s.is_finite() || time_shift_s.abs() > 3600.0 {
        return Err(TenHzError::BadTimeShift(time_shift_s));
    }
    Ok(TimeDelta::nanoseconds((time_shift_s * 1e9).round() as i64))
}

impl TenHzRecording {
    /// Reads a file of a known format; `time_shift_s` is taken off the file's times.
    pub fn read(bytes: &[u8], format: InputFormat, time_shift_s: f64) -> Result<Self, TenHzError> {
        let shift = shift_of(time_shift_s)?;
        match format {
            InputFormat::LemiBin => Self::from_lemibin(bytes, shift),
            InputFormat::Card => Self::from_card(bytes, shift),
            InputFormat::Text => Self::from_text(bytes, shift),
        }
    }

    /// Reads a file whose format its content tells.
    pub fn read_any(bytes: &[u8], time_shift_s: Option<f64>) -> Result<Self, TenHzError> {
        let format = InputFormat::detect(bytes).ok_or(TenHzError::Unknown)?;
        Self::read(
            bytes,
            format,
            time_shift_s.unwrap_or(format.default_time_shift_s()),
        )
    }

    fn from_lemibin(bytes: &[u8], shift: TimeDelta) -> Result<Self, TenHzError> {
        let reader = LemiBinReader::new(bytes)?;
        let sensor_id = Some(reader.header().sensor_id.clone());
        let mut readings = Vec::new();
        for record in reader {
            let frame = record?.frame;
            let samples = frame.samples(shift).map_err(|source| TenHzError::Time {
                time_mark: frame.time_mark.to_string(),
                source,
            })?;
            readings.extend(samples.iter().map(|sample| Reading {
                time: sample.time,
                variation_nt: sample.variation_nt,
                bias_nt: sample.bias_nt,
                temperature_c: [frame.temp_sensor_c(), frame.temp_electronics_c()],
                supply_v: frame.supply_v(),
                gps: frame.gps.byte(),
                station: Some(frame.station),
                dac_codes: Some(frame.dac_codes),
            }));
        }
        Ok(Self {
            format: InputFormat::LemiBin,
            sensor_id,
            readings,
            problems: Vec::new(),
        })
    }

    fn from_card(bytes: &[u8], shift: TimeDelta) -> Result<Self, TenHzError> {
        let card = read_card(bytes);
        let problems: Vec<String> = card.problems.iter().map(ToString::to_string).collect();
        if card.blocks.is_empty() {
            return Err(TenHzError::NothingReadable {
                format: InputFormat::Card.name(),
                first: problems
                    .first()
                    .cloned()
                    .unwrap_or_else(|| "the file is empty".into()),
            });
        }
        let mut readings = Vec::with_capacity(card.blocks.len() * CARD_READINGS);
        for (_, block) in &card.blocks {
            let mark = block
                .time_mark
                .to_utc()
                .map_err(|source| TenHzError::Time {
                    time_mark: block.time_mark.to_string(),
                    source,
                })?;
            let bias_nt = block.bias_nt();
            for (i, reading) in block.readings.iter().enumerate() {
                readings.push(Reading {
                    time: mark + TimeDelta::milliseconds(100 * i as i64) - shift,
                    variation_nt: reading.variation_ut.map(|ut| f64::from(ut) * 1000.0),
                    bias_nt,
                    temperature_c: [
                        f64::from(reading.temp_sensor_raw) / 100.0,
                        f64::from(reading.temp_electronics_raw) / 100.0,
                    ],
                    supply_v: block.supply_v(),
                    gps: block.gps,
                    station: Some(block.station),
                    dac_codes: None,
                });
            }
        }
        Ok(Self {
            format: InputFormat::Card,
            sensor_id: None,
            readings,
            problems,
        })
    }

    fn from_text(bytes: &[u8], shift: TimeDelta) -> Result<Self, TenHzError> {
        let text = read_text(bytes);
        let problems: Vec<String> = text.problems.iter().map(ToString::to_string).collect();
        if text.readings.is_empty() {
            return Err(TenHzError::NothingReadable {
                format: InputFormat::Text.name(),
                first: problems
                    .first()
                    .cloned()
                    .unwrap_or_else(|| "the file is empty".into()),
            });
        }
        let readings = text
            .readings
            .iter()
            .map(|(_, line)| Reading {
                time: line.time.and_utc() - shift,
                variation_nt: line.field_nt,
                bias_nt: [0.0; 3],
                temperature_c: [line.temp_sensor_c, line.temp_electronics_c],
                supply_v: line.supply_v,
                gps: line.gps,
                station: None,
                dac_codes: None,
            })
            .collect();
        Ok(Self {
            format: InputFormat::Text,
            sensor_id: None,
            readings,
            problems,
        })
    }

    /// The full field of every reading, for the filters.
    pub fn field_samples(&self) -> Vec<FieldSample> {
        self.readings
            .iter()
            .map(|r| FieldSample {
                time: r.time,
                field_nt: r.field_nt(),
            })
            .collect()
    }

    /// The temperatures of every reading, for the filters.
    pub fn temperature_samples(&self) -> Vec<TemperatureSample> {
        self.readings
            .iter()
            .map(|r| TemperatureSample {
                time: r.time,
                celsius: r.temperature_c,
            })
            .collect()
    }

    /// The station number, if every reading that has one agrees.
    pub fn instrument_station(&self) -> Option<u8> {
        let mut stations = self.readings.iter().filter_map(|r| r.station);
        let first = stations.next()?;
        stations.all(|s| s == first).then_some(first)
    }

    /// The sensor id to name the data by: the LemiBin header's, else `LEMI025_<station>` (or
    /// `LEMI025` without a station).
    pub fn sensor_id(&self) -> String {
        self.sensor_id
            .clone()
            .unwrap_or_else(|| match self.instrument_station() {
                Some(station) => format!("LEMI025_{station}"),
                None => "LEMI025".to_string(),
            })
    }

    /// The readings as a LemiBin recording: one frame a second of ten readings, its GPS mark
    /// `time_shift_s` after its first reading. A second without all ten readings on the 0.1 s
    /// grid, or whose values a frame cannot hold, is left out and named. What a frame holds
    /// that the file does not is written as: DAC codes 0 (card and text files have none), bias
    /// 0 (text), mode FLASH (card) or PC (LemiBin, text), free flash 0 %, TF and TE of the
    /// second's first reading, the check byte by the sum of
    /// the bytes, and the GPS mark as the PC time.
    pub fn to_lemibin(
        &self,
        sensor_id: &str,
        time_shift_s: f64,
    ) -> Result<(Vec<u8>, Vec<String>), TenHzError> {
        let shift = shift_of(time_shift_s)?;
        let shift_ns = shift.num_nanoseconds().unwrap_or(0);
        let header = LemiBinHeader::new(sensor_id)?;
        let mut out = header.encode().into_bytes();
        let mut problems = Vec::new();
        // Readings by the second of their mark: (second, tenth) → reading.
        let mut slots: Vec<(i64, i64, &Reading)> = Vec::with_capacity(self.readings.len());
        for reading in &self.readings {
            let Some(ns) = reading.time.timestamp_nanos_opt() else {
                problems.push(format!(
                    "the reading of {} is out of range; left out",
                    reading.time
                ));
                continue;
            };
            let mark_ns = ns + shift_ns;
            if mark_ns.rem_euclid(100_000_000) != 0 {
                problems.push(format!(
                    "the reading of {} is not on the 0.1 s grid of its GPS mark; left out",
                    reading.time.to_rfc3339()
                ));
                continue;
            }
            let tenths = mark_ns.div_euclid(100_000_000);
            slots.push((tenths.div_euclid(10), tenths.rem_euclid(10), reading));
        }
        slots.sort_by_key(|(second, tenth, _)| (*second, *tenth));
        for group in slots.chunk_by(|a, b| a.0 == b.0) {
            let second = group[0].0;
            let mark = DateTime::<Utc>::from_timestamp(second, 0).unwrap_or_default();
            let tenths: Vec<i64> = group.iter().map(|(_, t, _)| *t).collect();
            if tenths != (0..READINGS_PER_FRAME as i64).collect::<Vec<_>>() {
                problems.push(format!(
                    "the second of the GPS mark {} has {} readings, not one at each tenth; left out",
                    mark.format("%Y-%m-%d %H:%M:%S"),
                    group.len()
                ));
                continue;
            }
            match frame_of(group.iter().map(|(_, _, r)| *r), mark, self.format) {
                Ok(frame) => {
                    let pc_time = PcTime::from_utc(&mark)?;
                    out.extend_from_slice(&LemiBinRecord { frame, pc_time }.encode());
                }
                Err(why) => problems.push(format!(
                    "the second of the GPS mark {}: {why}; left out",
                    mark.format("%Y-%m-%d %H:%M:%S")
                )),
            }
        }
        Ok((out, problems))
    }
}

fn raw_i16(value: f64, scale: f64, what: &str) -> Result<i16, String> {
    let raw = (value * scale).round();
    if raw.is_finite() && raw >= f64::from(i16::MIN) && raw <= f64::from(i16::MAX) {
        Ok(raw as i16)
    } else {
        Err(format!("{what} {value} does not fit the frame"))
    }
}

fn frame_of<'a>(
    readings: impl Iterator<Item = &'a Reading>,
    mark: DateTime<Utc>,
    format: InputFormat,
) -> Result<DataFrame, String> {
    let readings: Vec<&Reading> = readings.collect();
    let first = readings[0];
    let time_mark = InstrumentTime::from_naive(&mark.naive_utc()).map_err(|e| e.to_string())?;
    let gps = GpsStatus::from_byte(first.gps)
        .ok_or_else(|| format!("GPS status {} is not A, P, O or S", first.gps))?;
    let mut readings_ut = [[0f32; 3]; READINGS_PER_FRAME];
    for (slot, reading) in readings_ut.iter_mut().zip(&readings) {
        *slot = reading.variation_nt.map(|nt| (nt / 1000.0) as f32);
    }
    let bias = |axis: usize| raw_i16(first.bias_nt[axis], 0.4, "the bias field");
    let supply = (first.supply_v * 10.0).round();
    if !(0.0..=255.0).contains(&supply) {
        return Err(format!(
            "the supply voltage {} V does not fit the frame",
            first.supply_v
        ));
    }
    Ok(DataFrame {
        station: first.station.unwrap_or(0),
        time_mark,
        temp_sensor_raw: raw_i16(first.temperature_c[0], 100.0, "the sensor temperature")?,
        temp_electronics_raw: raw_i16(
            first.temperature_c[1],
            100.0,
            "the electronics temperature",
        )?,
        dac_codes: first.dac_codes.unwrap_or([0; 3]),
        bias_raw: [bias(0)?, bias(1)?, bias(2)?],
        reserved: 0,
        readings_ut,
        mode: match format {
            InputFormat::Card => AcquisitionMode::Flash,
            InputFormat::LemiBin | InputFormat::Text => AcquisitionMode::Pc,
        },
        free_flash_percent: 0,
        supply_raw: supply as u8,
        gps,
        checksum: 0,
    }
    .with_checksum(ChecksumAlgorithm::Sum8))
}

#[cfg(test)]
mod tests;
