use chrono::{DateTime, TimeDelta, Utc};

use super::*;
use crate::cdf::tt2000::{tt2000_from_utc, utc_from_tt2000};
use crate::cdf::{AttrValue, CdfFile, Values};
use crate::iaga::IagaValue;
use crate::protocol::InstrumentTime;
use crate::protocol::card::{CARD_READINGS, CardBlock, CardReading};

fn at(text: &str) -> DateTime<Utc> {
    DateTime::parse_from_rfc3339(text).expect("valid").to_utc()
}

/// Blocks of 3 s from 01:00:00 for `minutes`, the sensor warming by 0.01 °C a block.
fn card(minutes: u32) -> Vec<u8> {
    let mut bytes = Vec::new();
    for k in 0..minutes * 20 {
        let t = k * 3;
        let mut readings = [CardReading {
            variation_ut: [0.0; 3],
            temp_sensor_raw: 2150 + k as i16,
            temp_electronics_raw: 2875,
        }; CARD_READINGS];
        for (i, r) in readings.iter_mut().enumerate() {
            let seconds = f64::from(t) + i as f64 * 0.1;
            r.variation_ut = [(-23.4 + seconds * 1e-5) as f32, 0.25, -1.5];
        }
        let block = CardBlock {
            station: 22,
            time_mark: InstrumentTime::new(26, 12, 11, 1, (t / 60) as u8, (t % 60) as u8)
                .expect("valid"),
            latitude_bcd: [0; 5],
            longitude_bcd: [0; 6],
            gps: b'A',
            reserved: 0,
            supply_raw: 121,
            bias_raw: [-17_760, 124, 17_336],
            service: 0,
            readings,
        };
        bytes.extend_from_slice(&block.encode());
    }
    bytes
}

fn site() -> Site {
    Site {
        station_code: "AQU".into(),
        station_name: "L'Aquila".into(),
        source: "INGV".into(),
        latitude: Some(42.383),
        longitude: Some(13.317),
        elevation_m: None,
    }
}

fn doubles(file: &CdfFile, name: &str) -> Vec<f64> {
    match &file.variable(name).expect("the variable").values {
        Values::Double(v) => v.clone(),
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn a_card_day_as_imagcdf_holds_the_iaga_values() {
    let recording = TenHzRecording::read_any(&card(10), None).expect("reads");
    let made = at("2026-12-22T10:00:00Z");
    let (cdf, iaga) =
        recording_to_imagcdf(&recording, Cadence::Second, &site(), made).expect("converts");
    assert_eq!(cdf.file_name, "aqu_20261211_pt1s_1.cdf");
    let bytes = cdf.to_bytes().expect("writes");
    let file = CdfFile::parse(&bytes).expect("reads back");
    assert_eq!(file, cdf.file);

    let global = |name: &str| file.global(name).expect(name).to_vec();
    let text = |s: &str| vec![AttrValue::Text(s.into())];
    assert_eq!(global("FormatDescription"), text("INTERMAGNET CDF Format"));
    assert_eq!(global("FormatVersion"), text("1.3"));
    assert_eq!(global("IagaCode"), text("AQU"));
    assert_eq!(global("ElementsRecorded"), text("XYZ"));
    assert_eq!(global("PublicationLevel"), text("1"));
    assert_eq!(global("ObservatoryName"), text("L'Aquila"));
    assert_eq!(global("Institution"), text("INGV"));
    assert_eq!(global("StandardLevel"), text("None"));
    assert_eq!(global("SensorID"), text("LEMI025_22"));
    assert_eq!(global("Latitude"), vec![AttrValue::Double(42.383)]);
    assert_eq!(global("Elevation"), vec![AttrValue::Double(99_999.0)]);
    assert_eq!(
        global("PublicationDate"),
        vec![AttrValue::Tt2000(tt2000_from_utc(&made).expect("in range"))]
    );
    assert!(
        global("Comments").contains(&AttrValue::Text(
            "Converted from a LEMI-025 compact-flash card file.".into()
        )),
        "{:?}",
        global("Comments")
    );

    let Values::Tt2000(times) = &file.variable("DataTimes").expect("times").values else {
        panic!("TT2000 times")
    };
    assert_eq!(times.len(), 86_400);
    assert_eq!(utc_from_tt2000(times[3600]), Ok(at("2026-12-11T01:00:00Z")));
    assert_eq!(times[1] - times[0], 1_000_000_000);
    let x = doubles(&file, "GeomagneticFieldX");
    let t1 = doubles(&file, "Temperature1");
    let t2 = doubles(&file, "Temperature2");
    let mut present = 0;
    for (k, record) in iaga.records.iter().enumerate() {
        match record.values[0] {
            IagaValue::Value(v) => {
                present += 1;
                assert_eq!((x[k] * 100.0).round() / 100.0, v, "record {k}");
                assert!(x[k] != 99_999.0);
                assert!((t2[k] - 28.75).abs() < 1e-9, "{k}: {}", t2[k]);
                // The sensor warms 0.01 °C every 3 s: the filtered value is the ramp there.
                let seconds = (k as f64 - 3600.0) + 0.3;
                let ramp = 21.5 + (seconds / 3.0).floor() * 0.01;
                assert!((t1[k] - ramp).abs() < 0.011, "{k}: {} vs {ramp}", t1[k]);
            }
            _ => {
                assert_eq!(x[k], 99_999.0, "record {k}");
            }
        }
    }
    assert_eq!(present, 600 - 1);
    let fx = file.variable("GeomagneticFieldX").expect("X");
    assert_eq!(fx.attribute("FILLVAL"), Some(&AttrValue::Double(99_999.0)));
    assert_eq!(
        fx.attribute("DEPEND_0"),
        Some(&AttrValue::Text("DataTimes".into()))
    );
    assert_eq!(fx.attribute("LABLAXIS"), Some(&AttrValue::Text("X".into())));
    let temperature = file.variable("Temperature1").expect("T1");
    assert_eq!(
        temperature.attribute("UNITS"),
        Some(&AttrValue::Text("Celsius".into()))
    );
    assert_eq!(
        temperature.attribute("LABLAXIS"),
        Some(&AttrValue::Text("Temperature 1".into()))
    );
}

#[test]
fn file_names_follow_the_coverage() {
    let recording = TenHzRecording::read_any(&card(3), None).expect("reads");
    let made = at("2026-12-22T10:00:00Z");
    let (minute, _) =
        recording_to_imagcdf(&recording, Cadence::Minute, &site(), made).expect("converts");
    assert_eq!(minute.file_name, "aqu_20261211_pt1m_1.cdf");
    // Readings either side of midnight (from 23:57:59.7) make two days: a fragment, named by
    // its start.
    let mut two_days = recording.clone();
    for r in &mut two_days.readings {
        r.time -= TimeDelta::minutes(62);
    }
    let (fragment, _) =
        recording_to_imagcdf(&two_days, Cadence::Minute, &site(), made).expect("converts");
    assert_eq!(fragment.file_name, "aqu_20261210_000000_pt1m_1.cdf");
    let mut bad = site();
    bad.station_code = "aq".into();
    assert!(matches!(
        recording_to_imagcdf(&recording, Cadence::Minute, &bad, made),
        Err(FileConvertError::Convert(ConvertError::BadStationCode(_)))
    ));
}

#[test]
fn a_text_file_is_named_in_the_iaga_header() {
    let text = "2026 12 11 01 00 00.0 21000 -60 -44840 28.75 21.50 12.1 65\n";
    let recording = TenHzRecording::read_any(text.as_bytes(), None).expect("reads");
    let converted = recording_to_iaga(&recording, Cadence::Second, &site()).expect("converts");
    let comments = converted.header.comments.join("\n");
    assert!(
        comments.contains("Converted from a LEMI-025 10 Hz text file."),
        "{comments}"
    );
    assert!(comments.contains("the text file's values"), "{comments}");
    assert!(!comments.contains("DAC bias"), "{comments}");
}
