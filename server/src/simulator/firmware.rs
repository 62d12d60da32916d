//! The instrument's firmware: the command table of the protocol sheet, applied to the model.
//!
//! A command whose precondition does not hold (DAC changes, stop and coefficients 1 need
//! acquisition running; everything else needs it stopped) is ignored without an answer, as
//! the firmware does, and counted. Starting acquisition runs the auto-compensation.

use std::collections::VecDeque;

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use taratura_shared::protocol::{
    AcquisitionMode, Answer, Command, GpsPosition, InstrumentTime, Precondition, RecorderState,
};

use super::clock::utc_of;
use super::model::InstrumentModel;
use super::truth::{GpsTruth, Truth};

/// How many recent commands the log keeps.
const COMMAND_LOG_LEN: usize = 64;

/// What happened to a received command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CommandFate {
    /// Obeyed.
    Applied,
    /// Ignored: it needs acquisition running.
    IgnoredNotRecording,
    /// Ignored: it needs acquisition stopped.
    IgnoredRecording,
}

/// One entry of the command log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandLogEntry {
    /// Virtual time of reception.
    pub time: DateTime<Utc>,
    /// Command code byte.
    pub code: u8,
    /// Its name and payload, e.g. `SetDac { axis: Z, code: 1700 }`.
    pub command: String,
    pub fate: CommandFate,
}

/// Counters of the firmware.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FirmwareCounters {
    /// Commands received (complete and well-formed).
    pub commands: u64,
    /// Commands ignored because of their precondition.
    pub ignored: u64,
    /// DAC commands applied.
    pub dac_applied: u64,
    /// DAC commands ignored (acquisition stopped).
    pub dac_ignored: u64,
    /// Coefficient blocks written.
    pub coefficient_writes: u64,
    /// Frames produced (before any fault).
    pub frames: u64,
    /// Frames not produced because the simulator fell behind the clock.
    pub frames_skipped: u64,
}

/// The firmware's state.
#[derive(Debug, Clone)]
pub struct Firmware {
    recording: bool,
    mode: AcquisitionMode,
    /// Instrument clock − true time, whole seconds (set by command 0x32).
    clock_offset_s: i64,
    /// `None` if the truth's position does not fit the answer.
    gps: Option<GpsPosition>,
    serial_number: u8,
    flash_size_mb: u16,
    free_flash_percent: u8,
    supply_raw: u8,
    counters: FirmwareCounters,
    log: VecDeque<CommandLogEntry>,
}

impl Firmware {
    /// The firmware of a truth at power-on (runs the auto-compensation when acquisition starts
    /// at power-on).
    pub fn power_on(truth: &Truth, model: &mut InstrumentModel, t: f64) -> Self {
        let i = &truth.instrument;
        let recording = i.start_recording;
        if recording {
            model.auto_compensate(t);
        }
        Self {
            recording,
            mode: AcquisitionMode::from_byte(i.acquisition_mode)
                .unwrap_or(AcquisitionMode::FlashAndPc),
            clock_offset_s: 0,
            gps: gps_position(&i.gps),
            serial_number: i.serial_number,
            flash_size_mb: i.flash_size_mb,
            free_flash_percent: i.free_flash_percent,
            supply_raw: (i.supply_v * 10.0).round() as u8,
            counters: FirmwareCounters::default(),
            log: VecDeque::new(),
        }
    }

    /// Whether acquisition runs (frames are sent).
    pub fn is_recording(&self) -> bool {
        self.recording
    }

    /// The acquisition mode.
    pub fn mode(&self) -> AcquisitionMode {
        self.mode
    }

    /// Instrument clock − true time (whole seconds), as set by "set time".
    pub fn clock_offset_s(&self) -> i64 {
        self.clock_offset_s
    }

    /// Puts back the state a running instrument keeps while the PC's side restarts (no
    /// power cycle: no auto-compensation). Counters and the command log start anew: they
    /// describe this run of the simulator.
    pub fn resume(&mut self, recording: bool, mode: AcquisitionMode, clock_offset_s: i64) {
        self.recording = recording;
        self.mode = mode;
        self.clock_offset_s = clock_offset_s;
    }

    /// Counters so far.
    pub fn counters(&self) -> FirmwareCounters {
        self.counters
    }

    /// Counts a produced frame.
    pub fn count_frame(&mut self) {
        self.counters.frames += 1;
    }

    /// Counts frames not produced.
    pub fn count_skipped_frames(&mut self, frames: u64) {
        self.counters.frames_skipped += frames;
    }

    /// The recent commands, oldest first.
    pub fn log(&self) -> impl Iterator<Item = &CommandLogEntry> {
        self.log.iter()
    }

    /// The instrument clock at true time `t` (whole seconds; offset by a "set time"), or
    /// `None` outside 2000‥=2099, which its two-digit year cannot show.
    pub fn clock_time(&self, t: f64) -> Option<InstrumentTime> {
        let second = t.floor() as i64 + self.clock_offset_s;
        let time = DateTime::from_timestamp(second, 0)?;
        InstrumentTime::from_naive(&time.naive_utc()).ok()
    }

    /// Obeys a command received at true time `t`; returns the answer, if any.
    pub fn handle(
        &mut self,
        command: Command,
        model: &mut InstrumentModel,
        t: f64,
    ) -> Option<Answer> {
        self.counters.commands += 1;
        let precondition = command.code().precondition();
        let fate = match (precondition, self.recording) {
            (Precondition::Recording, false) => CommandFate::IgnoredNotRecording,
            (Precondition::Stopped, true) => CommandFate::IgnoredRecording,
            _ => CommandFate::Applied,
        };
        self.log_command(command, fate, t);
        if fate != CommandFate::Applied {
            self.counters.ignored += 1;
            if matches!(command, Command::SetDac { .. }) {
                self.counters.dac_ignored += 1;
            }
            return None;
        }
        match command {
            Command::ReadConfig => Some(Answer::Config {
                serial_number: self.serial_number,
            }),
            Command::ReadTime => self.clock_time(t).map(Answer::Time),
            Command::SetTime(time) => {
                if let Ok(set) = time.to_utc() {
                    self.clock_offset_s = set.timestamp() - t.floor() as i64;
                }
                Some(Answer::TimeSet(time))
            }
            Command::SetAcquisitionMode(mode) => {
                self.mode = mode;
                Some(Answer::AcquisitionModeSet(mode))
            }
            Command::ReadCoefficients1 => Some(Answer::Coefficients1 {
                mode: self.mode,
                supply_raw: self.supply_raw,
                state: RecorderState::Recording,
            }),
            Command::SetCoefficients2(block) => {
                model.set_stored(block);
                self.counters.coefficient_writes += 1;
                Some(Answer::Coefficients2Set)
            }
            Command::ReadCoefficients2 => {
                Some(Answer::Coefficients2(model.stored().to_protocol_block()))
            }
            Command::ReadGps => self.gps.map(Answer::Gps),
            Command::StopAcquisition => {
                self.recording = false;
                None
            }
            Command::StartAcquisition => {
                self.recording = true;
                model.auto_compensate(t);
                Some(Answer::Started)
            }
            Command::CheckFlash => Some(Answer::Flash {
                size_mb: self.flash_size_mb,
                free: self.free_flash_percent,
            }),
            Command::SetDac { axis, code } => {
                model.set_dac(axis, code, t);
                self.counters.dac_applied += 1;
                None
            }
        }
    }

    fn log_command(&mut self, command: Command, fate: CommandFate, t: f64) {
        if self.log.len() == COMMAND_LOG_LEN {
            self.log.pop_front();
        }
        let description = match command {
            // 20 floats make an unreadable log line.
            Command::SetCoefficients2(_) => "SetCoefficients2([..20 floats])".to_owned(),
            other => format!("{other:?}"),
        };
        self.log.push_back(CommandLogEntry {
            time: utc_of(t),
            code: command.code().byte(),
            command: description,
            fate,
        });
    }
}

/// The position answered to "read GPS". The digit layout is not documented; the simulator
/// sends latitude as `DD MM.mmmmmm` (10 digits: degrees, minutes × 10⁶), longitude as
/// `DDD MM.mmmmmmm` (12 digits: degrees, minutes × 10⁷), altitude as metres × 10 (6 digits),
/// absolute values (no hemisphere).
pub fn gps_position(gps: &GpsTruth) -> Option<GpsPosition> {
    let degrees_minutes = |value: f64, minute_digits: u32| {
        let value = value.abs();
        let degrees = value.trunc();
        let minutes = ((value - degrees) * 60.0 * 10f64.powi(minute_digits as i32 - 2)).round();
        (degrees as u64, minutes as u64)
    };
    let (lat_deg, lat_min) = degrees_minutes(gps.latitude_deg, 8);
    let (lon_deg, lon_min) = degrees_minutes(gps.longitude_deg, 9);
    let latitude = format!("{lat_deg:02}{lat_min:08}");
    let longitude = format!("{lon_deg:03}{lon_min:09}");
    let altitude = format!("{:06}", (gps.altitude_m * 10.0).round() as u64);
    let mut lat = [0u8; 5];
    let mut lon = [0u8; 6];
    let mut alt = [0u8; 3];
    pack_bcd(&latitude, &mut lat);
    pack_bcd(&longitude, &mut lon);
    pack_bcd(&altitude, &mut alt);
    GpsPosition::from_bcd(lat, lon, alt).ok()
}

/// Packs decimal digits two per byte, most significant first; extra digits are dropped.
fn pack_bcd(digits: &str, out: &mut [u8]) {
    let nibbles: Vec<u8> = digits
        .bytes()
        .map(|d| d.wrapping_sub(b'0') & 0x0F)
        .collect();
    for (byte, pair) in out.iter_mut().zip(nibbles.chunks(2)) {
        *byte = (pair[0] << 4) | pair.get(1).copied().unwrap_or(0);
    }
}

#[cfg(test)]
#[path = "firmware_tests.rs"]
mod tests;
