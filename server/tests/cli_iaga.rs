//! Black-box tests of `taratura iaga stats` (the real binary).

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::{Value, json};

fn taratura(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(args)
        .output()
        .expect("run the taratura binary")
}

/// The real-file folder, or `None` (with a note) outside CI; under `CI=true` a missing
/// folder fails the test.
fn testdata() -> Option<PathBuf> {
    let dir = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/testdata/iaga2002"
    ));
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("test data folder {} is missing (CI=true)", dir.display());
    }
    eprintln!(
        "note: {} is missing; real-file CLI test not run",
        dir.display()
    );
    None
}

#[test]
fn stats_of_a_real_boulder_day() {
    let Some(dir) = testdata() else { return };
    let path = dir.join("bou20141104vmin.min");
    let output = taratura(&["iaga", "stats", path.to_str().expect("UTF-8 path")]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stats: Value = serde_json::from_slice(&output.stdout).expect("JSON on stdout");
    assert_eq!(stats["station"], "BOU");
    assert_eq!(stats["records"], 1440);
    assert_eq!(stats["channels"], json!(["H", "D", "Z", "F"]));
    assert_eq!(stats["start"], "2014-11-04T00:00:00Z");
    assert_eq!(stats["end"], "2014-11-04T23:59:00Z");
    assert_eq!(stats["cadence_s"], 60.0);

    // Oracle: the file's data lines split by whitespace, parsed by the standard library.
    let text = std::fs::read_to_string(&path).expect("readable");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|line| line.starts_with("2014-"))
        .map(|line| {
            line.split_whitespace()
                .skip(3)
                .map(|v| v.parse().expect("number"))
                .collect()
        })
        .collect();
    for (column, element) in ["H", "D", "Z", "F"].into_iter().enumerate() {
        let values: Vec<f64> = rows.iter().map(|row| row[column]).collect();
        let channel = &stats["per_channel"][element];
        assert_eq!(channel["missing"], 0, "{element}");
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let got = channel["mean"].as_f64().expect("mean");
        assert!(
            (got - mean).abs() <= mean.abs() * 1e-12,
            "{element}: {got} vs {mean}"
        );
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(channel["min"].as_f64(), Some(min), "{element}");
        assert_eq!(channel["max"].as_f64(), Some(max), "{element}");
    }
}

const SMALL: &str = " IAGA CODE              ABC                                          |\r
DATE       TIME         DOY     ABCX      ABCY      ABCZ      ABCG   |\r
2021-06-30 23:59:58.000 181         1.25  99999.00     -3.00  88888.00\r
2021-06-30 23:59:59.000 181         2.75  99999.00     -5.00  88888.00\r
2021-07-01 00:00:00.000 182     99999.00  99999.00     -4.00      0.50\r
";

#[test]
fn stats_count_missing_values_per_channel() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("abc.sec");
    std::fs::write(&path, SMALL).expect("write");
    let output = taratura(&["iaga", "stats", path.to_str().expect("UTF-8 path")]);
    assert!(output.status.success());
    let stats: Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(
        stats,
        json!({
            "station": "ABC",
            "records": 3,
            "channels": ["X", "Y", "Z", "G"],
            "start": "2021-06-30T23:59:58Z",
            "end": "2021-07-01T00:00:00Z",
            "cadence_s": 1.0,
            "per_channel": {
                "X": {"missing": 1, "mean": 2.0, "min": 1.25, "max": 2.75},
                "Y": {"missing": 3, "mean": null, "min": null, "max": null},
                "Z": {"missing": 0, "mean": -4.0, "min": -5.0, "max": -3.0},
                "G": {"missing": 2, "mean": 0.5, "min": 0.5, "max": 0.5},
            }
        })
    );
}

#[test]
fn a_broken_file_fails_with_its_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("broken.min");
    std::fs::write(&path, SMALL.replace("23:59:59.000 181", "23:59:59.000 180")).expect("write");
    let output = taratura(&["iaga", "stats", path.to_str().expect("UTF-8 path")]);
    assert!(!output.status.success());
    assert!(output.stdout.is_empty());
    let message = String::from_utf8_lossy(&output.stderr);
    assert_eq!(message.lines().count(), 1, "{message}");
    assert!(
        message.contains("line 4: day of year 180 does not match the date (day 181)"),
        "{message}"
    );
}

#[test]
fn a_file_without_column_header_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("headless.min");
    let text: String = SMALL
        .lines()
        .filter(|l| !l.starts_with("DATE"))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&path, text).expect("write");
    let output = taratura(&["iaga", "stats", path.to_str().expect("UTF-8 path")]);
    assert!(!output.status.success());
    let message = String::from_utf8_lossy(&output.stderr);
    assert!(
        message.contains("line 2: missing column-header line"),
        "{message}"
    );
}
