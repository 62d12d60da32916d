//! The live stream: what the server broadcasts over WebSocket to every browser.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use super::instrument::{FrameCounters, InstrumentStatus};
use chrono::TimeDelta;

use crate::lean_de::tagged_enum;
use crate::protocol::{DataFrame, DecoderStats};

tagged_enum! {
    /// One message on `/api/live`.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "type", rename_all = "snake_case")]
    pub enum LiveMessage {
        /// A decoded 153-byte frame: one second of 10 Hz samples.
        Frame(LiveFrame),
        /// A total-field reading of the reference (Overhauser/proton) magnetometer.
        Reference(ReferenceReading),
        /// The instrument's state changed (link, recording, DAC codes, control holder, ...).
        Status(Box<InstrumentStatus>),
        /// A calibration session changed: an applied event, a check, a busy action's progress.
        Calibration(Box<super::calibration::CalibrationView>),
        /// This client was too slow: the server dropped its `missed` oldest messages. The others
        /// and the serial link were not slowed down.
        Lagged { missed: u64 },
    }
}

impl LiveMessage {
    /// Decodes one message of the stream: the same result as
    /// `serde_json::from_str::<LiveMessage>`, and the same errors for text that is not one.
    ///
    /// The derived decoder of an internally tagged enum buffers the whole object in serde's
    /// private `Content` tree and decodes every payload type a second time from that buffer;
    /// in the browser that doubled the decoders of everything a message can carry (the whole
    /// calibration view included). Here the tag is read first and the payload is decoded
    /// straight from the text, by the decoders the other JSON answers use already (the
    /// payload types ignore the `type` field like any unknown one).
    pub fn from_json(text: &str) -> serde_json::Result<LiveMessage> {
        #[derive(Deserialize)]
        struct Tag {
            #[serde(rename = "type")]
            kind: String,
        }
        #[derive(Deserialize)]
        struct Lagged {
            missed: u64,
        }
        let Tag { kind } = serde_json::from_str(text)?;
        Ok(match kind.as_str() {
            "frame" => LiveMessage::Frame(serde_json::from_str(text)?),
            "reference" => LiveMessage::Reference(serde_json::from_str(text)?),
            "status" => LiveMessage::Status(serde_json::from_str(text)?),
            "calibration" => LiveMessage::Calibration(serde_json::from_str(text)?),
            "lagged" => {
                let Lagged { missed } = serde_json::from_str(text)?;
                LiveMessage::Lagged { missed }
            }
            other => {
                return Err(serde::de::Error::unknown_variant(
                    other,
                    &["frame", "reference", "status", "calibration", "lagged"],
                ));
            }
        })
    }
}

/// One 10 Hz sample in physical units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LiveSample {
    pub time: DateTime<Utc>,
    /// What the instrument reads after compensation (the value the procedure nulls), nT.
    pub variation_nt: [f64; 3],
    /// Full field along each axis, variation − bias, nT.
    pub field_nt: [f64; 3],
}

/// A frame as the browser sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LiveFrame {
    pub station: u8,
    /// The GPS time mark of the frame (before the sample shift).
    pub time_mark: DateTime<Utc>,
    /// When the server received the last byte of the frame.
    pub received_at: DateTime<Utc>,
    pub samples: Vec<LiveSample>,
    /// Compensation DAC codes X, Y, Z.
    pub dac: [i16; 3],
    /// Compensation (bias) field X, Y, Z, nT.
    pub bias_nt: [f64; 3],
    pub temp_sensor_c: f64,
    pub temp_electronics_c: f64,
    pub supply_v: f64,
    /// `A` active, `P` passive, `O` no antenna, `S` shorted antenna cable.
    pub gps: String,
    /// Acquisition mode byte: 1 FLASH, 2 PC, 3 both.
    pub mode: u8,
    pub free_flash_percent: u8,
    pub counters: FrameCounters,
}

impl LiveFrame {
    /// Builds the browser's view of a decoded frame. `shift` is the sample-time shift (the
    /// protocol's 0.3 s by default); fails only if the frame's time mark is not a calendar time.
    pub fn from_frame(
        frame: &DataFrame,
        shift: TimeDelta,
        received_at: DateTime<Utc>,
        stats: &DecoderStats,
    ) -> Option<LiveFrame> {
        let time_mark = frame.time_mark.to_utc().ok()?;
        let samples = frame
            .samples(shift)
            .ok()?
            .iter()
            .map(|s| LiveSample {
                time: s.time,
                variation_nt: s.variation_nt,
                field_nt: s.field_nt,
            })
            .collect();
        Some(LiveFrame {
            station: frame.station,
            time_mark,
            received_at,
            samples,
            dac: frame.dac_codes,
            bias_nt: frame.bias_nt(),
            temp_sensor_c: frame.temp_sensor_c(),
            temp_electronics_c: frame.temp_electronics_c(),
            supply_v: frame.supply_v(),
            gps: frame.gps.letter().to_string(),
            mode: frame.mode.byte(),
            free_flash_percent: frame.free_flash_percent,
            counters: FrameCounters::from(stats),
        })
    }
}

/// Where a reference total-field reading came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceSource {
    /// GEM GSM-90 Overhauser on a serial line.
    Gsm90,
    /// GEM GSM-19 on a serial line.
    Gsm19,
    /// An uploaded IAGA-2002 file's F column.
    Iaga,
    /// Typed in by the operator.
    Manual,
}

/// One total-field reading of the reference magnetometer at its pillar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceReading {
    pub time: DateTime<Utc>,
    pub f_nt: f64,
    /// The instrument's quality figure where it gives one (GSM-90 `qq`).
    pub quality: Option<u16>,
    pub source: ReferenceSource,
}

#[cfg(test)]
mod tests {
    use chrono::{NaiveDate, TimeDelta};

    use super::*;
    use crate::protocol::{AcquisitionMode, GpsStatus, InstrumentTime};

    fn frame() -> DataFrame {
        let mark = NaiveDate::from_ymd_opt(2026, 12, 12)
            .and_then(|d| d.and_hms_opt(5, 30, 0))
            .expect("valid time");
        let mut readings_ut = [[0.0f32; 3]; 10];
        for (i, r) in readings_ut.iter_mut().enumerate() {
            *r = [0.001 * i as f32, -0.002, 0.5];
        }
        DataFrame {
            station: 7,
            time_mark: InstrumentTime::from_naive(&mark).expect("BCD time"),
            temp_sensor_raw: 2150,
            temp_electronics_raw: 3010,
            dac_codes: [100, -200, 21_000],
            bias_raw: [400, -800, 18_000],
            reserved: 0,
            readings_ut,
            mode: AcquisitionMode::Pc,
            free_flash_percent: 88,
            supply_raw: 123,
            gps: GpsStatus::Active,
            checksum: 0,
        }
    }

    #[test]
    fn live_frame_carries_physical_units_and_shifted_sample_times() {
        let stats = DecoderStats {
            frames: 5,
            skipped_bytes: 3,
            resyncs: 1,
            checksum_mismatches: 0,
        };
        let received = DateTime::from_timestamp(1_797_000_000, 0).expect("time");
        let live = LiveFrame::from_frame(&frame(), TimeDelta::milliseconds(300), received, &stats)
            .expect("calendar time");
        assert_eq!(live.samples.len(), 10);
        assert_eq!(
            live.samples[0].time.to_rfc3339(),
            "2026-12-12T05:29:59.700+00:00"
        );
        assert_eq!(
            live.samples[9].time.to_rfc3339(),
            "2026-12-12T05:30:00.600+00:00"
        );
        // Bias: 400 / 400 µT = 1000 nT; full field = variation − bias.
        assert_eq!(live.bias_nt, [1000.0, -2000.0, 45_000.0]);
        let s = live.samples[3];
        assert!((s.variation_nt[0] - 3.0).abs() < 1e-3);
        assert!((s.field_nt[2] - (500.0 - 45_000.0)).abs() < 1e-3);
        assert_eq!(live.gps, "A");
        assert_eq!(live.mode, 2);
        assert!((live.supply_v - 12.3).abs() < 1e-12);
        assert!((live.temp_sensor_c - 21.5).abs() < 1e-12);
        assert_eq!(live.counters.resyncs, 1);
    }

    /// `from_json` decodes exactly what the derived decoder does, variant by variant.
    #[test]
    fn from_json_agrees_with_the_derived_decoder() {
        let stats = DecoderStats {
            frames: 5,
            skipped_bytes: 3,
            resyncs: 1,
            checksum_mismatches: 0,
        };
        let received = DateTime::from_timestamp(1_797_000_000, 123_456_789).expect("time");
        let live = LiveFrame::from_frame(&frame(), TimeDelta::milliseconds(300), received, &stats)
            .expect("calendar time");
        let messages = [
            LiveMessage::Frame(live),
            LiveMessage::Reference(ReferenceReading {
                time: received,
                f_nt: 47_123.456_789_012_34,
                quality: Some(99),
                source: ReferenceSource::Gsm90,
            }),
            LiveMessage::Reference(ReferenceReading {
                time: received,
                f_nt: 0.1 + 0.2,
                quality: None,
                source: ReferenceSource::Manual,
            }),
            LiveMessage::Status(Box::new(InstrumentStatus::new("/dev/ttyUSB0"))),
            LiveMessage::Lagged { missed: 4 },
        ];
        for message in messages {
            let text = serde_json::to_string(&message).expect("json");
            let derived: LiveMessage = serde_json::from_str(&text).expect("derived");
            assert_eq!(LiveMessage::from_json(&text).expect("from_json"), derived);
            assert_eq!(derived, message);
        }
        for bad in [
            r#"{"type":"nonsense"}"#,
            r#"{"missed":4}"#,
            r#"{"type":"lagged"}"#,
            r#"{"type":"reference","f_nt":"x"}"#,
            "not json",
        ] {
            assert!(serde_json::from_str::<LiveMessage>(bad).is_err(), "{bad}");
            assert!(LiveMessage::from_json(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn messages_are_tagged_by_type() {
        let json = serde_json::to_value(LiveMessage::Lagged { missed: 4 }).expect("json");
        assert_eq!(json, serde_json::json!({"type": "lagged", "missed": 4}));
        let back: LiveMessage = serde_json::from_value(json).expect("parse");
        assert_eq!(back, LiveMessage::Lagged { missed: 4 });
    }
}
