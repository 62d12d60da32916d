//! Black-box tests of `taratura convert`: the real binary on LemiBin files made with the
//! encoder, read back with the project's IAGA-2002 reader and, where available, with MagPy.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use taratura_tests::magpy::{magpy_python, magpy_summaries};

use taratura_shared::iaga::{IagaFile, parse_iaga};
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

/// Bias of every frame: X −44 400 nT, Y +310 nT, Z +43 340 nT (units of 2.5 nT).
const BIAS_RAW: [i16; 3] = [-17_760, 124, 17_336];

/// The variation X (µT) of the reading at `t` seconds after 01:00:00: a 0.5 nT/min ramp
/// and a 2 nT wave of 10 minutes.
fn variation_x_ut(t: f64) -> f64 {
    -23.4 + (0.5 * t / 60.0 + 2.0 * (std::f64::consts::TAU * t / 600.0).sin()) / 1000.0
}

/// The frame whose GPS mark is `second` seconds after 2026-12-11 01:00:00 (its readings are
/// 0.3 s earlier, at `second − 0.3 + i·0.1`).
fn frame(second: u32) -> DataFrame {
    let mut readings_ut = [[0f32; 3]; 10];
    for (i, reading) in readings_ut.iter_mut().enumerate() {
        let t = f64::from(second) - 0.3 + i as f64 * 0.1;
        *reading = [variation_x_ut(t) as f32, 0.25, -1.5];
    }
    let (minute, sec) = (second / 60, second % 60);
    DataFrame {
        station: 22,
        time_mark: InstrumentTime::new(
            26,
            12,
            11,
            1 + (minute / 60) as u8,
            (minute % 60) as u8,
            sec as u8,
        )
        .expect("a valid time"),
        temp_sensor_raw: 2150,
        temp_electronics_raw: 2875,
        dac_codes: [-21_000, 150, 20_500],
        bias_raw: BIAS_RAW,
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

/// A LemiBin file with the frames of `seconds`.
fn lemibin(seconds: impl Iterator<Item = u32>) -> Vec<u8> {
    let mut bytes = LemiBinHeader::new("LEMI025_22_0003")
        .expect("valid id")
        .encode()
        .into_bytes();
    let received = chrono::DateTime::parse_from_rfc3339("2026-12-11T01:00:00.5Z")
        .expect("valid")
        .to_utc();
    for second in seconds {
        let record = LemiBinRecord {
            frame: frame(second),
            pc_time: PcTime::from_utc(&received).expect("in range"),
        };
        bytes.extend_from_slice(&record.encode());
    }
    bytes
}

/// 30 minutes recorded from 01:00:00 with the seconds 600–629 (01:10:00–01:10:29) lost.
fn recording(dir: &Path) -> PathBuf {
    let path = dir.join("LEMI025_22_0003_2026-12-11.bin");
    std::fs::write(
        &path,
        lemibin((0..1800).filter(|s| !(600..630).contains(s))),
    )
    .expect("write the recording");
    path
}

fn convert(input: &Path, cadence: &str, out: &Path, extra: &[&str]) -> IagaFile {
    let mut args = vec![
        "convert",
        input.to_str().expect("UTF-8 path"),
        "--to",
        "iaga2002",
        "--cadence",
        cadence,
        "--out",
        out.to_str().expect("UTF-8 path"),
    ];
    args.extend_from_slice(extra);
    let output = taratura(&args);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(output.stdout.is_empty(), "the file goes to --out");
    parse_iaga(&std::fs::read(out).expect("the output")).expect("our reader reads it")
}

fn present(file: &IagaFile) -> Vec<usize> {
    (0..file.records.len())
        .filter(|&i| file.records[i].values[0].value().is_some())
        .collect()
}

#[test]
fn one_second_day_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let input = recording(dir.path());
    let out = dir.path().join("aqu20261211vsec.sec");
    let file = convert(
        &input,
        "1s",
        &out,
        &[
            "--station",
            "AQU",
            "--station-name",
            "L'Aquila",
            "--latitude",
            "42.383",
            "--longitude",
            "13.317",
            "--elevation",
            "682",
        ],
    );
    assert_eq!(file.records.len(), 86_400);
    assert_eq!(file.header.station(), Some("AQU"));
    assert_eq!(file.header.get("Station Name"), Some("L'Aquila"));
    assert_eq!(file.header.get("Geodetic Latitude"), Some("42.383"));
    assert_eq!(
        file.header.get("Data Interval Type"),
        Some("filtered 1-second (00:00.0-00:01.6)")
    );
    assert_eq!(file.header.elements, ["X", "Y", "Z", "F"].map(String::from));
    assert!(
        file.header
            .comments
            .iter()
            .any(|c| c.contains("LEMI025_22_0003, station 22")),
        "{:?}",
        file.header.comments
    );
    assert_eq!(file.records[0].time.to_string(), "2026-12-11 00:00:00");
    assert_eq!(file.records[86_399].time.to_string(), "2026-12-11 23:59:59");
    // Readings run from 00:59:59.7 to 01:29:59.6 but for the 30 frames 01:10:00–01:10:29,
    // whose readings are 01:09:59.7–01:10:29.6. A second is a value when its ±1.6 s window
    // holds ≥ 90 % of the weight: readings missing from 0.7 s after its centre on leave 93 %
    // (a value), from 0.4 s before it on leave 21 % missing (none). So 01:00:00 is none (its
    // readings start 0.3 s before the centre), 01:29:59 is a value, and about the gap
    // 01:09:59 is a value while 01:10:00 … 01:10:30 are not.
    let values = present(&file);
    let hour = 3600;
    assert_eq!(values.first(), Some(&(hour + 1)));
    assert_eq!(values.last(), Some(&(hour + 1799)));
    let lost: Vec<usize> = (hour + 1..hour + 1800)
        .filter(|i| !values.contains(i))
        .collect();
    assert_eq!(lost, (hour + 600..=hour + 630).collect::<Vec<_>>());
    assert_eq!(values.len(), 1800 - 1 - 31);
    // The values are the full field, variation − bias: X = variation − (−44 400 nT).
    for second in [1usize, 300, 599, 631, 1799] {
        let record = &file.records[hour + second];
        let x = record.values[0].value().expect("a value");
        let expected = variation_x_ut(second as f64) * 1000.0 + 44_400.0;
        // A 2 nT wave of 10 min loses 2e-6 of its amplitude in the filter; f32 readings and
        // the two decimals leave < 0.01 nT.
        assert!((x - expected).abs() < 0.01, "{second}: {x} vs {expected}");
        assert_eq!(record.values[1].value(), Some(250.0 - 310.0));
        assert_eq!(record.values[2].value(), Some(-1500.0 - 43_340.0));
        assert_eq!(record.values[3].value(), None, "F not recorded");
    }
}

#[test]
fn one_minute_day_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let input = recording(dir.path());
    let out = dir.path().join("aqu20261211vmin.min");
    let file = convert(&input, "1min", &out, &["--station", "AQU"]);
    assert_eq!(file.records.len(), 1440);
    assert_eq!(
        file.header.get("Data Interval Type"),
        Some("filtered 1-minute (00:15-01:45)")
    );
    assert_eq!(file.records[61].time.to_string(), "2026-12-11 01:01:00");
    // Minutes 01:00 … 01:29 are recorded; 01:00 has only the half of its window after it
    // (none), 01:29 all of its ±45 s (a value). The 1-second values lost to the gap,
    // 01:10:00–01:10:30, take half the weight of 01:10, and only 16 s at the far edge of
    // 01:11's window (≈ 3 %, a value).
    let values = present(&file);
    let expected: Vec<usize> = (61..90).filter(|&m| m != 70).collect();
    assert_eq!(values, expected);
    // The value is the field at the minute, the 10 min wave reduced by the filter's 0.987.
    let minute = 80usize;
    let t = (minute - 60) as f64 * 60.0;
    let x = file.records[minute].values[0].value().expect("a value");
    let wave = 2.0 * (std::f64::consts::TAU * t / 600.0).sin();
    let expected = 44_400.0 - 23_400.0 + 0.5 * t / 60.0 + 0.987 * wave;
    assert!((x - expected).abs() < 0.01, "{x} vs {expected}");
}

#[test]
fn stdout_and_errors() {
    let dir = tempfile::tempdir().expect("temp dir");
    let input = recording(dir.path());
    let path = input.to_str().expect("UTF-8 path");
    let output = taratura(&["convert", path, "--to", "iaga2002", "--cadence", "1min"]);
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).expect("UTF-8");
    assert!(
        text.starts_with(" Format                 IAGA-2002"),
        "{text:.80}"
    );
    assert_eq!(
        text.lines()
            .filter(|l| l.starts_with("2026-12-11 "))
            .count(),
        1440
    );

    let fail = |args: &[&str]| {
        let output = taratura(args);
        assert!(!output.status.success(), "{args:?} succeeded");
        let stderr = String::from_utf8_lossy(&output.stderr).trim().to_string();
        // Ours are one line; clap's usage errors (exit status 2) add a hint.
        if output.status.code() != Some(2) {
            assert_eq!(stderr.lines().count(), 1, "{stderr}");
        }
        (output.status.code(), stderr)
    };
    let (_, message) = fail(&[
        "convert",
        path,
        "--to",
        "iaga2002",
        "--cadence",
        "1s",
        "--station",
        "aq",
    ]);
    assert!(
        message.contains("station code \"aq\" must be three upper-case letters or digits"),
        "{message}"
    );
    let (code, message) = fail(&["convert", path, "--to", "iaga2002", "--cadence", "5s"]);
    assert_eq!(code, Some(2));
    assert!(message.contains("'5s'"), "{message}");
    let (_, message) = fail(&[
        "convert",
        path,
        "--to",
        "iaga2002",
        "--cadence",
        "1s",
        "--time-shift",
        "0.25",
    ]);
    assert!(message.contains("is not on the 0.1 s grid"), "{message}");
    let not_lemibin = dir.path().join("notes.txt");
    std::fs::write(&not_lemibin, "hello\n").expect("write");
    let (_, message) = fail(&[
        "convert",
        not_lemibin.to_str().expect("UTF-8"),
        "--to",
        "iaga2002",
        "--cadence",
        "1s",
    ]);
    assert!(message.contains("notes.txt"), "{message}");
    let mut truncated = std::fs::read(&input).expect("read");
    truncated.truncate(truncated.len() - 5);
    let cut = dir.path().join("cut.bin");
    std::fs::write(&cut, &truncated).expect("write");
    let (_, message) = fail(&[
        "convert",
        cut.to_str().expect("UTF-8"),
        "--to",
        "iaga2002",
        "--cadence",
        "1s",
    ]);
    assert!(message.contains("offset"), "{message}");
    let empty = dir.path().join("empty.bin");
    std::fs::write(&empty, lemibin(0..0)).expect("write");
    let (_, message) = fail(&[
        "convert",
        empty.to_str().expect("UTF-8"),
        "--to",
        "iaga2002",
        "--cadence",
        "1s",
    ]);
    assert!(
        message.contains("the recording has no samples"),
        "{message}"
    );
}

#[test]
fn magpy_reads_both_files() {
    let Some(python) = magpy_python() else { return };
    let dir = tempfile::tempdir().expect("temp dir");
    let input = recording(dir.path());
    let second = dir.path().join("aqu20261211vsec.sec");
    let minute = dir.path().join("aqu20261211vmin.min");
    let ours_second = convert(&input, "1s", &second, &["--station", "AQU"]);
    let ours_minute = convert(&input, "1min", &minute, &["--station", "AQU"]);
    let read = magpy_summaries(&python, &[second.clone(), minute.clone()]);
    for (summary, ours, period) in [
        (&read[0], &ours_second, 1.0),
        (&read[1], &ours_minute, 60.0),
    ] {
        let values = present(ours);
        assert_eq!(summary["records"], ours.records.len(), "{summary}");
        assert_eq!(summary["station"], "AQU", "{summary}");
        assert_eq!(summary["present"], values.len(), "{summary}");
        assert_eq!(summary["first"], values[0], "{summary}");
        let x = ours.records[values[0] + 10].values[0]
            .value()
            .expect("value");
        let theirs = summary["x"].as_f64().expect("x");
        assert!((theirs - x).abs() < 1e-9, "{summary} vs {x}");
        assert_eq!(summary["period"].as_f64(), Some(period), "{summary}");
    }
}
