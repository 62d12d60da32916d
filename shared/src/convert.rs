//! LemiBin samples → IAGA-2002 day files at 1 s or 1 min (what the vendor's program does with
//! "Bin → IAGA"), pure: the caller reads the file and writes the text.
//!
//! The values are the full field along each sensor axis (the decoded variation minus the DAC
//! bias, nT — `field_nt` of `taratura decode`), written as elements X, Y, Z with F not recorded
//! (88888). 10 Hz → 1 s and 1 s → 1 min use the filters of [`crate::filter`]: every value is
//! centred on its time stamp, a gap is never filled across (an output whose window holds less
//! than 90 % of the filter's weight is `99999`), and the file covers whole UT days, so time
//! outside the recording is `99999` too.

use chrono::{DateTime, NaiveDateTime, TimeDelta, Utc};
use thiserror::Error;

use crate::filter::{RegularSeries, decimate, second_to_minute, ten_hz_to_second};
use crate::iaga::{DataRecord, HeaderRecord, IagaHeader, IagaValue};

/// The output cadence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cadence {
    Second,
    Minute,
}

impl Cadence {
    fn period_ms(self) -> i64 {
        match self {
            Cadence::Second => 1000,
            Cadence::Minute => 60_000,
        }
    }
}

/// One 10 Hz reading: its time and the full field X, Y, Z in nT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSample {
    pub time: DateTime<Utc>,
    pub field_nt: [f64; 3],
}

/// Who measured where: the instrument (from the recording) and the observatory (given).
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// The IAGA code of the station: three upper-case letters or digits.
    pub station_code: String,
    pub station_name: String,
    pub source: String,
    pub latitude: Option<f64>,
    pub longitude: Option<f64>,
    pub elevation_m: Option<f64>,
    /// The LemiBin header's sensor id (`LEMI025_22_0003`).
    pub sensor_id: String,
    /// The frames' station number, if they agree.
    pub instrument_station: Option<u8>,
}

/// Why a recording cannot be converted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConvertError {
    #[error("the recording has no samples")]
    NoSamples,
    #[error(
        "sample {index} at {time} is not on the 0.1 s grid of 10 Hz readings (is the time \
         shift a multiple of 0.1 s?)"
    )]
    OffGrid { index: usize, time: String },
    #[error(
        "the recording spans {first} to {last}, more than {max_days} days: a frame's time mark \
         is wrong, or the file is not one recording"
    )]
    TooLong {
        first: String,
        last: String,
        max_days: i64,
    },
    #[error("station code {0:?} must be three upper-case letters or digits (IAGA code)")]
    BadStationCode(String),
}

/// The longest recording converted at once.
pub const MAX_DAYS: i64 = 3;

const DAY_MS: i64 = 86_400_000;

/// The converted file: header and records, ready for [`crate::iaga::write_iaga`].
#[derive(Debug, Clone, PartialEq)]
pub struct Converted {
    pub header: IagaHeader,
    pub records: Vec<DataRecord>,
    /// 10 Hz readings that fell on a slot already taken (a frame recorded twice): the first
    /// one was kept.
    pub duplicates: usize,
}

/// Converts 10 Hz samples (any order) to an IAGA-2002 file at `cadence` covering the UT days
/// the samples fall in.
pub fn to_iaga(
    samples: &[FieldSample],
    cadence: Cadence,
    provenance: &Provenance,
) -> Result<Converted, ConvertError> {
    let code = provenance.station_code.as_str();
    if code.len() != 3
        || !code
            .bytes()
            .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit())
    {
        return Err(ConvertError::BadStationCode(code.to_string()));
    }
    let mut slots = Vec::with_capacity(samples.len());
    for (index, sample) in samples.iter().enumerate() {
        let ms = sample.time.timestamp_millis();
        let exact = ms % 100 == 0 && sample.time.timestamp_subsec_nanos() % 1_000_000 == 0;
        if !exact {
            return Err(ConvertError::OffGrid {
                index,
                time: sample.time.to_rfc3339(),
            });
        }
        slots.push(ms / 100);
    }
    let (Some(&first), Some(&last)) = (slots.iter().min(), slots.iter().max()) else {
        return Err(ConvertError::NoSamples);
    };
    let day_start = (first * 100).div_euclid(DAY_MS) * DAY_MS;
    let day_end = ((last * 100).div_euclid(DAY_MS) + 1) * DAY_MS;
    let days = (day_end - day_start) / DAY_MS;
    if days > MAX_DAYS {
        return Err(ConvertError::TooLong {
            first: time_text(first * 100),
            last: time_text(last * 100),
            max_days: MAX_DAYS,
        });
    }

    // 10 Hz series per axis from a minute before the first day to a minute after the last,
    // so that every window at the edges of the days sees what was recorded.
    let margin = 60_000;
    let start_ms = day_start - margin;
    let length = ((day_end + margin - start_ms) / 100) as usize;
    let mut axes = vec![vec![None; length]; 3];
    let mut duplicates = 0;
    for (sample, slot) in samples.iter().zip(&slots) {
        let index = ((slot * 100 - start_ms) / 100) as usize;
        if axes[0][index].is_some() {
            duplicates += 1;
            continue;
        }
        for (axis, value) in axes.iter_mut().zip(sample.field_nt) {
            axis[index] = Some(value);
        }
    }

    let period = cadence.period_ms();
    let count = ((day_end - day_start) / period) as usize;
    let second = ten_hz_to_second();
    let columns: Vec<RegularSeries> = axes
        .into_iter()
        .map(|values| {
            let ten_hz = RegularSeries {
                start_ms,
                period_ms: 100,
                values,
            };
            match cadence {
                Cadence::Second => decimate(&second, &ten_hz, day_start, count),
                Cadence::Minute => {
                    let seconds_start = day_start - margin;
                    let seconds = decimate(
                        &second,
                        &ten_hz,
                        seconds_start,
                        ((day_end + margin - seconds_start) / 1000) as usize,
                    );
                    decimate(&second_to_minute(), &seconds, day_start, count)
                }
            }
        })
        .collect();

    let mut records = Vec::with_capacity(count);
    for k in 0..count {
        let ms = day_start + k as i64 * period;
        let value = |axis: usize| match columns[axis].values[k] {
            Some(v) => IagaValue::Value(round_hundredths(v)),
            None => IagaValue::Missing,
        };
        records.push(DataRecord::new(
            naive(ms),
            [value(0), value(1), value(2), IagaValue::NotRecorded],
        ));
    }
    Ok(Converted {
        header: header(cadence, provenance),
        records,
        duplicates,
    })
}

fn round_hundredths(value: f64) -> f64 {
    (value * 100.0).round() / 100.0
}

fn naive(ms: i64) -> NaiveDateTime {
    DateTime::<Utc>::UNIX_EPOCH.naive_utc() + TimeDelta::milliseconds(ms)
}

fn time_text(ms: i64) -> String {
    crate::time_text::format(naive(ms), "%Y-%m-%d %H:%M:%S%.3f UT")
}

fn header(cadence: Cadence, provenance: &Provenance) -> IagaHeader {
    let coordinate = |value: Option<f64>, digits: usize| match value {
        Some(v) => format!("{v:.digits$}"),
        None => String::new(),
    };
    let interval = match cadence {
        Cadence::Second => "filtered 1-second (00:00.0-00:01.6)",
        Cadence::Minute => "filtered 1-minute (00:15-01:45)",
    };
    let values = [
        ("Format", "IAGA-2002".to_string()),
        ("Source of Data", provenance.source.clone()),
        ("Station Name", provenance.station_name.clone()),
        ("IAGA CODE", provenance.station_code.clone()),
        ("Geodetic Latitude", coordinate(provenance.latitude, 3)),
        // IAGA-2002 longitudes are 0–360 east.
        (
            "Geodetic Longitude",
            coordinate(provenance.longitude.map(|l| l.rem_euclid(360.0)), 3),
        ),
        ("Elevation", coordinate(provenance.elevation_m, 0)),
        ("Reported", "XYZF".to_string()),
        ("Sensor Orientation", "XYZ".to_string()),
        ("Digital Sampling", "0.1 second".to_string()),
        ("Data Interval Type", interval.to_string()),
        ("Data Type", "variation".to_string()),
    ];
    let records = values
        .into_iter()
        .map(|(label, value)| HeaderRecord {
            label: label.to_string(),
            value,
        })
        .collect();
    // A comment holds 66 characters; a sensor id longer than fits is cut (it is ASCII).
    let sensor: String = provenance.sensor_id.chars().take(34).collect();
    let mut comments = vec![
        format!(
            "Sensor: LEMI-025 {sensor}{}.",
            provenance
                .instrument_station
                .map(|n| format!(", station {n}"))
                .unwrap_or_default()
        ),
        "Converted from a LemiBin recording by Taratura.".to_string(),
        "X, Y, Z: full field along the sensor axes, variation minus the".to_string(),
        "DAC bias field, nT. F not recorded.".to_string(),
        "1-second values from 10 Hz with a Gaussian filter (33 taps,".to_string(),
        "-1.6 s..+1.6 s, sigma 0.4373 s; MagPy's default), centred on".to_string(),
        "the second.".to_string(),
    ];
    if cadence == Cadence::Minute {
        comments.extend([
            "1-minute values from 1-second values with the INTERMAGNET".to_string(),
            "Gaussian filter (91 taps, -45 s..+45 s, sigma 15.8734 s),".to_string(),
            "centred on the minute.".to_string(),
        ]);
    }
    comments.push("A value is 99999 when less than 90 % of its filter weight".to_string());
    comments.push("was recorded (INTERMAGNET rule); gaps are not filled.".to_string());
    IagaHeader::new(records, comments, ["X", "Y", "Z", "F"].map(String::from))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::iaga::{parse_iaga, write_iaga};

    fn provenance() -> Provenance {
        Provenance {
            station_code: "AQU".into(),
            station_name: "L'Aquila".into(),
            source: "INGV".into(),
            latitude: Some(42.38),
            longitude: Some(13.32),
            elevation_m: Some(682.0),
            sensor_id: "LEMI025_22_0003".into(),
            instrument_station: Some(22),
        }
    }

    #[test]
    fn a_long_sensor_id_still_fits_a_comment() {
        let mut long = provenance();
        long.sensor_id = "X".repeat(200);
        long.instrument_station = Some(255);
        let converted = to_iaga(&readings(0, 1, 0..0), Cadence::Minute, &long).expect("converts");
        write_iaga(&converted.header, &converted.records).expect("every comment fits");
    }

    fn at(ms: i64) -> DateTime<Utc> {
        DateTime::<Utc>::UNIX_EPOCH + TimeDelta::milliseconds(ms)
    }

    /// 10 Hz readings from `from_s` to `to_s` (seconds after 2026-12-11 00:00 UT), skipping
    /// the seconds in `gap`.
    fn readings(from_s: i64, to_s: i64, gap: std::ops::Range<i64>) -> Vec<FieldSample> {
        let day = 1_796_947_200_000; // 2026-12-11T00:00:00Z
        (from_s * 10..to_s * 10)
            .filter(|tenth| !gap.contains(&(tenth / 10)))
            .map(|tenth| FieldSample {
                time: at(day + tenth * 100),
                field_nt: [21_000.0 + tenth as f64 * 1e-3, -150.0, 43_000.0],
            })
            .collect()
    }

    #[test]
    fn a_day_at_one_second_with_a_gap() {
        let samples = readings(3600, 7200, 5000..5010);
        let converted = to_iaga(&samples, Cadence::Second, &provenance()).expect("converts");
        assert_eq!(converted.records.len(), 86_400);
        assert_eq!(converted.duplicates, 0);
        let present = |r: &DataRecord| r.values[0].value().is_some();
        let count = converted.records.iter().filter(|r| present(r)).count();
        // An output is missing when more than 10 % of its window's weight is: half the window
        // and more at the first second (3600) and on the gap's seconds 5000–5009, the half
        // before at 5010; a second's window reaching 1.0–1.6 s into missing readings keeps
        // 98.9 % of its weight (3601, 4999, 5011, 7199 are values).
        let first = converted.records.iter().position(present).expect("values");
        assert_eq!(first, 3601);
        for missing in [3600, 5000, 5009, 5010, 7200] {
            assert!(!present(&converted.records[missing]), "{missing}");
        }
        for kept in [3601, 4999, 5011, 7199] {
            assert!(present(&converted.records[kept]), "{kept}");
        }
        assert_eq!(count, 3600 - 1 - 11);
        // A ramp comes through a symmetric filter unchanged: 21000 + t·0.01 nT.
        let value = converted.records[6000].values[0].value().expect("value");
        assert!(
            (value - (21_000.0 + 6000.0 * 0.01)).abs() < 0.005 + 1e-9,
            "{value}"
        );
        assert_eq!(converted.records[6000].values[3], IagaValue::NotRecorded);
        let text = write_iaga(&converted.header, &converted.records).expect("writes");
        let back = parse_iaga(text.as_bytes()).expect("the reader reads it");
        assert_eq!(back.records, converted.records);
        assert_eq!(back.header.station(), Some("AQU"));
    }

    #[test]
    fn a_day_at_one_minute() {
        let samples = readings(3600, 7200, 4970..4990);
        let converted = to_iaga(&samples, Cadence::Minute, &provenance()).expect("converts");
        assert_eq!(converted.records.len(), 1440);
        let present: Vec<usize> = (0..1440)
            .filter(|&m| converted.records[m].values[0].value().is_some())
            .collect();
        // Minutes 60..=119 are recorded; the first has only its second half (missing), the
        // last its first half and 44 s after it (≈ 2 % of the weight short: a value); the
        // 20 s gap about minute 83 (4980 s) takes ≈ 47 % of its weight, and the neighbouring
        // minutes' windows (±45 s) do not reach it.
        assert_eq!(present.first(), Some(&61));
        assert_eq!(present.last(), Some(&119));
        assert!(!present.contains(&83), "{present:?}");
        assert!(present.contains(&82) && present.contains(&84));
        assert_eq!(present.len(), 59 - 1);
        // A ramp of 0.01 nT/s: the minute value is the ramp at the minute.
        let value = converted.records[100].values[0].value().expect("value");
        assert!(
            (value - (21_000.0 + 6000.0 * 0.01)).abs() < 0.005 + 1e-9,
            "{value}"
        );
        let header = write_iaga(&converted.header, &converted.records).expect("writes");
        assert!(header.contains("filtered 1-minute (00:15-01:45)"));
    }

    #[test]
    fn what_cannot_be_converted_is_named() {
        assert_eq!(
            to_iaga(&[], Cadence::Second, &provenance()),
            Err(ConvertError::NoSamples)
        );
        let mut bad = provenance();
        bad.station_code = "aq".into();
        assert!(matches!(
            to_iaga(&readings(0, 1, 0..0), Cadence::Second, &bad),
            Err(ConvertError::BadStationCode(_))
        ));
        let mut off = readings(0, 1, 0..0);
        off[3].time += TimeDelta::milliseconds(50);
        assert_eq!(
            to_iaga(&off, Cadence::Second, &provenance()).map_err(|e| e.to_string()),
            Err(
                "sample 3 at 2026-12-11T00:00:00.350+00:00 is not on the 0.1 s grid of 10 Hz \
                 readings (is the time shift a multiple of 0.1 s?)"
                    .to_string()
            )
        );
        let mut far = readings(0, 1, 0..0);
        far[0].time += TimeDelta::days(40);
        assert!(matches!(
            to_iaga(&far, Cadence::Second, &provenance()),
            Err(ConvertError::TooLong { .. })
        ));
        // A frame recorded twice keeps the first.
        let mut twice = readings(0, 10, 0..0);
        twice.extend(readings(2, 3, 0..0));
        let converted = to_iaga(&twice, Cadence::Second, &provenance()).expect("converts");
        assert_eq!(converted.duplicates, 10);
    }
}
