//! Checking a [`Truth`]: every value the simulation relies on, each error naming its key.

use taratura_shared::Axis;
use taratura_shared::protocol::{AcquisitionMode, GpsStatus};

use super::truth::{Storm, Truth, TruthError};

impl Truth {
    /// Checks every value the simulation relies on; the error names the key.
    pub fn validate(&self) -> Result<(), TruthError> {
        let i = &self.instrument;
        for axis in Axis::ALL {
            let a = axis.index();
            nonzero_finite("instrument.k1_true", i.k1_true[a])?;
            nonzero_finite("instrument.k2_true", i.k2_true[a])?;
            finite("instrument.k1_stored_error", i.k1_stored_error[a])?;
            finite("instrument.k2_stored_error", i.k2_stored_error[a])?;
            if let Some(k1) = i.k1_stored {
                nonzero_finite("instrument.k1_stored", k1[a])?;
            }
            if let Some(k2) = i.k2_stored {
                finite("instrument.k2_stored", k2[a])?;
            }
            finite("instrument.offsets_nt", i.offsets_nt[a])?;
            let angle = finite(
                "instrument.non_orthogonality_arcmin",
                i.non_orthogonality_arcmin[a],
            )?;
            if angle.abs() > 600.0 {
                return invalid(
                    "instrument.non_orthogonality_arcmin",
                    format!("is {angle}; a sensor is orthogonal to within a few arc-minutes"),
                );
            }
        }
        non_negative("instrument.noise_nt", i.noise_nt)?;
        positive("instrument.measuring_range_nt", i.measuring_range_nt)?;
        if i.station == 0 {
            return invalid("instrument.station", "is 0; stations are 1..=255".into());
        }
        if AcquisitionMode::from_byte(i.acquisition_mode).is_none() {
            return invalid(
                "instrument.acquisition_mode",
                format!(
                    "is {}; expected 1 (FLASH), 2 (PC) or 3 (FLASH+PC)",
                    i.acquisition_mode
                ),
            );
        }
        if i.free_flash_percent > 100 {
            return invalid(
                "instrument.free_flash_percent",
                format!("is {}; a percentage is at most 100", i.free_flash_percent),
            );
        }
        let supply = finite("instrument.supply_v", i.supply_v)?;
        if !(0.0..=25.5).contains(&supply) {
            return invalid(
                "instrument.supply_v",
                format!("is {supply}; the frame holds 0..=25.5 V"),
            );
        }
        self.checksum_algorithm()?;
        let t = &i.temperature;
        for (key, value) in [
            ("instrument.temperature.sensor_c", t.sensor_c),
            ("instrument.temperature.electronics_c", t.electronics_c),
        ] {
            if !(-300.0..=300.0).contains(&finite(key, value)?) {
                return invalid(key, format!("is {value}; the frame holds ±327 °C"));
            }
        }
        non_negative("instrument.temperature.amplitude_c", t.amplitude_c)?;
        positive("instrument.temperature.period_s", t.period_s)?;
        let s = &i.settling;
        non_negative("instrument.settling.time_constant_s", s.time_constant_s)?;
        non_negative("instrument.settling.ringing_fraction", s.ringing_fraction)?;
        positive("instrument.settling.ringing_period_s", s.ringing_period_s)?;
        non_negative(
            "instrument.settling.ringing_threshold_nt",
            s.ringing_threshold_nt,
        )?;
        let ac = &i.auto_compensation;
        positive("instrument.auto_compensation.target_nt", ac.target_nt)?;
        positive(
            "instrument.auto_compensation.keep_below_nt",
            ac.keep_below_nt,
        )?;
        if GpsStatus::from_byte(u8::try_from(i.gps.status).unwrap_or(0)).is_none() {
            return invalid(
                "instrument.gps.status",
                format!("is {:?}; expected 'A', 'P', 'O' or 'S'", i.gps.status),
            );
        }
        let lat = finite("instrument.gps.latitude_deg", i.gps.latitude_deg)?;
        if lat.abs() > 90.0 {
            return invalid(
                "instrument.gps.latitude_deg",
                format!("is {lat}, beyond ±90°"),
            );
        }
        let lon = finite("instrument.gps.longitude_deg", i.gps.longitude_deg)?;
        if lon.abs() > 180.0 {
            return invalid(
                "instrument.gps.longitude_deg",
                format!("is {lon}, beyond ±180°"),
            );
        }
        let alt = finite("instrument.gps.altitude_m", i.gps.altitude_m)?;
        if !(0.0..100_000.0).contains(&alt) {
            return invalid(
                "instrument.gps.altitude_m",
                format!("is {alt}; expected 0 to 99 999.9 m"),
            );
        }

        let site = &self.site;
        positive("site.f_nt", site.f_nt)?;
        let inclination = finite("site.inclination_deg", site.inclination_deg)?;
        if inclination.abs() > 90.0 {
            return invalid(
                "site.inclination_deg",
                format!("is {inclination}, beyond ±90°"),
            );
        }
        finite("site.declination_deg", site.declination_deg)?;
        non_negative("site.diurnal_amplitude_nt", site.diurnal_amplitude_nt)?;
        positive("site.diurnal_period_s", site.diurnal_period_s)?;
        finite("site.diurnal_phase_s", site.diurnal_phase_s)?;
        if let Some(storm) = &site.storm {
            storm.validate(Storm::TRUTH_KEYS)?;
        }
        non_negative(
            "orientation.hand_error_arcmin",
            self.orientation.hand_error_arcmin,
        )?;
        let r = &self.reference;
        finite("reference.site_difference_nt", r.site_difference_nt)?;
        non_negative("reference.noise_nt", r.noise_nt)?;
        if r.quality > 99 {
            return invalid(
                "reference.quality",
                format!("is {}; qq has two digits", r.quality),
            );
        }
        Ok(())
    }
}

impl Storm {
    /// Names of the fields in a truth file.
    pub const TRUTH_KEYS: [&'static str; 3] = [
        "site.storm.amplitude_nt",
        "site.storm.start_after_s",
        "site.storm.duration_s",
    ];
    /// Names of the fields in a control request.
    pub const REQUEST_KEYS: [&'static str; 3] = ["amplitude_nt", "start_after_s", "duration_s"];

    /// Checks the storm's numbers; `keys` name amplitude, start and duration in errors.
    pub fn validate(&self, keys: [&'static str; 3]) -> Result<(), TruthError> {
        finite(keys[0], self.amplitude_nt)?;
        non_negative(keys[1], self.start_after_s)?;
        positive(keys[2], self.duration_s)?;
        Ok(())
    }
}

fn invalid<T>(key: &'static str, reason: String) -> Result<T, TruthError> {
    Err(TruthError::Invalid { key, reason })
}

fn finite(key: &'static str, value: f64) -> Result<f64, TruthError> {
    if value.is_finite() {
        Ok(value)
    } else {
        invalid(key, format!("is {value}, not a finite number"))
    }
}

fn nonzero_finite(key: &'static str, value: f64) -> Result<f64, TruthError> {
    if finite(key, value)? == 0.0 {
        invalid(key, "is 0".into())
    } else {
        Ok(value)
    }
}

fn non_negative(key: &'static str, value: f64) -> Result<f64, TruthError> {
    if finite(key, value)? < 0.0 {
        invalid(key, format!("is {value}; it must be ≥ 0"))
    } else {
        Ok(value)
    }
}

fn positive(key: &'static str, value: f64) -> Result<f64, TruthError> {
    if finite(key, value)? <= 0.0 {
        invalid(key, format!("is {value}; it must be > 0"))
    } else {
        Ok(value)
    }
}
