//! Black box: what the recorder writes across a UT midnight is read by `taratura decode
//! --format lemibin`, the same reader MagPy-compatible files go through.

use std::process::Command;

use chrono::{DateTime, NaiveDate, TimeDelta, Utc};
use serde_json::{Value, json};
use taratura_server::recording::LemiBinRecorder;
use taratura_shared::protocol::{
    AcquisitionMode, ChecksumAlgorithm, DataFrame, GpsStatus, InstrumentTime,
};

/// The frame of GPS second `second` after 2026-12-31 23:59:58, readings that encode it.
fn frame(second: u32) -> DataFrame {
    let mark = NaiveDate::from_ymd_opt(2026, 12, 31)
        .and_then(|d| d.and_hms_opt(23, 59, 58))
        .expect("valid")
        + TimeDelta::seconds(i64::from(second));
    let mut readings_ut = [[0f32; 3]; 10];
    for (k, reading) in readings_ut.iter_mut().enumerate() {
        *reading = [second as f32 + k as f32 * 0.25, -20.5, 0.75];
    }
    DataFrame {
        station: 22,
        time_mark: InstrumentTime::from_naive(&mark).expect("BCD time"),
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
        checksum: 0,
    }
    .with_checksum(ChecksumAlgorithm::Sum8)
}

fn received(second: u32) -> DateTime<Utc> {
    // The PC receives each frame 0.25 s after its GPS mark.
    DateTime::parse_from_rfc3339("2026-12-31T23:59:58.25Z")
        .expect("time")
        .to_utc()
        + TimeDelta::seconds(i64::from(second))
}

fn decode(path: &std::path::Path) -> Vec<Value> {
    let output = Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(["decode", "--format", "lemibin", "--checksum", "sum8"])
        .arg(path)
        .output()
        .expect("the binary runs");
    assert!(
        output.status.success(),
        "exit {:?}, stderr: {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout)
        .expect("UTF-8")
        .lines()
        .map(|line| serde_json::from_str(line).expect("each line is JSON"))
        .collect()
}

#[test]
fn recordings_across_midnight_decode_with_the_cli() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut recorder = LemiBinRecorder::new(dir.path(), "LEMI025_22_0003").expect("recorder");
    // GPS seconds 23:59:58, :59 on the last day of 2026; 00:00:00, :01, :02 on the first of 2027.
    for second in 0..5 {
        recorder
            .record(&frame(second).encode(), received(second))
            .expect("recorded");
    }
    let old_day = dir.path().join("LEMI025_22_0003_2026-12-31.bin");
    let new_day = dir.path().join("LEMI025_22_0003_2027-01-01.bin");

    let lines = decode(&old_day);
    assert_eq!(lines.len(), 2 * 10 + 1);
    // The first sample is 0.3 s before its GPS mark.
    assert_eq!(lines[0]["time"], "2026-12-31T23:59:57.7Z");
    assert_eq!(lines[19]["time"], "2026-12-31T23:59:59.6Z");
    assert_eq!(lines[11]["variation_nt"][0], 1250.0);
    assert_eq!(lines[0]["station"], 22);
    assert_eq!(
        lines[20]["stats"],
        json!({"frames": 2, "samples": 20, "skipped_bytes": 0, "resyncs": 0,
            "checksum_mismatches": 0})
    );

    let lines = decode(&new_day);
    assert_eq!(lines.len(), 3 * 10 + 1);
    assert_eq!(lines[0]["time"], "2026-12-31T23:59:59.7Z");
    assert_eq!(lines[10]["time"], "2027-01-01T00:00:00.7Z");
    assert_eq!(lines[20]["variation_nt"][0], 4000.0);
    assert_eq!(lines[30]["stats"]["frames"], 3);
    assert_eq!(lines[30]["stats"]["checksum_mismatches"], 0);
}
