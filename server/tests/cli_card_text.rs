//! The LEMI-025's own files — compact-flash card blocks and the vendor program's 10 Hz text
//! lines — made here, read by MagPy (`readLEMIBIN1`, `readLEMIHF`) and by us alike, reading for
//! reading; and `taratura convert` turning them into IAGA-2002, ImagCDF and LemiBin, the
//! readable blocks of a damaged card with a warning naming each block left out.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use chrono::{NaiveDateTime, TimeDelta};
use taratura_shared::cdf::{CdfFile, Values};
use taratura_shared::iaga::parse_iaga;
use taratura_shared::protocol::InstrumentTime;
use taratura_shared::protocol::card::{CARD_READINGS, CardBlock, CardReading};
use taratura_shared::protocol::text::TextReading;
use taratura_shared::ten_hz::{InputFormat, TenHzRecording};
use taratura_tests::magpy::magpy_python;
use taratura_tests::python::run_json;

fn taratura(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn x_ut(t: f64) -> f32 {
    (-23.4 + (0.5 * t / 60.0 + 2.0 * (std::f64::consts::TAU * t / 600.0).sin()) / 1000.0) as f32
}

/// The card block of the 3 s from `t` s after 01:00:00 (a multiple of 3).
fn block(t: u32) -> CardBlock {
    let mut readings = [CardReading {
        variation_ut: [0.0; 3],
        temp_sensor_raw: 2150 + (t / 60) as i16,
        temp_electronics_raw: 2875 - (t / 120) as i16,
    }; CARD_READINGS];
    for (i, r) in readings.iter_mut().enumerate() {
        r.variation_ut = [
            x_ut(f64::from(t) + i as f64 * 0.1),
            0.25 + i as f32 * 1e-5,
            -1.5,
        ];
    }
    CardBlock {
        station: 22,
        time_mark: InstrumentTime::new(
            26,
            12,
            11,
            1 + (t / 3600) as u8,
            ((t / 60) % 60) as u8,
            (t % 60) as u8,
        )
        .expect("valid"),
        latitude_bcd: [0x42, 0x23, 0x00, 0x00, 0x00],
        longitude_bcd: [0x01, 0x33, 0x19, 0x00, 0x00, 0x00],
        gps: b'A',
        reserved: 0,
        supply_raw: 121,
        bias_raw: [-17_760, 124, 17_336],
        service: 0,
        readings,
    }
}

/// A card file of `minutes` from 01:00:00.
fn card(dir: &Path, minutes: u32) -> PathBuf {
    let bytes: Vec<u8> = (0..minutes * 20)
        .flat_map(|k| block(k * 3).encode())
        .collect();
    // MagPy takes the day from a date in the name.
    let path = dir.join("lemi_20261211.B01");
    std::fs::write(&path, bytes).expect("write");
    path
}

/// A text file of `seconds` of readings from 01:00:00.0.
fn text(dir: &Path, seconds: u32) -> PathBuf {
    let start =
        NaiveDateTime::parse_from_str("2026-12-11 01:00:00", "%Y-%m-%d %H:%M:%S").expect("valid");
    let mut out = String::new();
    for k in 0..seconds * 10 {
        let t = f64::from(k) / 10.0;
        let line = TextReading {
            time: start + TimeDelta::milliseconds(100 * i64::from(k)),
            field_nt: [
                (f64::from(x_ut(t)) * 1e6).round() / 1000.0 + 44_400.0,
                -60.0 + f64::from(k % 7) * 0.001,
                -44_840.0,
            ],
            temp_electronics_c: 28.75,
            temp_sensor_c: 21.5 + f64::from(k / 600) * 0.01,
            supply_v: 12.1,
            gps: 65,
        };
        out.push_str(&line.format());
        out.push('\n');
    }
    let path = dir.join("lemi20261211.txt");
    std::fs::write(&path, out).expect("write");
    path
}

const READ_LEMI: &str = r#"
import json, sys, math
from magpy.lib.format_lemi import readLEMIBIN1, readLEMIHF
from magpy.stream import read
kind, path = sys.argv[1], sys.argv[2]
st = {"card": readLEMIBIN1, "text": readLEMIHF, "any": read}[kind](path)
def column(key):
    return [None if isinstance(v, float) and math.isnan(v) else v for v in st._get_column(key).tolist()]
out = {"records": len(st), "format": st.header.get("DataFormat"),
       "times": [t.isoformat() for t in st._get_column("time")],
       "x": column("x"), "y": column("y"), "z": column("z"), "t1": column("t1"), "t2": column("t2"),
       "compensation": [st.header.get("DataCompensation" + a) for a in "XYZ"]}
if kind == "text":
    out["var2"] = column("var2")
    out["var3"] = column("var3")
print(json.dumps(out))
"#;

fn microseconds(iso: &str) -> i64 {
    let time = NaiveDateTime::parse_from_str(iso, "%Y-%m-%dT%H:%M:%S%.f").expect("an ISO time");
    time.and_utc().timestamp_micros()
}

#[test]
fn magpy_reads_the_card_as_we_do() {
    let Some(python) = magpy_python() else { return };
    let dir = tempfile::tempdir().expect("temp dir");
    let path = card(dir.path(), 10);
    let bytes = std::fs::read(&path).expect("read");
    // MagPy stamps the readings from the mark as recorded: no shift.
    let ours = TenHzRecording::read(&bytes, InputFormat::Card, 0.0).expect("reads");
    let theirs = run_json(&python, READ_LEMI, &[Path::new("card"), &path]);
    assert_eq!(theirs["records"], ours.readings.len());
    assert_eq!(ours.readings.len(), 6000);
    for (k, reading) in ours.readings.iter().enumerate() {
        // MagPy truncates (i/10 − s)·10⁶ to an integer: 1 µs short on some readings.
        let magpy_us = microseconds(theirs["times"][k].as_str().expect("a time"));
        let ours_us = reading.time.timestamp_micros();
        assert!(
            (0..=1).contains(&(ours_us - magpy_us)),
            "reading {k}: {ours_us} vs {magpy_us}"
        );
        for (axis, key) in ["x", "y", "z"].iter().enumerate() {
            assert_eq!(
                theirs[key][k].as_f64(),
                Some(reading.variation_nt[axis]),
                "{key} {k}"
            );
        }
        assert_eq!(
            theirs["t1"][k].as_f64(),
            Some(reading.temperature_c[0]),
            "t1 {k}"
        );
        assert_eq!(
            theirs["t2"][k].as_f64(),
            Some(reading.temperature_c[1]),
            "t2 {k}"
        );
    }
    // MagPy keeps the bias (µT) in its header.
    let bias = ours.readings[0].bias_nt.map(|nt| nt / 1000.0);
    assert_eq!(theirs["compensation"], serde_json::json!(bias));
}

#[test]
fn magpy_reads_the_text_file_as_we_do() {
    let Some(python) = magpy_python() else { return };
    let dir = tempfile::tempdir().expect("temp dir");
    let path = text(dir.path(), 120);
    let bytes = std::fs::read(&path).expect("read");
    let ours = TenHzRecording::read_any(&bytes, None).expect("reads");
    assert_eq!(ours.format, InputFormat::Text);
    let theirs = run_json(&python, READ_LEMI, &[Path::new("text"), &path]);
    assert_eq!(theirs["records"], 1200);
    assert_eq!(ours.readings.len(), 1200);
    for (k, reading) in ours.readings.iter().enumerate() {
        let magpy_us = microseconds(theirs["times"][k].as_str().expect("a time"));
        assert_eq!(reading.time.timestamp_micros(), magpy_us, "reading {k}");
        for (axis, key) in ["x", "y", "z"].iter().enumerate() {
            assert_eq!(
                theirs[key][k].as_f64(),
                Some(reading.variation_nt[axis]),
                "{key} {k}"
            );
        }
        // Column 10 (TE by the vendor, MagPy's "t1"), column 11 (TF, MagPy's "t2").
        assert_eq!(
            theirs["t1"][k].as_f64(),
            Some(reading.temperature_c[1]),
            "TE {k}"
        );
        assert_eq!(
            theirs["t2"][k].as_f64(),
            Some(reading.temperature_c[0]),
            "TF {k}"
        );
        assert_eq!(
            theirs["var2"][k].as_f64(),
            Some(reading.supply_v),
            "Uin {k}"
        );
        assert_eq!(
            theirs["var3"][k].as_f64(),
            Some(f64::from(reading.gps)),
            "GPS {k}"
        );
    }
}

fn run(args: &[&str]) -> String {
    let output = taratura(args);
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stderr).to_string()
}

#[test]
fn card_and_text_convert_to_iaga_imagcdf_and_lemibin() {
    let python = magpy_python();
    let dir = tempfile::tempdir().expect("temp dir");
    for (input, from) in [
        (card(dir.path(), 10), "card"),
        (text(dir.path(), 600), "text"),
    ] {
        let bytes = std::fs::read(&input).expect("read");
        let ours = TenHzRecording::read_any(&bytes, None).expect("reads");
        let path = input.to_str().expect("UTF-8");
        let iaga_path = dir.path().join(format!("{from}.sec"));
        let cdf_path = dir.path().join(format!("{from}.cdf"));
        let bin_path = dir.path().join(format!("{from}_2026-12-11.bin"));
        let out = |p: &Path| p.to_str().expect("UTF-8").to_string();
        for (to, target) in [("iaga2002", &iaga_path), ("imagcdf", &cdf_path)] {
            let stderr = run(&[
                "convert",
                path,
                "--from",
                from,
                "--to",
                to,
                "--cadence",
                "1s",
                "--station",
                "AQU",
                "--out",
                &out(target),
            ]);
            assert!(stderr.is_empty(), "{stderr}");
        }
        run(&["convert", path, "--to", "lemibin", "--out", &out(&bin_path)]);

        // IAGA-2002: the full field filtered to seconds, where the readings cover the window.
        let iaga = parse_iaga(&std::fs::read(&iaga_path).expect("read")).expect("IAGA-2002");
        assert_eq!(iaga.records.len(), 86_400);
        let present: Vec<usize> = (0..86_400)
            .filter(|&k| iaga.records[k].values[0].value().is_some())
            .collect();
        assert!(
            present.len() > 590 && present.len() < 600,
            "{from}: {}",
            present.len()
        );
        let k = 3600 + 300;
        let x = iaga.records[k].values[0].value().expect("a value");
        let reading = ours
            .readings
            .iter()
            .find(|r| {
                r.time.timestamp() == 1_796_950_800 + 300 && r.time.timestamp_subsec_millis() == 0
            })
            .expect("the reading at 01:05:00");
        // A 2 nT wave of 10 min through the 1 s filter: within 0.01 nT of the reading there.
        assert!(
            (x - reading.field_nt()[0]).abs() < 0.02,
            "{from}: {x} vs {:?}",
            reading.field_nt()
        );
        // ImagCDF: the same values.
        let cdf = CdfFile::parse(&std::fs::read(&cdf_path).expect("read")).expect("ImagCDF");
        let Values::Double(cx) = &cdf.variable("GeomagneticFieldX").expect("X").values else {
            panic!("doubles")
        };
        for &k in &present {
            let v = iaga.records[k].values[0].value().expect("a value");
            assert_eq!((cx[k] * 100.0).round() / 100.0, v, "{from} {k}");
        }
        // LemiBin: the readings again, frame by frame.
        let back = TenHzRecording::read_any(&std::fs::read(&bin_path).expect("read"), None)
            .expect("LemiBin");
        assert_eq!(back.format, InputFormat::LemiBin);
        // A text file's readings are taken at their times: the frames (marks 0.3 s after
        // their first reading) of 01:00:00 and 01:10:00 would be part-empty and are left out.
        let (skip, lost) = if from == "text" { (7, 10) } else { (0, 0) };
        assert_eq!(back.readings.len(), ours.readings.len() - lost);
        for (a, b) in ours.readings[skip..].iter().zip(&back.readings) {
            assert_eq!(a.time, b.time, "{from}");
            assert!((a.field_nt()[0] - b.field_nt()[0]).abs() < 0.002, "{from}");
        }
        // … and MagPy reads that LemiBin file with the readings at their GPS marks.
        if let Some(python) = &python {
            let theirs = run_json(python, READ_LEMI, &[Path::new("any"), &bin_path]);
            assert_eq!(
                theirs["records"],
                back.readings.len(),
                "{from}: {}",
                theirs["format"]
            );
            for k in [0usize, 1234, back.readings.len() - 1] {
                let shifted = back.readings[k].time + TimeDelta::milliseconds(300);
                assert_eq!(
                    microseconds(theirs["times"][k].as_str().expect("time")),
                    shifted.timestamp_micros(),
                    "{from} {k}"
                );
                assert_eq!(
                    theirs["x"][k].as_f64(),
                    Some(back.readings[k].variation_nt[0]),
                    "{from} {k}"
                );
            }
        }
    }
}

#[test]
fn a_damaged_card_converts_its_readable_blocks_and_names_the_others() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = card(dir.path(), 5);
    let mut bytes = std::fs::read(&path).expect("read");
    // Block 40 (01:02:00–01:02:02) loses its tag; the file ends 100 bytes into a block.
    bytes[40 * 512..40 * 512 + 4].copy_from_slice(b"XXXX");
    bytes.extend_from_slice(&block(300).encode()[..100]);
    let damaged = dir.path().join("damaged.B01");
    std::fs::write(&damaged, &bytes).expect("write");
    let out = dir.path().join("damaged.sec");
    let stderr = run(&[
        "convert",
        damaged.to_str().expect("UTF-8"),
        "--to",
        "iaga2002",
        "--cadence",
        "1s",
        "--out",
        out.to_str().expect("UTF-8"),
    ]);
    let name = damaged.display().to_string();
    assert_eq!(
        stderr.lines().collect::<Vec<_>>(),
        [
            format!(
                "taratura: warning: {name}: block 40 (byte 20480) starts with [58, 58, 58, 58], not the tag \"L025\"; left out"
            ),
            format!(
                "taratura: warning: {name}: block 100 (byte 51200) is truncated: 100 of 512 bytes; left out"
            ),
        ]
    );
    let iaga = parse_iaga(&std::fs::read(&out).expect("read")).expect("IAGA-2002");
    let value = |s: usize| iaga.records[3600 + s].values[0].value();
    // The readings of 01:01:59.7–01:02:02.6 are missing: 01:02:00 … 01:02:03 have no value,
    // their neighbours have.
    assert!(value(118).is_some() && value(125).is_some());
    for s in 120..=122 {
        assert_eq!(value(s), None, "01:02:{:02}", s - 120);
    }

    // Nothing readable: an error naming the first block.
    let hopeless = dir.path().join("hopeless.B01");
    let mut first = block(0).encode();
    first[5] = 0xFF;
    std::fs::write(&hopeless, first).expect("write");
    let output = taratura(&[
        "convert",
        hopeless.to_str().expect("UTF-8"),
        "--from",
        "card",
        "--to",
        "iaga2002",
        "--cadence",
        "1s",
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("no readable compact-flash card file: block 0 (byte 0) byte 5 (year of the time mark) is 0xFF, not a BCD number"),
        "{stderr}"
    );
}

#[test]
fn bad_text_lines_are_named_and_the_rest_converted() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = text(dir.path(), 60);
    let mut content = std::fs::read_to_string(&path).expect("read");
    content = content.replacen("2026 12 11 01 00 30.0", "2026 12 11 01 00 3O.0", 1);
    content.push_str("garbage at the end\n");
    std::fs::write(&path, &content).expect("write");
    let output = taratura(&["convert", path.to_str().expect("UTF-8"), "--to", "lemibin"]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 5, "{stderr}");
    assert!(
        lines[0].ends_with("line 301: second \"3O.0\" is not a number; left out"),
        "{stderr}"
    );
    assert!(lines[1].ends_with("line 601: has 4 fields, not the 13 of `YYYY MM DD hh mm ss.s BX BY BZ TE TF Uin GPS`; left out"), "{stderr}");
    // The frame of 01:00:30 (readings 01:00:29.7–01:00:30.6) lacks one and is not written, nor
    // the first (01:00:00, whose readings would start at 00:59:59.7) nor the last (01:01:00).
    for (line, (mark, count)) in
        lines[2..]
            .iter()
            .zip([("01:00:00", 7), ("01:00:30", 9), ("01:01:00", 3)])
    {
        assert!(
            line.contains(&format!(
                "the second of the GPS mark 2026-12-11 {mark} has {count} readings"
            )),
            "{stderr}"
        );
    }
    let back = TenHzRecording::read_any(&output.stdout, None).expect("LemiBin on stdout");
    assert_eq!(back.readings.len(), 600 - 1 - 7 - 9 - 3, "{stderr}");
}
