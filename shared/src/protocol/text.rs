//! The 10 Hz text files of the vendor's program (`*.txt`), one reading a line:
//!
//! `YYYY MM DD hh mm ss.s BX BY BZ TE TF Uin GPS`
//!
//! whitespace-separated: the UTC date and time of the reading (seconds with tenths), the field
//! along X, Y, Z in nT, the electronics (TE) and sensor (TF) temperatures in °C, the supply
//! voltage in V, and the GPS status as the character's code (65 `A` active, 80 `P` passive).
//! The column order of the temperatures is the vendor's description; MagPy's `readLEMIHF`
//! reads the same columns but labels the first "Tsens": which is which is to be confirmed on a
//! file from a real instrument. Blank lines are skipped; a line that is not a reading is named
//! by its number and left out ([`read_text`]).

use chrono::{NaiveDate, NaiveDateTime, TimeDelta};
use thiserror::Error;

use crate::iaga::number::{parse_decimal, parse_unsigned};

/// One line of a 10 Hz text file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextReading {
    /// When the reading was taken, UTC, as written.
    pub time: NaiveDateTime,
    /// BX, BY, BZ, nT.
    pub field_nt: [f64; 3],
    /// Electronics temperature TE, °C.
    pub temp_electronics_c: f64,
    /// Sensor temperature TF, °C.
    pub temp_sensor_c: f64,
    /// Supply voltage, V.
    pub supply_v: f64,
    /// GPS status: the code of its letter (65 `A`, 80 `P`).
    pub gps: u8,
}

/// Why a line is not a reading.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum TextLineError {
    #[error("has {0} fields, not the 13 of `YYYY MM DD hh mm ss.s BX BY BZ TE TF Uin GPS`")]
    FieldCount(usize),
    #[error("{field} {text:?} is not a number")]
    NotANumber { field: &'static str, text: String },
    #[error("{0} is not a date and time")]
    NotATime(String),
    #[error("GPS status {0:?} is not a character code (0–255)")]
    BadGps(String),
}

const NAMES: [&str; 13] = [
    "year", "month", "day", "hour", "minute", "second", "BX", "BY", "BZ", "TE", "TF", "Uin", "GPS",
];

fn number(field: &'static str, text: &str) -> Result<f64, TextLineError> {
    // The IAGA-2002 reader's decimal parser: the same f64 as `str::parse`, less code in the
    // browser's .wasm.
    parse_decimal(text.as_bytes()).ok_or_else(|| TextLineError::NotANumber {
        field,
        text: text.to_string(),
    })
}

fn integer(field: &'static str, text: &str) -> Result<u32, TextLineError> {
    parse_unsigned(text.as_bytes(), 9).ok_or_else(|| TextLineError::NotANumber {
        field,
        text: text.to_string(),
    })
}

/// Seconds written with up to nine decimals, as whole seconds and nanoseconds (exact: the
/// digits are read, not a float).
fn seconds(text: &str) -> Result<(u32, u32), TextLineError> {
    let bad = || TextLineError::NotANumber {
        field: "second",
        text: text.to_string(),
    };
    let (whole, fraction) = text.split_once('.').unwrap_or((text, ""));
    if fraction.len() > 9 || !fraction.bytes().all(|b| b.is_ascii_digit()) {
        return Err(bad());
    }
    let whole = parse_unsigned(whole.as_bytes(), 2).ok_or_else(bad)?;
    let nanos = if fraction.is_empty() {
        0
    } else {
        let digits = parse_unsigned(fraction.as_bytes(), 9).ok_or_else(bad)?;
        digits * 10u32.pow(9 - fraction.len() as u32)
    };
    Ok((whole, nanos))
}

impl TextReading {
    /// Reads one line.
    pub fn parse(line: &str) -> Result<Self, TextLineError> {
        let fields: Vec<&str> = line.split_ascii_whitespace().collect();
        if fields.len() != NAMES.len() {
            return Err(TextLineError::FieldCount(fields.len()));
        }
        let year = integer("year", fields[0])?;
        let [month, day, hour, minute] = [1, 2, 3, 4].map(|k| integer(NAMES[k], fields[k]));
        let (month, day, hour, minute) = (month?, day?, hour?, minute?);
        let (second, nanos) = seconds(fields[5])?;
        let time = i32::try_from(year)
            .ok()
            .and_then(|year| NaiveDate::from_ymd_opt(year, month, day))
            .and_then(|date| date.and_hms_opt(hour, minute, second))
            .and_then(|time| time.checked_add_signed(TimeDelta::nanoseconds(i64::from(nanos))))
            .ok_or_else(|| TextLineError::NotATime(fields[..6].join(" ")))?;
        let value = |k: usize| number(NAMES[k], fields[k]);
        let gps = parse_unsigned(fields[12].as_bytes(), 3)
            .and_then(|code| u8::try_from(code).ok())
            .ok_or_else(|| TextLineError::BadGps(fields[12].to_string()))?;
        Ok(Self {
            time,
            field_nt: [value(6)?, value(7)?, value(8)?],
            temp_electronics_c: value(9)?,
            temp_sensor_c: value(10)?,
            supply_v: value(11)?,
            gps,
        })
    }

    /// The line as the vendor's program writes it (seconds to tenths, nT to three decimals,
    /// °C to two, V to one).
    pub fn format(&self) -> String {
        use chrono::{Datelike, Timelike};
        let t = &self.time;
        format!(
            "{:04} {:02} {:02} {:02} {:02} {:02}.{} {:.3} {:.3} {:.3} {:.2} {:.2} {:.1} {}",
            t.year(),
            t.month(),
            t.day(),
            t.hour(),
            t.minute(),
            t.second(),
            t.nanosecond() / 100_000_000,
            self.field_nt[0],
            self.field_nt[1],
            self.field_nt[2],
            self.temp_electronics_c,
            self.temp_sensor_c,
            self.supply_v,
            self.gps
        )
    }
}

/// A line left out of a text file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("line {line}: {source}; left out")]
pub struct TextProblem {
    /// 1 for the first line.
    pub line: usize,
    pub source: TextLineError,
}

/// What a text file holds: its readings (with their line numbers) and the lines left out.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TextFile {
    pub readings: Vec<(usize, TextReading)>,
    pub problems: Vec<TextProblem>,
}

/// Reads every line of a 10 Hz text file (bytes that are not UTF-8 are replaced, and their
/// lines then fail as readings).
pub fn read_text(bytes: &[u8]) -> TextFile {
    let text = String::from_utf8_lossy(bytes);
    let mut file = TextFile::default();
    for (index, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match TextReading::parse(line) {
            Ok(reading) => file.readings.push((index + 1, reading)),
            Err(source) => file.problems.push(TextProblem {
                line: index + 1,
                source,
            }),
        }
    }
    file
}

/// Whether bytes look like a 10 Hz text file: the first line that is not blank is a reading.
pub fn looks_like_text(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(4096)];
    let text = String::from_utf8_lossy(head);
    text.lines()
        .find(|line| !line.trim().is_empty())
        .is_some_and(|line| TextReading::parse(line).is_ok())
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn at(text: &str) -> NaiveDateTime {
        NaiveDateTime::parse_from_str(text, "%Y-%m-%d %H:%M:%S%.f").expect("valid")
    }

    #[test]
    fn a_line_is_read_field_by_field() {
        let reading = TextReading::parse(
            "2026 12 11 01 00 05.3 20996.615 -60.000 -44840.000 28.75 21.50 12.1 65",
        )
        .expect("a reading");
        assert_eq!(reading.time, at("2026-12-11 01:00:05.3"));
        assert_eq!(reading.field_nt, [20996.615, -60.0, -44840.0]);
        assert_eq!(reading.temp_electronics_c, 28.75);
        assert_eq!(reading.temp_sensor_c, 21.5);
        assert_eq!(reading.supply_v, 12.1);
        assert_eq!(reading.gps, 65);
        assert_eq!(
            reading.format(),
            "2026 12 11 01 00 05.3 20996.615 -60.000 -44840.000 28.75 21.50 12.1 65"
        );
    }

    #[test]
    fn bad_lines_are_named_and_the_others_kept() {
        let text = "2026 12 11 01 00 00.0 1 2 3 20 21 12.0 65\n\n\
                    2026 12 11 01 00 00.1 1 2 3 20 21 12.0\n\
                    2026 13 11 01 00 00.2 1 2 3 20 21 12.0 65\n\
                    2026 12 11 01 00 00.3 1 x 3 20 21 12.0 65\n\
                    2026 12 11 01 00 00.4 1 2 3 20 21 12.0 300\n\
                    2026 12 11 01 00 00.5 1 2 3 20 21 12.0 80\n";
        let file = read_text(text.as_bytes());
        let lines: Vec<usize> = file.readings.iter().map(|(l, _)| *l).collect();
        assert_eq!(lines, [1, 7]);
        let messages: Vec<String> = file.problems.iter().map(ToString::to_string).collect();
        assert_eq!(
            messages,
            [
                "line 3: has 12 fields, not the 13 of `YYYY MM DD hh mm ss.s BX BY BZ TE TF Uin GPS`; left out",
                "line 4: 2026 13 11 01 00 00.2 is not a date and time; left out",
                "line 5: BY \"x\" is not a number; left out",
                "line 6: GPS status \"300\" is not a character code (0–255); left out",
            ]
        );
        assert!(looks_like_text(text.as_bytes()));
        assert!(!looks_like_text(b" Format IAGA-2002\n"));
    }

    proptest! {
        #[test]
        fn any_text_is_read_without_panic(text in "[ -~\n]{0,300}") {
            let file = read_text(text.as_bytes());
            prop_assert!(file.readings.len() + file.problems.len() <= text.lines().count());
        }

        #[test]
        fn a_formatted_line_reads_back(
            tenths in 0i64..864_000,
            x in -70_000.0f64..70_000.0,
            te in -40.0f64..60.0,
            gps in any::<u8>(),
        ) {
            let time = at("2026-12-11 00:00:00") + TimeDelta::milliseconds(tenths * 100);
            let reading = TextReading {
                time,
                field_nt: [(x * 1000.0).round() / 1000.0, 0.5, -1.0],
                temp_electronics_c: (te * 100.0).round() / 100.0,
                temp_sensor_c: 21.5,
                supply_v: 12.1,
                gps,
            };
            let back = TextReading::parse(&reading.format()).expect("reads");
            prop_assert_eq!(back.time, reading.time);
            prop_assert_eq!(back.gps, reading.gps);
            prop_assert!((back.field_nt[0] - reading.field_nt[0]).abs() < 1e-9);
            prop_assert!((back.temp_electronics_c - reading.temp_electronics_c).abs() < 1e-9);
        }
    }
}
