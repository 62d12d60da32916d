//! proptest strategies for frames and streams.

use proptest::prelude::*;

use crate::protocol::{AcquisitionMode, DataFrame, GpsStatus, InstrumentTime};

/// A calendar time the instrument can send (years 2000‥=2099).
pub fn calendar_time() -> impl Strategy<Value = InstrumentTime> {
    (0u8..=99, 1u8..=12, 1u8..=31, 0u8..24, 0u8..60, 0u8..60).prop_filter_map(
        "not a calendar date",
        |(y, mo, d, h, mi, s)| {
            InstrumentTime::new(y, mo, d, h, mi, s)
                .ok()
                .filter(InstrumentTime::is_calendar_time)
        },
    )
}

/// A variation reading within the default plausibility limit (|v| ≤ 100 µT), drawn both
/// uniformly and from raw bit patterns (tiny, subnormal, ±0, exact limits).
pub fn plausible_reading() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -100.0f32..=100.0,
        // Any bit pattern; too large ones (and NaN, ∞) get the top exponent bit cleared,
        // which brings them below 2 µT while keeping sign, mantissa and subnormals.
        4 => any::<u32>().prop_map(|bits| {
            let value = f32::from_bits(bits);
            if value.abs() <= 100.0 { value } else { f32::from_bits(bits & 0xBFFF_FFFF) }
        }),
        1 => prop_oneof![Just(0.0f32), Just(-0.0), Just(100.0), Just(-100.0), Just(f32::MIN_POSITIVE)],
    ]
}

pub fn acquisition_mode() -> impl Strategy<Value = AcquisitionMode> {
    prop_oneof![
        Just(AcquisitionMode::Flash),
        Just(AcquisitionMode::Pc),
        Just(AcquisitionMode::FlashAndPc)
    ]
}

pub fn gps_status() -> impl Strategy<Value = GpsStatus> {
    prop_oneof![
        Just(GpsStatus::Active),
        Just(GpsStatus::Passive),
        Just(GpsStatus::NoAntenna),
        Just(GpsStatus::ShortedAntenna)
    ]
}

/// Any believable frame, check byte arbitrary.
pub fn frame() -> BoxedStrategy<DataFrame> {
    let header = (
        any::<u8>(),
        calendar_time(),
        any::<i16>(),
        any::<i16>(),
        any::<[i16; 3]>(),
        any::<[i16; 3]>(),
    );
    // A Vec strategy keeps its value trees on the heap; nested arrays of 30 overflow the stack
    // of a debug test thread.
    let readings = proptest::collection::vec(plausible_reading(), 30).prop_map(|values| {
        let mut readings = [[0f32; 3]; 10];
        for (slot, value) in readings.iter_mut().flatten().zip(values) {
            *slot = value;
        }
        readings
    });
    let status = (
        acquisition_mode(),
        any::<u8>(),
        any::<u8>(),
        gps_status(),
        any::<u8>(),
    );
    (header, readings, status)
        .prop_map(
            |(
                (station, time_mark, temp_sensor_raw, temp_electronics_raw, dac_codes, bias_raw),
                readings_ut,
                (mode, free_flash_percent, supply_raw, gps, checksum),
            )| DataFrame {
                station,
                time_mark,
                temp_sensor_raw,
                temp_electronics_raw,
                dac_codes,
                bias_raw,
                reserved: 0,
                readings_ut,
                mode,
                free_flash_percent,
                supply_raw,
                gps,
                checksum,
            },
        )
        .boxed()
}

/// Line noise, rich in bytes that look like the start of a frame.
pub fn garbage() -> impl Strategy<Value = Vec<u8>> {
    let piece = prop_oneof![
        3 => proptest::collection::vec(any::<u8>(), 1..12),
        1 => Just(b"L".to_vec()),
        1 => Just(b"L0".to_vec()),
        1 => Just(b"L02".to_vec()),
        1 => Just(b"L025".to_vec()),
        1 => proptest::collection::vec(any::<u8>(), 0..8).prop_map(|tail| {
            let mut piece = b"L025".to_vec();
            piece.extend(tail);
            piece
        }),
    ];
    proptest::collection::vec(piece, 1..5).prop_map(|pieces| pieces.concat())
}
