//! Data frame: known bytes, every rejection, encode/decode identity, sample times.

use chrono::TimeDelta;
use proptest::prelude::*;

use super::strategies;
use crate::Axis;
use crate::protocol::{
    AcquisitionMode, ChecksumAlgorithm, DEFAULT_TIME_SHIFT, DataFrame, FRAME_LEN, FrameError,
    GpsStatus, InstrumentTime, Plausibility,
};

/// A frame assembled byte by byte from the protocol table (not with the encoder).
fn hand_frame() -> [u8; FRAME_LEN] {
    let mut b = [0u8; FRAME_LEN];
    b[0..4].copy_from_slice(b"L025");
    b[4] = 7; // station
    b[5..11].copy_from_slice(&[0x26, 0x12, 0x12, 0x05, 0x25, 0x55]); // 2026-12-12 05:25:55
    b[11..13].copy_from_slice(&[0x29, 0x09]); // TF 2345 → 23.45 °C
    b[13..15].copy_from_slice(&[0x6A, 0xFF]); // TE −150 → −1.50 °C
    b[15..17].copy_from_slice(&[0xE8, 0x03]); // DAC X 1000
    b[17..19].copy_from_slice(&[0x18, 0xFC]); // DAC Y −1000
    b[19..21].copy_from_slice(&[0xFF, 0x7F]); // DAC Z 32767
    b[21..23].copy_from_slice(&[0x90, 0x01]); // bias X 400 → 1 µT = 1000 nT
    b[23..25].copy_from_slice(&[0x60, 0xF0]); // bias Y −4000 → −10 µT
    b[25..27].copy_from_slice(&[0x01, 0x00]); // bias Z 1 → 2.5 nT
    // b[27] reserved = 0
    b[28..32].copy_from_slice(&[0x00, 0x00, 0xC0, 0x3F]); // reading 0 X 1.5 µT
    b[32..36].copy_from_slice(&[0x00, 0x00, 0x10, 0xC0]); // reading 0 Y −2.25 µT
    b[36..40].copy_from_slice(&[0x00, 0x00, 0x00, 0x3E]); // reading 0 Z 0.125 µT
    b[136..140].copy_from_slice(&[0x00, 0x00, 0x80, 0x3F]); // reading 9 X 1.0 µT
    b[148] = 3; // mode FLASH+PC
    b[149] = 87; // free flash %
    b[150] = 123; // 12.3 V
    b[151] = b'A';
    b[152] = 0x5A;
    b
}

#[test]
fn decodes_every_field_of_a_hand_made_frame() {
    let frame = DataFrame::decode(&hand_frame()).expect("believable");
    assert_eq!(frame.station, 7);
    assert_eq!(frame.time_mark.to_string(), "2026-12-12 05:25:55");
    assert_eq!(frame.temp_sensor_raw, 2345);
    assert_eq!(frame.temp_sensor_c(), 23.45);
    assert_eq!(frame.temp_electronics_c(), -1.5);
    assert_eq!(frame.dac_codes, [1000, -1000, 32767]);
    assert_eq!(frame.bias_raw, [400, -4000, 1]);
    assert_eq!(frame.bias_nt(), [1000.0, -10000.0, 2.5]);
    assert_eq!(frame.reserved, 0);
    assert_eq!(frame.readings_ut[0], [1.5, -2.25, 0.125]);
    assert_eq!(frame.readings_ut[9], [1.0, 0.0, 0.0]);
    assert_eq!(frame.variations_nt()[0], [1500.0, -2250.0, 125.0]);
    assert_eq!(frame.mode, AcquisitionMode::FlashAndPc);
    assert_eq!(frame.free_flash_percent, 87);
    assert_eq!(frame.supply_raw, 123);
    assert_eq!(frame.supply_v(), 12.3);
    assert_eq!(frame.gps, GpsStatus::Active);
    assert_eq!(frame.checksum, 0x5A);
    assert_eq!(frame.encode(), hand_frame());
}

#[test]
fn samples_are_stamped_from_the_gps_mark_minus_the_shift() {
    let frame = DataFrame::decode(&hand_frame()).expect("believable");
    let samples = frame.samples(DEFAULT_TIME_SHIFT).expect("calendar time");
    let iso = |i: usize| samples[i].time.format("%Y-%m-%dT%H:%M:%S%.3f").to_string();
    assert_eq!(iso(0), "2026-12-12T05:25:54.700");
    assert_eq!(iso(3), "2026-12-12T05:25:55.000");
    assert_eq!(iso(9), "2026-12-12T05:25:55.600");
    assert_eq!(samples[0].variation_nt, [1500.0, -2250.0, 125.0]);
    // field = variation − bias
    assert_eq!(samples[0].field_nt, [500.0, 7750.0, 122.5]);
    assert_eq!(samples[9].field_nt, [0.0, 10000.0, -2.5]);
    assert!(samples.iter().enumerate().all(|(i, s)| s.index == i));

    let unshifted = frame
        .sample_time(0, TimeDelta::zero())
        .expect("calendar time");
    assert_eq!(unshifted, frame.time_mark.to_utc().expect("calendar time"));
    let odd = frame
        .sample_time(2, TimeDelta::milliseconds(350))
        .expect("calendar time");
    assert_eq!(odd.format("%H:%M:%S%.3f").to_string(), "05:25:54.850");
}

#[test]
fn the_shift_crosses_the_new_year() {
    let mut frame = DataFrame::decode(&hand_frame()).expect("believable");
    frame.time_mark = InstrumentTime::new(27, 1, 1, 0, 0, 0).expect("two digits");
    let first = frame.sample_time(0, DEFAULT_TIME_SHIFT).expect("valid");
    assert_eq!(first.to_rfc3339(), "2026-12-31T23:59:59.700+00:00");
}

/// `hand_frame()` with one byte changed must fail with exactly this error.
fn rejected(offset: usize, byte: u8) -> FrameError {
    let mut bytes = hand_frame();
    bytes[offset] = byte;
    DataFrame::decode(&bytes).expect_err("implausible")
}

fn rejected_reading(offset: usize, value: f32) -> FrameError {
    let mut bytes = hand_frame();
    bytes[offset..offset + 4].copy_from_slice(&value.to_le_bytes());
    DataFrame::decode(&bytes).expect_err("implausible")
}

#[test]
fn every_implausible_field_is_named() {
    assert_eq!(rejected(3, b'6'), FrameError::BadTag { found: *b"L026" });
    assert_eq!(
        rejected(6, 0x1A),
        FrameError::InvalidBcd {
            offset: 6,
            field: "month",
            byte: 0x1A
        }
    );
    assert_eq!(
        rejected(10, 0xF0),
        FrameError::InvalidBcd {
            offset: 10,
            field: "second",
            byte: 0xF0
        }
    );
    for (offset, byte) in [
        (6, 0x13),
        (6, 0x00),
        (7, 0x32),
        (7, 0x00),
        (8, 0x24),
        (9, 0x60),
        (10, 0x60),
    ] {
        assert!(
            matches!(rejected(offset, byte), FrameError::NotACalendarTime(_)),
            "byte {offset} = {byte:#04x}"
        );
    }
    // 30 February
    let mut bytes = hand_frame();
    bytes[6] = 0x02;
    bytes[7] = 0x30;
    assert!(matches!(
        DataFrame::decode(&bytes),
        Err(FrameError::NotACalendarTime(_))
    ));
    assert_eq!(rejected(27, 1), FrameError::ReservedNotZero(1));
    assert_eq!(rejected(148, 0), FrameError::BadMode(0));
    assert_eq!(rejected(148, 4), FrameError::BadMode(4));
    assert_eq!(rejected(151, b'X'), FrameError::BadGpsStatus(b'X'));
    assert_eq!(rejected(151, b'a'), FrameError::BadGpsStatus(b'a'));

    // reading 4 (offset 28 + 4·12 = 76), axis Y (+4)
    let FrameError::ImplausibleReading {
        reading,
        axis,
        offset,
        limit,
        ..
    } = rejected_reading(80, f32::NAN)
    else {
        panic!("expected an implausible reading");
    };
    assert_eq!((reading, axis, offset, limit), (4, Axis::Y, 80, 100.0));
    assert!(matches!(
        rejected_reading(144, f32::INFINITY),
        FrameError::ImplausibleReading {
            reading: 9,
            axis: Axis::Z,
            ..
        }
    ));
    assert!(matches!(
        rejected_reading(28, -100.01),
        FrameError::ImplausibleReading {
            reading: 0,
            axis: Axis::X,
            ..
        }
    ));
    // The limit itself is plausible, and it is a setting.
    let mut bytes = hand_frame();
    bytes[28..32].copy_from_slice(&(-100.0f32).to_le_bytes());
    assert!(DataFrame::decode(&bytes).is_ok());
    let strict = Plausibility {
        max_abs_variation_ut: 2.0,
    };
    assert!(matches!(
        DataFrame::decode_with(&hand_frame(), &strict),
        Err(FrameError::ImplausibleReading {
            reading: 0,
            axis: Axis::Y,
            ..
        })
    ));
}

#[test]
fn error_messages_name_the_byte() {
    assert_eq!(
        rejected(6, 0x1A).to_string(),
        "byte 6 (GPS time mark month) is 0x1A, not a BCD number"
    );
    assert!(rejected_reading(80, 500.0).to_string().contains("byte 80"));
}

#[test]
fn with_checksum_sets_the_check_byte() {
    let frame = DataFrame::decode(&hand_frame()).expect("believable");
    for algorithm in ChecksumAlgorithm::ALL {
        let sealed = frame.with_checksum(algorithm);
        assert!(sealed.checksum_matches(algorithm));
        assert_eq!(sealed.checksum, algorithm.compute(&hand_frame()));
        assert_eq!(sealed.encode()[..152], hand_frame()[..152]);
    }
}

proptest! {
    #[test]
    fn frame_encode_decode_identity(frame in strategies::frame()) {
        let bytes = frame.encode();
        let back = DataFrame::decode(&bytes).expect("believable by construction");
        prop_assert_eq!(back, frame);
        // Bit-exact, including −0.0 and subnormals, which `==` alone would not show.
        prop_assert_eq!(back.encode(), bytes);
        for (a, b) in back.readings_ut.iter().flatten().zip(frame.readings_ut.iter().flatten()) {
            prop_assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn physical_units_follow_the_scales(frame in strategies::frame()) {
        prop_assert_eq!((frame.temp_sensor_c() * 100.0).round(), f64::from(frame.temp_sensor_raw));
        prop_assert_eq!(
            (frame.temp_electronics_c() * 100.0).round(),
            f64::from(frame.temp_electronics_raw)
        );
        prop_assert_eq!((frame.supply_v() * 10.0).round(), f64::from(frame.supply_raw));
        for axis in 0..3 {
            // raw / 400 µT × 1000 = raw × 2.5 nT
            prop_assert_eq!(frame.bias_nt()[axis] / 2.5, f64::from(frame.bias_raw[axis]));
        }
        let samples = frame.samples(DEFAULT_TIME_SHIFT).expect("calendar time");
        for (sample, reading) in samples.iter().zip(frame.readings_ut) {
            for (axis, ut) in reading.iter().enumerate() {
                prop_assert_eq!(sample.variation_nt[axis] / 1000.0, f64::from(*ut));
                prop_assert_eq!(sample.field_nt[axis], sample.variation_nt[axis] - sample.bias_nt[axis]);
            }
        }
        let spacing = samples[9].time - samples[0].time;
        prop_assert_eq!(spacing, TimeDelta::milliseconds(900));
    }
}
