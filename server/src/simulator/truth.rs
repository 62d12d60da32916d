//! The simulator's truth: what the simulated instrument and site really are, read from a TOML
//! file (`taratura simulate --truth FILE`).
//!
//! Every field has a default ([`Truth::default`]), so a file needs only the keys it changes:
//!
//! ```toml
//! [instrument]
//! k2_stored_error = [0.001, 0.0, -0.0005]   # stored K2 = true K2 × (1 + error)
//! [site]
//! f_nt = 47000.0
//! [site.storm]                              # a storm 1 h after start, lasting 2 h
//! amplitude_nt = -400.0
//! start_after_s = 3600.0
//! duration_s = 7200.0
//! ```
//!
//! Unknown keys are refused, so a misspelt key is an error naming it, not a silent default.
//! The truth is never sent to the server through the instrument: a calibration has to find it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use taratura_shared::Axis;
use taratura_shared::coefficients::Coefficients;
use taratura_shared::protocol::ChecksumAlgorithm;
use thiserror::Error;

use super::orientation::OrientationPreset;

/// Why a truth file cannot be used.
#[derive(Debug, Error)]
pub enum TruthError {
    #[error("cannot read truth file {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("truth file {path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("truth: {key} {reason}")]
    Invalid { key: &'static str, reason: String },
}

/// Everything the simulation is built from. See the module docs for the file format.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Truth {
    /// The simulated LEMI-025.
    pub instrument: InstrumentTruth,
    /// The geomagnetic field at the sensor.
    pub site: SiteTruth,
    /// How the sensor sits on its mount at start, and how well a hand sets a preset.
    pub orientation: OrientationTruth,
    /// The reference scalar magnetometer (GSM-90) beside it.
    pub reference: ReferenceTruth,
}

/// The simulated instrument.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InstrumentTruth {
    /// Station number sent in every frame (1‥=255). Default 3.
    pub station: u8,
    /// Serial number answered to "read config". Default 22.
    pub serial_number: u8,
    /// True DAC slopes K1 X, Y, Z (nT/code). Default: the seed report's stored values
    /// 2.11668395996094, 2.17790079116821, −2.14964461326599.
    pub k1_true: [f64; 3],
    /// True ADC slopes K2 X, Y, Z (nT/code). Default: the seed report's −9.33269984670915e-5,
    /// −9.61365149123594e-5, 9.48717788560316e-5.
    pub k2_true: [f64; 3],
    /// Relative error of the K1 held in the instrument's memory at start:
    /// stored = true × (1 + error). Default ±0.05 % (+5e-4, −5e-4, +5e-4).
    pub k1_stored_error: [f64; 3],
    /// Relative error of the stored K2 at start. Default ±0.08 % (+8e-4, −8e-4, +8e-4).
    pub k2_stored_error: [f64; 3],
    /// Stored K1 given outright (overrides `k1_stored_error`).
    pub k1_stored: Option<[f64; 3]>,
    /// Stored K2 given outright (overrides `k2_stored_error`).
    pub k2_stored: Option<[f64; 3]>,
    /// Zero offsets of the three sensor axes (nT), added to the field along each axis.
    /// Default 2.0, −1.5, 1.0. (They cancel in the parallel/antiparallel K1 method.)
    pub offsets_nt: [f64; 3],
    /// Non-orthogonality of the measuring axes (arc-minutes): Y off perpendicular to X in the
    /// XY plane, Z towards X, Z towards Y. Default 1.2, −0.8, 0.5.
    pub non_orthogonality_arcmin: [f64; 3],
    /// White noise of each reading (nT rms, 10 Hz samples). Default 0.015.
    pub noise_nt: f64,
    /// The ADC saturates beyond ±this residual (nT). Default 4000.
    pub measuring_range_nt: f64,
    /// DAC codes stored from the last session, applied at power-on. Default 0, 0, 0.
    pub initial_dac: [i16; 3],
    /// Whether acquisition runs at power-on. Default true.
    pub start_recording: bool,
    /// Acquisition mode at power-on: 1 FLASH, 2 PC, 3 FLASH+PC. Default 3.
    pub acquisition_mode: u8,
    /// Flash card size answered to "check FLASH" (MB). Default 2048.
    pub flash_size_mb: u16,
    /// Free flash space (percent), in every frame. Default 87.
    pub free_flash_percent: u8,
    /// Supply voltage (V), in every frame with 0.1 V resolution. Default 12.4.
    pub supply_v: f64,
    /// Check-byte algorithm of the frames: sum8, sum8-station, xor8, xor8-station, neg-sum8
    /// (the real one is unknown). Default "sum8".
    pub checksum: String,
    /// The thermometers.
    pub temperature: TemperatureTruth,
    /// The digital filter's response to a DAC step.
    pub settling: SettlingTruth,
    /// The firmware's auto-compensation at power-on / start of acquisition.
    pub auto_compensation: AutoCompensationTruth,
    /// The GPS receiver.
    pub gps: GpsTruth,
}

impl Default for InstrumentTruth {
    fn default() -> Self {
        let seed = Coefficients::seed_example();
        Self {
            station: 3,
            serial_number: 22,
            k1_true: Axis::ALL.map(|axis| seed.k1(axis)),
            k2_true: Axis::ALL.map(|axis| seed.k2(axis)),
            k1_stored_error: [5e-4, -5e-4, 5e-4],
            k2_stored_error: [8e-4, -8e-4, 8e-4],
            k1_stored: None,
            k2_stored: None,
            offsets_nt: [2.0, -1.5, 1.0],
            non_orthogonality_arcmin: [1.2, -0.8, 0.5],
            noise_nt: 0.015,
            measuring_range_nt: 4000.0,
            initial_dac: [0, 0, 0],
            start_recording: true,
            acquisition_mode: 3,
            flash_size_mb: 2048,
            free_flash_percent: 87,
            supply_v: 12.4,
            checksum: ChecksumAlgorithm::Sum8.name().to_owned(),
            temperature: TemperatureTruth::default(),
            settling: SettlingTruth::default(),
            auto_compensation: AutoCompensationTruth::default(),
            gps: GpsTruth::default(),
        }
    }
}

/// Sensor (TF) and electronics (TE) temperatures: a mean and a slow sinusoid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TemperatureTruth {
    /// Mean sensor temperature (°C). Default 18.5.
    pub sensor_c: f64,
    /// Mean electronics temperature (°C). Default 22.0.
    pub electronics_c: f64,
    /// Amplitude of the slow variation (°C). Default 0.2.
    pub amplitude_c: f64,
    /// Its period (s). Default 86400.
    pub period_s: f64,
}

impl Default for TemperatureTruth {
    fn default() -> Self {
        Self {
            sensor_c: 18.5,
            electronics_c: 22.0,
            amplitude_c: 0.2,
            period_s: 86_400.0,
        }
    }
}

/// How the output reacts to a DAC step of field `ΔF = K1_true·ΔDAC` at time `t0`: the reading
/// approaches its new value as `ΔF·(1 − e^(−τ/T))` (τ = t − t0, T the time constant), and steps
/// larger than `ringing_threshold_nt` (the filter is only valid for changes under 150 nT in
/// 0.5 s) also ring: `ringing_fraction·ΔF·e^(−τ/T)·sin(2πτ/P)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SettlingTruth {
    /// T (s). Default 0.8: settled to 1e-4 of the step in about 7 s.
    pub time_constant_s: f64,
    /// Ringing amplitude as a fraction of the step. Default 0.05.
    pub ringing_fraction: f64,
    /// Ringing period P (s). Default 1.2.
    pub ringing_period_s: f64,
    /// Steps of at most this field (nT) do not ring. Default 150.
    pub ringing_threshold_nt: f64,
}

impl Default for SettlingTruth {
    fn default() -> Self {
        Self {
            time_constant_s: 0.8,
            ringing_fraction: 0.05,
            ringing_period_s: 1.2,
            ringing_threshold_nt: 150.0,
        }
    }
}

/// At power-on and at each start of acquisition, each axis whose reading is not within
/// ±`keep_below_nt` is compensated (DAC stepped with the stored K1) to within ±`target_nt`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AutoCompensationTruth {
    /// Default 2000 nT (user manual).
    pub keep_below_nt: f64,
    /// Default 4 nT (user manual).
    pub target_nt: f64,
}

impl Default for AutoCompensationTruth {
    fn default() -> Self {
        Self {
            keep_below_nt: 2000.0,
            target_nt: 4.0,
        }
    }
}

/// The GPS receiver: status letter and the position answered to "read GPS".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GpsTruth {
    /// `A`, `P`, `O` or `S`. Default `A` (active).
    pub status: char,
    /// Latitude (°, north positive). Default 42.3833 (L'Aquila observatory).
    pub latitude_deg: f64,
    /// Longitude (°, east positive). Default 13.3167.
    pub longitude_deg: f64,
    /// Altitude (m). Default 682.
    pub altitude_m: f64,
}

impl Default for GpsTruth {
    fn default() -> Self {
        Self {
            status: 'A',
            latitude_deg: 42.3833,
            longitude_deg: 13.3167,
            altitude_m: 682.0,
        }
    }
}

/// The geomagnetic field at the sensor: a fixed direction (inclination, declination) and a
/// magnitude `F + diurnal(t) + storm(t)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SiteTruth {
    /// Mean total field F at the sensor (nT). Default 46 500.
    pub f_nt: f64,
    /// Inclination I (°, down positive). Default 57.
    pub inclination_deg: f64,
    /// Declination D (°, east positive). Default 3.
    pub declination_deg: f64,
    /// Amplitude of the daily variation of F (nT). Default 20.
    pub diurnal_amplitude_nt: f64,
    /// Its period (s). Default 86400.
    pub diurnal_period_s: f64,
    /// UT second of the day at which the daily variation crosses zero upwards. Default 21600
    /// (06:00 UT, so the maximum falls at 12:00 UT).
    pub diurnal_phase_s: f64,
    /// A magnetic storm, if any. Default none (the control interface can start one).
    pub storm: Option<Storm>,
}

impl Default for SiteTruth {
    fn default() -> Self {
        Self {
            f_nt: 46_500.0,
            inclination_deg: 57.0,
            declination_deg: 3.0,
            diurnal_amplitude_nt: 20.0,
            diurnal_period_s: 86_400.0,
            diurnal_phase_s: 21_600.0,
            storm: None,
        }
    }
}

/// A storm: a change of F of up to `amplitude_nt` (negative: the main phase lowers the field)
/// with 3-minute pulsations, from `start_after_s` after the simulator's start for
/// `duration_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Storm {
    /// Default −300 nT.
    pub amplitude_nt: f64,
    /// Default 0 s.
    pub start_after_s: f64,
    /// Default 10 800 s (3 h).
    pub duration_s: f64,
}

impl Default for Storm {
    fn default() -> Self {
        Self {
            amplitude_nt: -300.0,
            start_after_s: 0.0,
            duration_s: 10_800.0,
        }
    }
}

/// The sensor's orientation at start and the accuracy of setting a preset by hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OrientationTruth {
    /// Default `meridian` (X to magnetic north, level).
    pub initial: OrientationPreset,
    /// Each preset set "by hand" is off by a random rotation about each sensor axis with this
    /// standard deviation (arc-minutes). Default 5 (≈ 70 nT transverse). 0 sets presets
    /// exactly. The brass screws (tilts) then correct it.
    pub hand_error_arcmin: f64,
}

impl Default for OrientationTruth {
    fn default() -> Self {
        Self {
            initial: OrientationPreset::Meridian,
            hand_error_arcmin: 5.0,
        }
    }
}

/// The reference scalar magnetometer on its pillar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceTruth {
    /// Site difference ΔF = F at the reference pillar − F at the sensor (nT). Default 1.5.
    pub site_difference_nt: f64,
    /// Noise of the reference readings (nT rms). Default 0.02.
    pub noise_nt: f64,
    /// Quality value qq of the GSM-90 lines (0‥=99). Default 99.
    pub quality: u8,
}

impl Default for ReferenceTruth {
    fn default() -> Self {
        Self {
            site_difference_nt: 1.5,
            noise_nt: 0.02,
            quality: 99,
        }
    }
}

impl Truth {
    /// Reads and checks a truth file.
    pub fn load(path: &Path) -> Result<Truth, TruthError> {
        let text = std::fs::read_to_string(path).map_err(|source| TruthError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml(&text).map_err(|error| match error {
            TruthError::Parse { message, .. } => TruthError::Parse {
                path: path.to_owned(),
                message,
            },
            other => other,
        })
    }

    /// Parses and checks TOML text (a missing key takes its default).
    pub fn from_toml(text: &str) -> Result<Truth, TruthError> {
        let truth: Truth = toml::from_str(text).map_err(|error| TruthError::Parse {
            path: PathBuf::from("<text>"),
            // toml's message names the line, column and key; keep it on one line.
            message: error.to_string().replace('\n', " "),
        })?;
        truth.validate()?;
        Ok(truth)
    }

    /// The check-byte algorithm named by `instrument.checksum`.
    pub fn checksum_algorithm(&self) -> Result<ChecksumAlgorithm, TruthError> {
        self.instrument.checksum.parse().map_err(
            |error: taratura_shared::protocol::checksum::UnknownChecksum| TruthError::Invalid {
                key: "instrument.checksum",
                reason: error.to_string(),
            },
        )
    }

    /// The coefficients in the instrument's memory at start, as float32 values: the seed
    /// report's `.def` with K1 and K2 replaced by the stored ones of this truth.
    pub fn stored_coefficients(&self) -> Coefficients {
        let i = &self.instrument;
        let mut stored = Coefficients::seed_example();
        for axis in Axis::ALL {
            let a = axis.index();
            let k1 = i
                .k1_stored
                .map_or(i.k1_true[a] * (1.0 + i.k1_stored_error[a]), |k1| k1[a]);
            let k2 = i
                .k2_stored
                .map_or(i.k2_true[a] * (1.0 + i.k2_stored_error[a]), |k2| k2[a]);
            stored.set_k1(axis, k1);
            stored.set_k2(axis, k2);
        }
        // The instrument holds float32.
        Coefficients::from_protocol_block(stored.to_protocol_block())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_seed_coefficients_and_documented_site() {
        let truth = Truth::default();
        assert!(truth.validate().is_ok());
        // The report's 15 digits of the float32 values.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs();
        assert!(close(truth.instrument.k1_true[0], 2.116_683_959_960_94));
        assert!(close(truth.instrument.k1_true[2], -2.149_644_613_266));
        assert!(close(truth.instrument.k2_true[1], -9.613_651_491_236e-5));
        assert_eq!(truth.site.f_nt, 46_500.0);
        assert_eq!(truth.site.inclination_deg, 57.0);
        assert_eq!(truth.reference.quality, 99);
        assert_eq!(truth.orientation.initial, OrientationPreset::Meridian);
    }

    #[test]
    fn stored_coefficients_differ_from_truth_by_the_stated_errors() {
        let truth = Truth::default();
        let stored = truth.stored_coefficients();
        for axis in Axis::ALL {
            let a = axis.index();
            let k1_ratio = stored.k1(axis) / truth.instrument.k1_true[a] - 1.0;
            let k2_ratio = stored.k2(axis) / truth.instrument.k2_true[a] - 1.0;
            // float32 rounding: ≤ 6e-8 relative.
            assert!((k1_ratio - truth.instrument.k1_stored_error[a]).abs() < 1e-7);
            assert!((k2_ratio - truth.instrument.k2_stored_error[a]).abs() < 1e-7);
        }
        // The other coefficients are the seed's.
        assert_eq!(stored.ktf0, -236.0);
        // Explicit stored values win.
        let truth =
            Truth::from_toml("[instrument]\nk1_stored = [2.0, 2.1, -2.2]\n").expect("valid truth");
        assert_eq!(truth.stored_coefficients().k1(Axis::Y), 2.1_f32 as f64);
    }

    #[test]
    fn partial_toml_keeps_the_other_defaults() {
        let truth = Truth::from_toml(
            "[site]\nf_nt = 47000.0\n[site.storm]\namplitude_nt = -500.0\n\
             [orientation]\ninitial = \"z_parallel\"\nhand_error_arcmin = 0.0\n",
        )
        .expect("valid truth");
        assert_eq!(truth.site.f_nt, 47_000.0);
        assert_eq!(truth.site.inclination_deg, 57.0);
        let storm = truth.site.storm.expect("storm given");
        assert_eq!(storm.amplitude_nt, -500.0);
        assert_eq!(storm.duration_s, 10_800.0);
        assert_eq!(truth.orientation.initial, OrientationPreset::ZParallel);
        assert_eq!(truth.instrument, InstrumentTruth::default());
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let err = Truth::from_toml("[site]\nf_nT = 47000.0\n").expect_err("misspelt key");
        assert!(err.to_string().contains("f_nT"), "{err}");
        let err = Truth::from_toml("[site]\nf_nt = -1.0\n").expect_err("negative F");
        assert_eq!(err.to_string(), "truth: site.f_nt is -1; it must be > 0");
        let err = Truth::from_toml("[instrument]\nchecksum = \"crc\"\n").expect_err("checksum");
        assert!(err.to_string().contains("instrument.checksum"), "{err}");
        let err = Truth::from_toml("[instrument.gps]\nstatus = \"X\"\n").expect_err("gps");
        assert!(err.to_string().contains("instrument.gps.status"), "{err}");
        let err = Truth::from_toml("[instrument]\nacquisition_mode = 4\n").expect_err("bad mode");
        assert!(err.to_string().contains("acquisition_mode is 4"), "{err}");
    }

    #[test]
    fn toml_round_trip() {
        let mut truth = Truth::default();
        truth.site.storm = Some(Storm::default());
        truth.instrument.k2_stored = Some([1e-4, -1e-4, 9e-5]);
        let text = toml::to_string(&truth).expect("serialisable");
        assert_eq!(Truth::from_toml(&text).expect("valid"), truth);
    }

    #[test]
    fn load_names_the_file() {
        let err = Truth::load(Path::new("/nonexistent/truth.toml")).expect_err("missing");
        assert!(err.to_string().contains("/nonexistent/truth.toml"), "{err}");
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("t.toml");
        std::fs::write(&path, "[site]\ninclination_deg = \"steep\"\n").expect("write");
        let err = Truth::load(&path).expect_err("bad type");
        let text = err.to_string();
        assert!(
            text.contains("t.toml") && text.contains("inclination_deg"),
            "{text}"
        );
    }
}
