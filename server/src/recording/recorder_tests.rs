//! The recorder: exact bytes, UT-day files, resuming after a restart, damaged files, the task.

use std::path::Path;
use std::sync::Arc;

use chrono::{DateTime, NaiveDate, Utc};
use taratura_shared::protocol::{
    AcquisitionMode, DataFrame, FRAME_LEN, GpsStatus, InstrumentTime, LemiBinHeader, LemiBinReader,
    RECORD_LEN,
};
use tokio::sync::broadcast;

use super::LemiBinRecorder;
use crate::recording::{RecordedFrame, RecorderSummary, run_recorder};

const SENSOR: &str = "LEMI025_22_0003";

fn header() -> Vec<u8> {
    LemiBinHeader::new(SENSOR)
        .expect("valid id")
        .encode()
        .into_bytes()
}

/// Frame `i`: GPS mark second `i % 60` before 2027, readings that encode `i`, and a check byte
/// that no algorithm would compute (it must be stored as it came).
fn raw_frame(i: u32) -> [u8; FRAME_LEN] {
    let mut readings_ut = [[0f32; 3]; 10];
    for (k, reading) in readings_ut.iter_mut().enumerate() {
        *reading = [i as f32 + k as f32 * 0.125, -20.5, 1.0];
    }
    DataFrame {
        station: 22,
        time_mark: InstrumentTime::new(26, 12, 31, 23, 59, (i % 60) as u8).expect("BCD"),
        temp_sensor_raw: 2150,
        temp_electronics_raw: 2875,
        dac_codes: [-21_000, 150, 20_500],
        bias_raw: [-17_760, 124, 17_336],
        reserved: 0,
        readings_ut,
        mode: AcquisitionMode::Pc,
        free_flash_percent: 50,
        supply_raw: 118,
        gps: GpsStatus::Active,
        checksum: (i as u8).wrapping_mul(37),
    }
    .encode()
}

fn at(y: i32, mo: u32, d: u32, h: u32, mi: u32, s: u32, micro: u32) -> DateTime<Utc> {
    NaiveDate::from_ymd_opt(y, mo, d)
        .and_then(|date| date.and_hms_micro_opt(h, mi, s, micro))
        .expect("valid")
        .and_utc()
}

/// Frames and reception times read back from a file, through the shared LemiBin reader.
fn read_back(path: &Path) -> Vec<([u8; FRAME_LEN], DateTime<Utc>)> {
    let bytes = std::fs::read(path).expect("recording exists");
    let reader = LemiBinReader::new(&bytes).expect("LemiBin header");
    assert_eq!(reader.header().sensor_id, SENSOR);
    reader
        .map(|record| {
            let record = record.expect("whole, believable record");
            (
                record.frame.encode(),
                record.pc_time.to_utc().expect("calendar time"),
            )
        })
        .collect()
}

fn file_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|entry| {
            entry
                .expect("entry")
                .file_name()
                .into_string()
                .expect("UTF-8")
        })
        .collect();
    names.sort();
    names
}

#[test]
fn frames_across_ut_midnight_go_to_two_day_files() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
    let times = [
        at(2026, 12, 31, 23, 59, 58, 123_456),
        at(2026, 12, 31, 23, 59, 59, 999_999),
        at(2027, 1, 1, 0, 0, 0, 0),
        at(2027, 1, 1, 0, 0, 1, 500_000),
    ];
    for (i, time) in times.iter().enumerate() {
        recorder
            .record(&raw_frame(i as u32), *time)
            .expect("written");
    }
    assert_eq!(
        file_names(dir.path()),
        [
            "LEMI025_22_0003_2026-12-31.bin",
            "LEMI025_22_0003_2027-01-01.bin"
        ]
    );
    let first = dir.path().join("LEMI025_22_0003_2026-12-31.bin");
    let second = recorder.day_path(NaiveDate::from_ymd_opt(2027, 1, 1).expect("date"));
    assert_eq!(recorder.current_path(), Some(second.as_path()));
    for (path, frames) in [(&first, 0..2), (&second, 2..4)] {
        let bytes = std::fs::read(path).expect("file");
        let header = header();
        assert_eq!(
            &bytes[..header.len()],
            header.as_slice(),
            "exact header line"
        );
        assert_eq!(bytes.len(), header.len() + 2 * RECORD_LEN);
        for (k, i) in frames.clone().enumerate() {
            let record = &bytes[header.len() + k * RECORD_LEN..][..RECORD_LEN];
            assert_eq!(&record[..FRAME_LEN], raw_frame(i as u32).as_slice());
        }
        let expected: Vec<_> = frames.map(|i| (raw_frame(i as u32), times[i])).collect();
        assert_eq!(read_back(path), expected);
    }
}

#[test]
fn the_reception_time_is_stored_as_martas_does() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
    recorder
        .record(&raw_frame(0), at(2026, 12, 12, 5, 30, 1, 250_000))
        .expect("written");
    let bytes = std::fs::read(recorder.current_path().expect("a file")).expect("file");
    let time = &bytes[header().len() + FRAME_LEN..];
    // Six little-endian int16 (year − 2000, month, day, hour, minute, second), one uint32 µs.
    let mut expected = Vec::new();
    for short in [26i16, 12, 12, 5, 30, 1] {
        expected.extend_from_slice(&short.to_le_bytes());
    }
    expected.extend_from_slice(&250_000u32.to_le_bytes());
    assert_eq!(time, expected.as_slice());
}

#[test]
fn a_restart_appends_to_the_file_of_the_day_without_a_second_header() {
    let dir = tempfile::tempdir().expect("temp dir");
    let t0 = at(2026, 12, 12, 10, 0, 0, 0);
    let times: Vec<_> = (0..4).map(|s| t0 + chrono::TimeDelta::seconds(s)).collect();
    {
        let mut recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
        recorder.record(&raw_frame(0), times[0]).expect("written");
        recorder.record(&raw_frame(1), times[1]).expect("written");
    }
    let mut recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
    recorder.record(&raw_frame(2), times[2]).expect("written");
    recorder.record(&raw_frame(3), times[3]).expect("written");
    assert_eq!(file_names(dir.path()), ["LEMI025_22_0003_2026-12-12.bin"]);
    let path = recorder.current_path().expect("file");
    let bytes = std::fs::read(path).expect("file");
    assert_eq!(bytes.len(), header().len() + 4 * RECORD_LEN);
    let expected: Vec<_> = (0..4).map(|i| (raw_frame(i), times[i as usize])).collect();
    assert_eq!(read_back(path), expected);
}

#[test]
fn a_file_with_another_header_is_left_alone_and_a_suffixed_one_used() {
    let dir = tempfile::tempdir().expect("temp dir");
    let taken = dir.path().join("LEMI025_22_0003_2026-12-12.bin");
    let foreign = b"LemiBin LEMI025_22_0003 some other layout 169\n".to_vec();
    std::fs::write(&taken, &foreign).expect("write");
    let t = at(2026, 12, 12, 10, 0, 0, 0);
    for restart in 0..2u32 {
        let mut recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
        recorder.record(&raw_frame(restart), t).expect("written");
    }
    assert_eq!(std::fs::read(&taken).expect("file"), foreign, "untouched");
    let suffixed = dir.path().join("LEMI025_22_0003_2026-12-12_1.bin");
    // The second run resumed the suffixed file rather than making another.
    assert_eq!(
        file_names(dir.path()),
        [
            "LEMI025_22_0003_2026-12-12.bin",
            "LEMI025_22_0003_2026-12-12_1.bin"
        ]
    );
    assert_eq!(read_back(&suffixed), [(raw_frame(0), t), (raw_frame(1), t)]);
}

#[test]
fn a_torn_last_record_is_cut_off_before_appending() {
    let dir = tempfile::tempdir().expect("temp dir");
    let t = at(2026, 12, 12, 10, 0, 0, 0);
    let path = {
        let mut recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
        recorder.record(&raw_frame(0), t).expect("written");
        recorder.current_path().expect("file").to_path_buf()
    };
    // A crash in the middle of the second record.
    let mut bytes = std::fs::read(&path).expect("file");
    bytes.extend_from_slice(&raw_frame(1)[..100]);
    std::fs::write(&path, &bytes).expect("write");
    let mut recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
    recorder.record(&raw_frame(2), t).expect("written");
    assert_eq!(read_back(&path), [(raw_frame(0), t), (raw_frame(2), t)]);
}

#[test]
fn an_empty_or_torn_header_is_rewritten() {
    for existing in [Vec::new(), header()[..30].to_vec()] {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("LEMI025_22_0003_2026-12-12.bin");
        std::fs::write(&path, &existing).expect("write");
        let t = at(2026, 12, 12, 10, 0, 0, 0);
        let mut recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
        recorder.record(&raw_frame(0), t).expect("written");
        assert_eq!(recorder.current_path(), Some(path.as_path()));
        assert_eq!(read_back(&path), [(raw_frame(0), t)]);
    }
}

#[test]
fn bad_input_is_refused_and_nothing_written() {
    let dir = tempfile::tempdir().expect("temp dir");
    let err = LemiBinRecorder::new(dir.path(), "LEMI 025").expect_err("space in the id");
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
    assert!(err.to_string().contains("\"LEMI 025\""), "{err}");

    let mut recorder = LemiBinRecorder::new(dir.path().join("sub"), SENSOR).expect("recorder");
    let mut not_a_frame = raw_frame(0);
    not_a_frame[0] = b'X';
    let err = recorder
        .record(&not_a_frame, at(2026, 12, 12, 10, 0, 0, 0))
        .expect_err("bad tag");
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidData);
    assert!(err.to_string().starts_with("not a LEMI-025 frame"), "{err}");
    let err = recorder
        .record(&raw_frame(0), at(40_000, 1, 1, 0, 0, 0, 0))
        .expect_err("year");
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
    assert_eq!(file_names(&dir.path().join("sub")), Vec::<String>::new());
}

#[test]
fn a_write_failure_is_an_error_and_the_next_frame_retries() {
    let dir = tempfile::tempdir().expect("temp dir");
    let recordings = dir.path().join("recordings");
    let mut recorder = LemiBinRecorder::new(&recordings, SENSOR).expect("recorder");
    std::fs::remove_dir(&recordings).expect("remove the folder");
    let t = at(2026, 12, 12, 10, 0, 0, 0);
    let err = recorder.record(&raw_frame(0), t).expect_err("no folder");
    assert_eq!(err.kind(), std::io::ErrorKind::NotFound);
    assert!(
        err.to_string().contains("LEMI025_22_0003_2026-12-12.bin"),
        "{err}"
    );
    std::fs::create_dir(&recordings).expect("folder back");
    recorder.record(&raw_frame(1), t).expect("written");
    assert_eq!(
        read_back(recorder.current_path().expect("file")),
        [(raw_frame(1), t)]
    );
}

fn recorded(i: u32, time: DateTime<Utc>) -> Arc<RecordedFrame> {
    Arc::new(RecordedFrame {
        raw: raw_frame(i),
        received_at: time,
    })
}

#[tokio::test]
async fn the_task_records_the_broadcast_and_counts_lost_frames() {
    let dir = tempfile::tempdir().expect("temp dir");
    let recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
    let t = at(2026, 12, 12, 10, 0, 0, 0);
    let (frames, rx) = broadcast::channel(2);
    // Five frames before the recorder runs: the three oldest are lost.
    for i in 0..5 {
        frames.send(recorded(i, t)).expect("a receiver");
    }
    drop(frames);
    let (health, watcher) = tokio::sync::watch::channel(Default::default());
    let summary = run_recorder(rx, recorder, health).await;
    assert_eq!(
        summary,
        RecorderSummary {
            recorded: 2,
            lost: 3,
            failed: 0
        }
    );
    let health = watcher.borrow().clone();
    assert_eq!((health.recorded, health.lost, health.failed), (2, 3, 0));
    let path = dir.path().join("LEMI025_22_0003_2026-12-12.bin");
    assert_eq!(read_back(&path), [(raw_frame(3), t), (raw_frame(4), t)]);
}

#[tokio::test]
async fn the_task_survives_frames_it_cannot_write() {
    let dir = tempfile::tempdir().expect("temp dir");
    let recorder = LemiBinRecorder::new(dir.path(), SENSOR).expect("recorder");
    let t = at(2026, 12, 12, 10, 0, 0, 0);
    let (frames, rx) = broadcast::channel(16);
    let (task, mut health) = crate::recording::spawn_recorder(rx, recorder);
    let mut bad = RecordedFrame {
        raw: raw_frame(0),
        received_at: t,
    };
    bad.raw[148] = 9;
    frames.send(Arc::new(bad)).expect("a receiver");
    // The failure shows in the health before the next frame comes.
    let failing = health
        .wait_for(|h| h.failing)
        .await
        .expect("health published")
        .clone();
    assert_eq!(failing.failed, 1);
    assert!(
        failing
            .last_error
            .as_deref()
            .is_some_and(|e| e.contains("not a LEMI-025 frame")),
        "{failing:?}"
    );
    assert!(failing.last_error_at.is_some());
    frames.send(recorded(1, t)).expect("a receiver");
    drop(frames);
    let summary = task.await.expect("task ends when the broadcast closes");
    let health = health.borrow().clone();
    assert!(!health.failing, "recording works again: {health:?}");
    assert_eq!((health.recorded, health.failed, health.lost), (1, 1, 0));
    assert!(
        health
            .file
            .as_deref()
            .is_some_and(|f| f.ends_with("LEMI025_22_0003_2026-12-12.bin")),
        "{health:?}"
    );
    assert_eq!(
        summary,
        RecorderSummary {
            recorded: 1,
            lost: 0,
            failed: 1
        }
    );
}
