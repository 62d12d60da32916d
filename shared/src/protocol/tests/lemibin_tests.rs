//! LemiBin: header bytes, record layout, round trips, whole-file reading.

use chrono::{NaiveDate, TimeZone, Utc};
use proptest::prelude::*;

use super::strategies;
use crate::protocol::frame::FrameError;
use crate::protocol::lemibin::MIN_HEADER_LEN;
use crate::protocol::{
    DataFrame, LemiBinError, LemiBinHeader, LemiBinReader, LemiBinRecord, PcTime, RECORD_LEN,
};

const MARTAS_HEADER: &str = "LemiBin LEMI025_22_0003 [x,y,z,t1,t2] [X,Y,Z,T_sensor,T_elec] \
[nT,nT,nT,deg_C,deg_C] [0.001,0.001,0.001,100,100] <4cb6B8hb30f3BcBcc5hL 169\n";

fn sample_frame() -> DataFrame {
    let mut bytes = [0u8; 153];
    bytes[..4].copy_from_slice(b"L025");
    bytes[4] = 22;
    bytes[5..11].copy_from_slice(&[0x26, 0x12, 0x12, 0x05, 0x25, 0x55]);
    bytes[28..32].copy_from_slice(&1.5f32.to_le_bytes());
    bytes[148] = 2;
    bytes[151] = b'A';
    DataFrame::decode(&bytes).expect("believable")
}

#[test]
fn header_is_the_martas_line() {
    let header = LemiBinHeader::new("LEMI025_22_0003").expect("valid id");
    assert_eq!(header.encode(), MARTAS_HEADER);
    assert_eq!(
        LemiBinHeader::parse(MARTAS_HEADER.as_bytes()),
        Ok((header, MARTAS_HEADER.len()))
    );
    // Even a one-letter id keeps the first 60 bytes ASCII, as MagPy needs.
    let short = LemiBinHeader::new("A").expect("valid id").encode();
    assert!(short.len() >= MIN_HEADER_LEN, "{} bytes", short.len());
    assert!(short.as_bytes()[..MIN_HEADER_LEN].is_ascii());
}

#[test]
fn header_errors() {
    assert_eq!(
        LemiBinHeader::new("LEMI 025"),
        Err(LemiBinError::BadSensorId("LEMI 025".into()))
    );
    assert!(LemiBinHeader::new("").is_err());
    assert!(LemiBinHeader::new("LEMI\u{e8}").is_err());
    assert_eq!(
        LemiBinHeader::parse(b"LemiBin LEMI025_1 [x] 170\n"),
        Err(LemiBinError::UnsupportedRecordLength(170))
    );
    assert_eq!(
        LemiBinHeader::parse(b"LemiBin\n"),
        Err(LemiBinError::MissingSensorId)
    );
    assert_eq!(
        LemiBinHeader::parse(b"IAGA-2002 BOU\n"),
        Err(LemiBinError::NotLemiBin("IAGA-2002 BOU".into()))
    );
    assert_eq!(
        LemiBinHeader::parse(b"LemiBin LEMI025_1"),
        Err(LemiBinError::NoHeaderLine(1024))
    );
    assert_eq!(
        LemiBinHeader::parse(b"LemiBin \xff\n"),
        Err(LemiBinError::HeaderNotAscii)
    );
    // A minimal header without the MARTAS columns is accepted.
    let (header, len) = LemiBinHeader::parse(b"LemiBin LEMI025_7\nrest").expect("minimal");
    assert_eq!((header.sensor_id.as_str(), len), ("LEMI025_7", 18));
}

#[test]
fn record_layout_is_frame_then_pc_time() {
    let time = NaiveDate::from_ymd_opt(2026, 12, 12)
        .and_then(|d| d.and_hms_micro_opt(5, 25, 55, 123_456))
        .expect("valid")
        .and_utc();
    let pc_time = PcTime::from_utc(&time).expect("in range");
    let record = LemiBinRecord {
        frame: sample_frame(),
        pc_time,
    };
    let bytes = record.encode();
    assert_eq!(bytes.len(), 169);
    assert_eq!(bytes[..153], sample_frame().encode());
    // 26, 12, 12, 5, 25, 55 as int16 LE, then 123456 = 0x0001E240 as uint32 LE.
    assert_eq!(
        bytes[153..],
        [
            26, 0, 12, 0, 12, 0, 5, 0, 25, 0, 55, 0, 0x40, 0xE2, 0x01, 0x00
        ]
    );
    let back = LemiBinRecord::decode(&bytes, &Default::default()).expect("believable");
    assert_eq!(back, record);
    assert_eq!(back.pc_time.to_utc(), Ok(time));
}

#[test]
fn pc_time_errors() {
    let invalid = PcTime {
        year_since_2000: 26,
        month: 2,
        day: 30,
        hour: 0,
        minute: 0,
        second: 0,
        microsecond: 0,
    };
    assert_eq!(invalid.to_utc(), Err(LemiBinError::InvalidPcTime(invalid)));
    let negative = PcTime {
        month: -1,
        ..invalid
    };
    assert!(negative.to_utc().is_err());
    let far = Utc
        .with_ymd_and_hms(40000, 1, 1, 0, 0, 0)
        .single()
        .expect("valid");
    assert_eq!(
        PcTime::from_utc(&far),
        Err(LemiBinError::YearOutOfRange(40000))
    );
}

fn file_of(records: &[LemiBinRecord]) -> Vec<u8> {
    let mut bytes = LemiBinHeader::new("LEMI025_22_0003")
        .expect("valid id")
        .encode()
        .into_bytes();
    for record in records {
        bytes.extend_from_slice(&record.encode());
    }
    bytes
}

fn records(count: usize) -> Vec<LemiBinRecord> {
    (0..count)
        .map(|i| {
            let mut frame = sample_frame();
            frame.readings_ut[3][1] = i as f32 * 0.25;
            LemiBinRecord {
                frame,
                pc_time: PcTime {
                    year_since_2000: 26,
                    month: 12,
                    day: 12,
                    hour: 5,
                    minute: 25,
                    second: 55,
                    microsecond: i as u32,
                },
            }
        })
        .collect()
}

#[test]
fn reader_reads_every_record() {
    let written = records(5);
    let bytes = file_of(&written);
    let reader = LemiBinReader::new(&bytes).expect("header");
    assert_eq!(reader.header().sensor_id, "LEMI025_22_0003");
    let read: Vec<_> = reader.collect::<Result<_, _>>().expect("all complete");
    assert_eq!(read, written);
}

#[test]
fn truncated_last_record_names_its_offset() {
    let bytes = file_of(&records(3));
    let cut = &bytes[..bytes.len() - 20];
    let mut reader = LemiBinReader::new(cut).expect("header");
    for _ in 0..2 {
        assert!(matches!(reader.next(), Some(Ok(_))));
    }
    let offset = MARTAS_HEADER.len() + 2 * RECORD_LEN;
    assert_eq!(
        reader.next(),
        Some(Err(LemiBinError::Truncated { offset, got: 149 }))
    );
    assert_eq!(reader.next(), None);
    let message = LemiBinError::Truncated { offset, got: 149 }.to_string();
    assert!(message.contains(&format!("offset {offset}")), "{message}");
}

#[test]
fn a_bad_frame_is_reported_and_reading_goes_on() {
    let mut bytes = file_of(&records(3));
    let second = MARTAS_HEADER.len() + RECORD_LEN;
    bytes[second + 151] = b'Z'; // GPS status
    let results: Vec<_> = LemiBinReader::new(&bytes).expect("header").collect();
    assert_eq!(results.len(), 3);
    assert!(results[0].is_ok() && results[2].is_ok());
    assert_eq!(
        results[1],
        Err(LemiBinError::BadFrame {
            offset: second,
            source: FrameError::BadGpsStatus(b'Z')
        })
    );
}

fn pc_time() -> impl Strategy<Value = PcTime> {
    (any::<[i16; 6]>(), any::<u32>()).prop_map(|(f, microsecond)| PcTime {
        year_since_2000: f[0],
        month: f[1],
        day: f[2],
        hour: f[3],
        minute: f[4],
        second: f[5],
        microsecond,
    })
}

proptest! {
    #[test]
    fn record_round_trip(frame in strategies::frame(), pc_time in pc_time()) {
        let record = LemiBinRecord { frame, pc_time };
        let bytes = record.encode();
        let back = LemiBinRecord::decode(&bytes, &Default::default()).expect("believable");
        prop_assert_eq!(back, record);
        prop_assert_eq!(back.encode(), bytes);
    }

    #[test]
    fn pc_time_round_trip(micros in 946_684_800_000_000i64..4_102_444_800_000_000) {
        // Any instant of 2000‥2099 at microsecond resolution.
        let time = Utc.timestamp_micros(micros).single().expect("in range");
        let stored = PcTime::from_utc(&time).expect("in range");
        prop_assert_eq!(stored.to_utc(), Ok(time));
    }
}
