//! Writing a line back in the instruments' layouts (for simulators and round-trip tests).

use std::fmt;

use chrono::{Datelike, NaiveTime, Timelike};

use super::line::{ReferenceLine, ReferenceTime};

impl fmt::Display for ReferenceLine {
    /// The line as the instrument sends it, without line end: F with two decimals (the
    /// instruments' 0.01 nT resolution), a quality figure as two digits, else a gradient with
    /// two decimals. A dated line is the GSM-90 older-firmware layout and has no gradient.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.time {
            ReferenceTime::Utc(time) => {
                write!(
                    f,
                    "{:02}-{:02}-{:04} ",
                    time.month(),
                    time.day(),
                    time.year()
                )?;
                write_time(f, time.time(), false)?;
                write!(f, "  {:.2}", self.f_nt)?;
                if let Some(quality) = self.quality {
                    write!(f, " {quality:02}")?;
                }
            }
            ReferenceTime::TimeOfDay(time) => {
                write_time(f, time, true)?;
                write!(f, " {:.2}", self.f_nt)?;
                match (self.quality, self.gradient) {
                    (Some(quality), _) => write!(f, " {quality:02}")?,
                    (None, Some(gradient)) => write!(f, " {gradient:.2}")?,
                    (None, None) => {}
                }
            }
        }
        Ok(())
    }
}

/// `hhmmss`, then the fraction with its trailing zeros dropped; `always_fraction` writes at
/// least one decimal (`hhmmss.s`, the v7 and GSM-19 layout).
fn write_time(f: &mut fmt::Formatter<'_>, time: NaiveTime, always_fraction: bool) -> fmt::Result {
    write!(
        f,
        "{:02}{:02}{:02}",
        time.hour(),
        time.minute(),
        time.second()
    )?;
    let nanos = time.nanosecond();
    if nanos == 0 && !always_fraction {
        return Ok(());
    }
    let digits = format!("{nanos:09}");
    let trimmed = digits.trim_end_matches('0');
    let fraction = if trimmed.is_empty() { "0" } else { trimmed };
    write!(f, ".{fraction}")
}
