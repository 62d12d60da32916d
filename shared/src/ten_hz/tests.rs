use chrono::{DateTime, TimeDelta, Utc};

use super::*;
use crate::protocol::card::{CardBlock, CardReading};
use crate::protocol::text::TextReading;

fn at(text: &str) -> DateTime<Utc> {
    DateTime::parse_from_rfc3339(text).expect("valid").to_utc()
}

/// A card block whose mark is `second` s after 01:00:00; reading i varies with i.
fn block(second: u8) -> CardBlock {
    let mut readings = [CardReading {
        variation_ut: [0.0; 3],
        temp_sensor_raw: 2150,
        temp_electronics_raw: 2875,
    }; CARD_READINGS];
    for (i, r) in readings.iter_mut().enumerate() {
        r.variation_ut = [-23.4 + (second as f32 * 10.0 + i as f32) * 1e-4, 0.25, -1.5];
    }
    CardBlock {
        station: 22,
        time_mark: InstrumentTime::new(26, 12, 11, 1, 0, second).expect("valid"),
        latitude_bcd: [0; 5],
        longitude_bcd: [0; 6],
        gps: b'A',
        reserved: 0,
        supply_raw: 121,
        bias_raw: [-17_760, 124, 17_336],
        service: 0,
        readings,
    }
}

fn card(seconds: &[u8]) -> Vec<u8> {
    seconds.iter().flat_map(|&s| block(s).encode()).collect()
}

#[test]
fn the_format_is_told_by_the_content() {
    assert_eq!(InputFormat::detect(&card(&[0])), Some(InputFormat::Card));
    let text = b"2026 12 11 01 00 00.0 1 2 3 20 21 12.0 65\n";
    assert_eq!(InputFormat::detect(text), Some(InputFormat::Text));
    let lemibin = LemiBinHeader::new("LEMI025_22_0003").expect("id").encode();
    assert_eq!(
        InputFormat::detect(lemibin.as_bytes()),
        Some(InputFormat::LemiBin)
    );
    assert_eq!(InputFormat::detect(b" Format IAGA-2002 |\n"), None);
    assert_eq!(
        TenHzRecording::read_any(b"hello", None).map_err(|e| e.to_string()),
        Err(
            "not a LemiBin recording, compact-flash card file or 10 Hz text file of the LEMI-025"
                .into()
        )
    );
}

#[test]
fn card_readings_are_stamped_from_the_mark_less_the_shift() {
    let recording = TenHzRecording::read_any(&card(&[0, 3]), None).expect("reads");
    assert_eq!(recording.format, InputFormat::Card);
    assert_eq!(recording.readings.len(), 60);
    assert!(recording.problems.is_empty());
    let r = &recording.readings[31];
    assert_eq!(r.time, at("2026-12-11T01:00:02.8Z")); // 01:00:03 + 0.1 s − 0.3 s
    assert_eq!(
        r.variation_nt[0],
        f64::from(-23.4f32 + 31.0 * 1e-4) * 1000.0
    );
    assert_eq!(r.field_nt()[0], r.variation_nt[0] + 44_400.0);
    assert_eq!(r.temperature_c, [21.5, 28.75]);
    assert_eq!((r.supply_v, r.gps, r.station), (12.1, b'A', Some(22)));
    assert_eq!(recording.sensor_id(), "LEMI025_22");
}

#[test]
fn a_damaged_card_keeps_its_readable_blocks() {
    let mut bytes = card(&[0, 3, 6]);
    bytes[512 + 2] = b'9';
    bytes.truncate(bytes.len() - 12);
    let recording = TenHzRecording::read_any(&bytes, None).expect("reads");
    assert_eq!(recording.readings.len(), 30);
    assert_eq!(recording.problems.len(), 2);
    assert!(recording.problems[0].starts_with("block 1 (byte 512) starts with"));
    assert_eq!(
        recording.problems[1],
        "block 2 (byte 1024) is truncated: 500 of 512 bytes; left out"
    );
    let nothing = TenHzRecording::read(&bytes[512..1024], InputFormat::Card, 0.3);
    assert!(matches!(nothing, Err(TenHzError::NothingReadable { .. })));
}

#[test]
fn a_card_becomes_a_lemibin_recording_reading_for_reading() {
    let recording = TenHzRecording::read_any(&card(&[0, 3, 6]), None).expect("reads");
    let (bytes, problems) = recording
        .to_lemibin("LEMI025_22_0003", 0.3)
        .expect("writes");
    assert!(problems.is_empty(), "{problems:?}");
    assert_eq!(
        bytes.len(),
        LemiBinHeader::new("LEMI025_22_0003")
            .expect("id")
            .encode()
            .len()
            + 9 * 169
    );
    let back = TenHzRecording::read_any(&bytes, None).expect("reads back");
    assert_eq!(back.format, InputFormat::LemiBin);
    assert_eq!(back.readings.len(), recording.readings.len());
    for (a, b) in recording.readings.iter().zip(&back.readings) {
        assert_eq!(a.time, b.time);
        assert_eq!(a.variation_nt, b.variation_nt);
        assert_eq!(a.bias_nt, b.bias_nt);
        assert_eq!(a.temperature_c, b.temperature_c);
        assert_eq!(
            (a.supply_v, a.gps, a.station),
            (b.supply_v, b.gps, b.station)
        );
        assert_eq!(b.dac_codes, Some([0; 3]));
    }
}

#[test]
fn a_text_file_becomes_frames_of_whole_seconds() {
    // Readings from 01:00:00.7 to 01:00:03.1: with the 0.3 s shift the frames of 01:00:01,
    // 01:00:02 and 01:00:03 are whole; 01:00:04 has four readings and is left out.
    let start = at("2026-12-11T01:00:00.7Z");
    let mut text = String::new();
    for k in 0..35 {
        let time = (start + TimeDelta::milliseconds(100 * k)).naive_utc();
        let line = TextReading {
            time,
            field_nt: [20_996.615 + k as f64 * 0.001, -60.0, -44_840.0],
            temp_electronics_c: 28.75,
            temp_sensor_c: 21.5,
            supply_v: 12.1,
            gps: 65,
        };
        text.push_str(&line.format());
        text.push('\n');
    }
    let recording = TenHzRecording::read_any(text.as_bytes(), None).expect("reads");
    assert_eq!(recording.format, InputFormat::Text);
    assert_eq!(
        recording.readings[0].time, start,
        "text times are taken as written"
    );
    assert_eq!(recording.sensor_id(), "LEMI025");
    let (bytes, problems) = recording.to_lemibin("LEMI025", 0.3).expect("writes");
    assert_eq!(
        problems,
        [
            "the second of the GPS mark 2026-12-11 01:00:04 has 5 readings, not one at each tenth; left out"
        ]
    );
    let back = TenHzRecording::read_any(&bytes, None).expect("reads back");
    assert_eq!(back.readings.len(), 30);
    for (a, b) in recording.readings.iter().zip(&back.readings) {
        assert_eq!(a.time, b.time);
        // The frame holds µT as float32: 21 µT to 2 pT.
        assert!((a.variation_nt[0] - b.variation_nt[0]).abs() < 0.002);
        assert_eq!(b.bias_nt, [0.0; 3]);
        assert_eq!(a.temperature_c, b.temperature_c);
    }
}

#[test]
fn the_field_and_temperatures_go_to_the_filters() {
    let recording = TenHzRecording::read_any(&card(&[0, 3]), None).expect("reads");
    let fields = recording.field_samples();
    let temperatures = recording.temperature_samples();
    assert_eq!(fields.len(), 60);
    assert_eq!(fields[5].field_nt, recording.readings[5].field_nt());
    assert_eq!(temperatures[5].celsius, [21.5, 28.75]);
    assert_eq!(temperatures[5].time, fields[5].time);
}
