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
    /// The period between two values, ms.
    pub fn period_ms(self) -> i64 {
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

/// One temperature pair of a 10 Hz reading: the sensor's (TF) and the electronics' (TE), °C.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemperatureSample {
    pub time: DateTime<Utc>,
    /// [sensor TF, electronics TE], °C.
    pub celsius: [f64; 2],
}

/// The filtered values of whole UT days at one cadence: what the IAGA-2002 and the ImagCDF
/// files hold (the IAGA-2002 file rounds the field to 0.01 nT, the ImagCDF keeps the doubles).
#[derive(Debug, Clone, PartialEq)]
pub struct FilteredDay {
    pub cadence: Cadence,
    /// Time of the first value: 00:00 UT of the first day, ms since 1970.
    pub start_ms: i64,
    /// Full field X, Y, Z (nT), one value per period; `None` where less than 90 % of the
    /// filter's weight was recorded.
    pub field_nt: [Vec<Option<f64>>; 3],
    /// Sensor (TF) and electronics (TE) temperatures (°C) through the same filters.
    pub temperature_c: [Vec<Option<f64>>; 2],
    /// 10 Hz readings that fell on a slot already taken (a frame recorded twice): the first
    /// one was kept.
    pub duplicates: usize,
}

impl FilteredDay {
    /// No values: for checking a header before the filtering.
    pub fn empty(cadence: Cadence) -> FilteredDay {
        FilteredDay {
            cadence,
            start_ms: 0,
            field_nt: [Vec::new(), Vec::new(), Vec::new()],
            temperature_c: [Vec::new(), Vec::new()],
            duplicates: 0,
        }
    }

    /// Number of values per column.
    pub fn len(&self) -> usize {
        self.field_nt[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Time of value `k`, ms since 1970.
    pub fn time_ms(&self, k: usize) -> i64 {
        self.start_ms + k as i64 * self.cadence.period_ms()
    }

    /// Number of UT days covered.
    pub fn days(&self) -> i64 {
        self.len() as i64 * self.cadence.period_ms() / DAY_MS
    }
}

fn check_station_code(code: &str) -> Result<(), ConvertError> {
    if code.len() != 3
        || !code
            .bytes()
            .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit())
    {
        return Err(ConvertError::BadStationCode(code.to_string()));
    }
    Ok(())
}

/// The 0.1 s slot of a time, or why it has none.
fn slot_of(index: usize, time: &DateTime<Utc>) -> Result<i64, ConvertError> {
    let ms = time.timestamp_millis();
    let exact = ms % 100 == 0 && time.timestamp_subsec_nanos().is_multiple_of(1_000_000);
    if !exact {
        return Err(ConvertError::OffGrid {
            index,
            time: time.to_rfc3339(),
        });
    }
    Ok(ms / 100)
}

/// Converts 10 Hz samples (any order) to an IAGA-2002 file at `cadence` covering the UT days
/// the samples fall in.
pub fn to_iaga(
    samples: &[FieldSample],
    cadence: Cadence,
    provenance: &Provenance,
) -> Result<Converted, ConvertError> {
    check_station_code(&provenance.station_code)?;
    let day = filter_day(samples, &[], cadence)?;
    iaga_of(&day, provenance)
}

/// The IAGA-2002 file of filtered days: X, Y, Z to 0.01 nT, F not recorded.
pub fn iaga_of(day: &FilteredDay, provenance: &Provenance) -> Result<Converted, ConvertError> {
    check_station_code(&provenance.station_code)?;
    let mut records = Vec::with_capacity(day.len());
    for k in 0..day.len() {
        let value = |axis: usize| match day.field_nt[axis][k] {
            Some(v) => IagaValue::Value(round_hundredths(v)),
            None => IagaValue::Missing,
        };
        records.push(DataRecord::new(
            naive(day.time_ms(k)),
            [value(0), value(1), value(2), IagaValue::NotRecorded],
        ));
    }
    Ok(Converted {
        header: header(day.cadence, provenance),
        records,
        duplicates: day.duplicates,
    })
}

/// Filters 10 Hz field samples and, if given, temperatures (any order, on the 0.1 s grid) to
/// `cadence` over the UT days the field samples fall in. Temperatures outside those days are
/// not used.
pub fn filter_day(
    samples: &[FieldSample],
    temperatures: &[TemperatureSample],
    cadence: Cadence,
) -> Result<FilteredDay, ConvertError> {
    let slots = samples
        .iter()
        .enumerate()
        .map(|(index, sample)| slot_of(index, &sample.time))
        .collect::<Result<Vec<i64>, ConvertError>>()?;
    let temperature_slots = temperatures
        .iter()
        .enumerate()
        .map(|(index, sample)| slot_of(index, &sample.time))
        .collect::<Result<Vec<i64>, ConvertError>>()?;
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

    // 10 Hz series from a minute before the first day to a minute after the last, so that
    // every window at the edges of the days sees what was recorded. One column at a time: a
    // day of 10 Hz slots is 14 MB a column.
    let margin = 60_000;
    let start_ms = day_start - margin;
    let length = ((day_end + margin - start_ms) / 100) as usize;
    let index_of = |slot: i64| -> Option<usize> {
        let index = slot * 100 - start_ms;
        (index >= 0 && (index / 100) < length as i64).then_some((index / 100) as usize)
    };
    let period = cadence.period_ms();
    let count = ((day_end - day_start) / period) as usize;
    let filter = |values: Vec<Option<f64>>| -> Vec<Option<f64>> {
        let second = ten_hz_to_second();
        let ten_hz = RegularSeries {
            start_ms,
            period_ms: 100,
            values,
        };
        let values = match cadence {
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
        };
        values.values
    };

    // The first reading of a slot is kept; the others are counted.
    let mut kept = vec![false; length];
    let mut duplicates = 0;
    let mut first_of_slot = Vec::with_capacity(samples.len());
    for &slot in &slots {
        // Field samples always fall inside the range they define.
        let index = index_of(slot).unwrap_or(0);
        if kept[index] {
            duplicates += 1;
            first_of_slot.push(None);
        } else {
            kept[index] = true;
            first_of_slot.push(Some(index));
        }
    }
    drop(kept);
    let field_nt = [0, 1, 2].map(|axis| {
        let mut values = vec![None; length];
        for (sample, index) in samples.iter().zip(&first_of_slot) {
            if let Some(index) = index {
                values[*index] = Some(sample.field_nt[axis]);
            }
        }
        filter(values)
    });
    let temperature_c = [0, 1].map(|which| {
        if temperatures.is_empty() {
            return vec![None; count];
        }
        let mut values = vec![None; length];
        for (sample, &slot) in temperatures.iter().zip(&temperature_slots) {
            if let Some(index) = index_of(slot)
                && values[index].is_none()
            {
                values[index] = Some(sample.celsius[which]);
            }
        }
        filter(values)
    });
    let mut day = FilteredDay {
        cadence,
        start_ms: day_start,
        field_nt,
        temperature_c,
        duplicates,
    };
    trim_empty_days(&mut day);
    Ok(day)
}

/// Leaves out a first or last day without a single value: a day file's first frames (GPS mark
/// 00:00:00) have their first readings 0.3 s before midnight, which would otherwise add a
/// whole day of 99999 before it.
fn trim_empty_days(day: &mut FilteredDay) {
    let per_day = (DAY_MS / day.cadence.period_ms()) as usize;
    let has_values = |day: &FilteredDay, d: usize| {
        let range = d * per_day..(d + 1) * per_day;
        day.field_nt
            .iter()
            .any(|column| column[range.clone()].iter().any(Option::is_some))
    };
    let keep = |columns: &mut [Vec<Option<f64>>], range: std::ops::Range<usize>| {
        for column in columns {
            *column = column[range.clone()].to_vec();
        }
    };
    while day.days() > 1 && !has_values(day, 0) {
        let range = per_day..day.len();
        keep(&mut day.field_nt, range.clone());
        keep(&mut day.temperature_c, range);
        day.start_ms += DAY_MS;
    }
    while day.days() > 1 && !has_values(day, day.days() as usize - 1) {
        let range = 0..day.len() - per_day;
        keep(&mut day.field_nt, range.clone());
        keep(&mut day.temperature_c, range);
    }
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
    fn a_day_is_not_preceded_by_the_last_readings_of_the_day_before() {
        // Readings from 23:59:59.7 of the day before to 00:10: one day of values.
        let samples = readings(-1, 600, 0..0)
            .into_iter()
            .filter(|s| {
                s.time.timestamp_millis() % 86_400_000 >= 86_399_700
                    || s.time.timestamp_millis() % 86_400_000 < 600_000
            })
            .collect::<Vec<_>>();
        assert!(samples[0].time.timestamp_millis() % 86_400_000 == 86_399_700);
        let day = filter_day(&samples, &[], Cadence::Second).expect("filters");
        assert_eq!(day.days(), 1);
        assert_eq!(day.start_ms % 86_400_000, 0);
        assert_eq!(day.start_ms, 1_796_947_200_000);
        // Readings over two days keep both.
        let two = readings(-3600, 3600, 0..0);
        let day = filter_day(&two, &[], Cadence::Minute).expect("filters");
        assert_eq!(day.days(), 2);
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
