//! Building the 153-byte data frame from the model.
//!
//! A frame is assigned to the GPS second mark `S`; its ten readings are sampled at
//! `S − 0.3 s + i·0.1 s` (the vendor's shift, [`DEFAULT_TIME_SHIFT`]), so a frame can only be
//! sent once its last reading exists, at `S + 0.6 s`: the simulated instrument sends it at
//! [`FRAME_SEND_DELAY_S`] after the mark.

use taratura_shared::protocol::{
    AcquisitionMode, ChecksumAlgorithm, DEFAULT_TIME_SHIFT, DataFrame, GpsStatus, InstrumentTime,
    READINGS_PER_FRAME,
};

use super::model::InstrumentModel;

/// A frame for mark `S` leaves the instrument at `S + 0.7 s`.
pub const FRAME_SEND_DELAY_S: f64 = 0.7;

/// What the frame carries besides the model's readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameHeader {
    /// The time mark as the instrument's clock reads it (it may be set off the true time).
    pub time_mark: InstrumentTime,
    /// Acquisition mode now set.
    pub mode: AcquisitionMode,
    /// Check-byte algorithm.
    pub checksum: ChecksumAlgorithm,
}

/// The frame of the true GPS second `mark_s` (Unix seconds): draws ten readings.
pub fn build_frame(model: &mut InstrumentModel, mark_s: i64, header: FrameHeader) -> DataFrame {
    let mark = mark_s as f64;
    let shift_s = DEFAULT_TIME_SHIFT.as_seconds_f64();
    let mut readings_ut = [[0f32; 3]; READINGS_PER_FRAME];
    for (i, reading) in readings_ut.iter_mut().enumerate() {
        let t = mark - shift_s + 0.1 * i as f64;
        let sample = model.sample(t);
        // µT as float32 on the wire.
        *reading = sample.variation_nt.map(|nt| (nt / 1000.0) as f32);
    }
    let (tf, te) = model.temperatures_c(mark);
    let instrument = &model.truth().instrument;
    let centi = |celsius: f64| (celsius * 100.0).round() as i16;
    let gps = u8::try_from(instrument.gps.status)
        .ok()
        .and_then(GpsStatus::from_byte)
        .unwrap_or(GpsStatus::Active);
    let frame = DataFrame {
        station: instrument.station,
        time_mark: header.time_mark,
        temp_sensor_raw: centi(tf),
        temp_electronics_raw: centi(te),
        dac_codes: model.dac_codes(),
        bias_raw: model.bias_raw(),
        reserved: 0,
        readings_ut,
        mode: header.mode,
        free_flash_percent: instrument.free_flash_percent,
        supply_raw: (instrument.supply_v * 10.0).round() as u8,
        gps,
        checksum: 0,
    };
    frame.with_checksum(header.checksum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulator::truth::Truth;
    use taratura_shared::protocol::FrameDecoder;

    #[test]
    fn frame_round_trips_through_the_shared_decoder_with_the_models_values() {
        let truth = Truth::default();
        let mark: i64 = 1_767_268_800; // 2026-01-01 12:00:00 UT
        let mut model = InstrumentModel::new(&truth, 9, mark as f64 - 100.0);
        model.auto_compensate(mark as f64 - 60.0);
        let time_mark = InstrumentTime::new(26, 1, 1, 12, 0, 0).expect("valid time");
        let header = FrameHeader {
            time_mark,
            mode: AcquisitionMode::FlashAndPc,
            checksum: ChecksumAlgorithm::Sum8,
        };
        let expected_noise_free = model.display_noise_free_nt(mark as f64 - 0.3);
        let frame = build_frame(&mut model, mark, header);
        let mut decoder = FrameDecoder::default();
        decoder.push(&frame.encode());
        let decoded = decoder.next_frame().expect("one frame");
        assert_eq!(decoded, frame);
        assert!(decoded.checksum_matches(ChecksumAlgorithm::Sum8));
        assert_eq!(decoded.station, 3);
        assert_eq!(decoded.time_mark, time_mark);
        assert_eq!(decoded.supply_raw, 124);
        assert_eq!(decoded.gps, GpsStatus::Active);
        assert_eq!(decoded.dac_codes, model.dac_codes());
        assert_eq!(decoded.bias_raw, model.bias_raw());
        // Temperatures near the truth's means (±0.2 °C variation).
        assert!((decoded.temp_sensor_c() - 18.5).abs() <= 0.21);
        assert!((decoded.temp_electronics_c() - 22.0).abs() <= 0.21);
        // First reading: the noise-free value ± noise (0.015 nT rms) ± float32 rounding.
        let first = decoded.variations_nt()[0];
        for a in 0..3 {
            assert!((first[a] - expected_noise_free[a]).abs() < 0.1, "{first:?}");
        }
    }
}
