//! Black-box tests of `taratura decode`: the real binary on files made with the encoder.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::{Value, json};
use taratura_shared::protocol::{
    AcquisitionMode, ChecksumAlgorithm, DataFrame, GpsStatus, InstrumentTime, LemiBinHeader,
    LemiBinRecord, PcTime,
};

fn taratura(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Frame `i` of a test recording: second `i`, readings that encode `i` and the axis.
fn frame(i: u8) -> DataFrame {
    let mut readings_ut = [[0f32; 3]; 10];
    for (k, reading) in readings_ut.iter_mut().enumerate() {
        *reading = [
            f32::from(i) + k as f32 * 0.25,
            -20.5,
            f32::from_le_bytes(*b"L025"),
        ];
    }
    DataFrame {
        station: 3,
        time_mark: InstrumentTime::new(26, 12, 31, 23, 59, i).expect("two digits"),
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

fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("temp file");
    path.to_str().expect("UTF-8 path").to_owned()
}

fn json_lines(output: &Output) -> Vec<Value> {
    assert!(
        output.status.success(),
        "exit {:?}, stderr: {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout.clone())
        .expect("UTF-8")
        .lines()
        .map(|line| serde_json::from_str(line).expect("each line is JSON"))
        .collect()
}

fn one_line_error(output: &Output) -> String {
    assert!(!output.status.success(), "must fail");
    let stderr = String::from_utf8(output.stderr.clone()).expect("UTF-8");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr:?}");
    stderr
}

#[test]
fn raw_capture_with_garbage() {
    let dir = tempfile::tempdir().expect("temp dir");
    let garbage: [&[u8]; 4] = [b"\x13\x37L0", b"L025", b"L02\xffL", b"\x3f\x36L025\x00\x01"];
    let mut bytes = Vec::new();
    // Start in the middle of a frame, like a port opened mid-stream.
    bytes.extend_from_slice(&frame(9).encode()[100..]);
    for i in 0..4u8 {
        bytes.extend_from_slice(garbage[usize::from(i)]);
        bytes.extend_from_slice(&frame(i).encode());
    }
    bytes.extend_from_slice(&frame(5).encode()[..60]); // truncated last frame
    let file = write(dir.path(), "capture.raw", &bytes);

    let lines = json_lines(&taratura(&["decode", &file]));
    assert_eq!(lines.len(), 41);
    // Frame 0 is stamped 2026-12-31 23:59:00, minus 0.3 s.
    assert_eq!(
        lines[0],
        json!({
            "time": "2026-12-31T23:58:59.7Z",
            "station": 3,
            "variation_nt": [0.0, -20500.0, f64::from(f32::from_le_bytes(*b"L025")) * 1000.0],
            "bias_nt": [-44400.0, 310.0, 43340.0],
            "field_nt": [44400.0, -20810.0, f64::from(f32::from_le_bytes(*b"L025")) * 1000.0 - 43340.0],
            "dac": [-21000, 150, 20500],
            "temp_sensor_c": 21.5,
            "temp_electronics_c": 28.75,
            "supply_v": 11.8,
            "gps": "A"
        })
    );
    assert_eq!(lines[3]["time"], "2026-12-31T23:59:00.0Z");
    assert_eq!(lines[39]["time"], "2026-12-31T23:59:03.6Z");
    assert_eq!(lines[39]["variation_nt"][0], 3000.0 + 9.0 * 250.0);
    let skipped = 53 + garbage.iter().map(|g| g.len()).sum::<usize>() + 60;
    assert_eq!(
        lines[40],
        json!({"stats": {"frames": 4, "samples": 40, "skipped_bytes": skipped,
            "resyncs": 5, "checksum_mismatches": 0}})
    );
}

#[test]
fn time_shift_and_checksum_options() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut bad = frame(1).encode();
    bad[152] = bad[152].wrapping_add(1);
    let bytes = [frame(0).encode(), bad, frame(2).encode()].concat();
    let file = write(dir.path(), "capture.raw", &bytes);

    let lines = json_lines(&taratura(&["decode", &file, "--time-shift", "0"]));
    assert_eq!(lines.len(), 31);
    assert_eq!(lines[0]["time"], "2026-12-31T23:59:00.0Z");

    let lines = json_lines(&taratura(&["decode", &file, "--time-shift", "-0.05"]));
    assert_eq!(lines[0]["time"], "2026-12-31T23:59:00.05Z");

    let lines = json_lines(&taratura(&["decode", &file, "--checksum", "sum8"]));
    assert_eq!(lines.len(), 21);
    assert_eq!(
        lines[10]["time"], "2026-12-31T23:59:01.7Z",
        "frame 1 dropped"
    );
    assert_eq!(
        lines[20]["stats"],
        json!({"frames": 2, "samples": 20, "skipped_bytes": 153, "resyncs": 1,
            "checksum_mismatches": 1})
    );

    let args = ["decode", &file, "--checksum", "sum8", "--keep-bad-checksum"];
    let lines = json_lines(&taratura(&args));
    assert_eq!(lines.len(), 31);
    assert_eq!(lines[30]["stats"]["checksum_mismatches"], 1);

    let output = taratura(&["decode", &file, "--checksum", "crc32"]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("crc32"));
}

fn lemibin_file(frames: u8) -> Vec<u8> {
    let mut bytes = LemiBinHeader::new("LEMI025_22_0003")
        .expect("valid id")
        .encode()
        .into_bytes();
    for i in 0..frames {
        let pc_time = PcTime {
            year_since_2000: 27,
            month: 1,
            day: 1,
            hour: 0,
            minute: 0,
            second: i as i16,
            microsecond: 250_000,
        };
        bytes.extend_from_slice(
            &LemiBinRecord {
                frame: frame(i),
                pc_time,
            }
            .encode(),
        );
    }
    bytes
}

#[test]
fn lemibin_recording() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = write(
        dir.path(),
        "LEMI025_22_0003_2026-12-31.bin",
        &lemibin_file(3),
    );
    let lines = json_lines(&taratura(&["decode", &file, "--format", "lemibin"]));
    assert_eq!(lines.len(), 31);
    assert_eq!(lines[10]["time"], "2026-12-31T23:59:00.7Z");
    assert_eq!(lines[10]["variation_nt"][0], 1000.0);
    assert_eq!(
        lines[30]["stats"],
        json!({"frames": 3, "samples": 30, "skipped_bytes": 0, "resyncs": 0,
            "checksum_mismatches": 0})
    );
}

#[test]
fn truncated_lemibin_is_an_error_naming_the_offset() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bytes = lemibin_file(2);
    let file = write(dir.path(), "cut.bin", &bytes[..bytes.len() - 16]);
    let stderr = one_line_error(&taratura(&["decode", &file, "--format", "lemibin"]));
    let offset = bytes.len() - 169;
    assert!(stderr.contains(&format!("offset {offset}")), "{stderr}");
    assert!(stderr.contains("cut.bin"), "{stderr}");
}

#[test]
fn missing_file_is_an_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let missing = dir.path().join("nothing.raw");
    let missing = missing.to_str().expect("UTF-8 path");
    let stderr = one_line_error(&taratura(&["decode", missing]));
    assert!(stderr.contains("nothing.raw"), "{stderr}");
}
