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

/// The real files, kept in the repository (`tests/fixtures/usgs/README.md`).
fn testdata() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/usgs"
    ))
}

#[test]
fn stats_of_a_real_boulder_day() {
    let dir = testdata();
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

/// Writes a candidate derived from a real day: `H·ratio + offset`, D as is, Z − 3.5 nT, and
/// the first `gaps` H values missing.
fn derived_candidate(reference: &std::path::Path, out: &std::path::Path, ratio: f64, gaps: usize) {
    use taratura_shared::iaga::{IagaValue, parse_iaga, write_iaga};
    let bytes = std::fs::read(reference).expect("readable");
    let mut file = parse_iaga(&bytes).expect("a real file parses");
    for (i, record) in file.records.iter_mut().enumerate() {
        let [h, d, z, f] = record.values;
        let h = match h.value() {
            Some(h) if i >= gaps => IagaValue::from_number(h * ratio + 10.0),
            _ => IagaValue::from_number(99_999.0),
        };
        let z = z.value().map_or(z, |z| IagaValue::from_number(z - 3.5));
        record.values = [h, d, z, f];
    }
    let text = write_iaga(&file.header, &file.records).expect("the strict writer");
    std::fs::write(out, text).expect("write candidate");
}

#[test]
fn compare_recovers_a_known_scale_error_on_a_real_day() {
    let dir = testdata();
    let reference = dir.join("bou20141104vmin.min");
    let tmp = tempfile::tempdir().expect("temp dir");
    let candidate = tmp.path().join("candidate.min");
    derived_candidate(&reference, &candidate, 1.0005, 40);
    // The plain line, no drift fitted: the oracle below is the textbook slope.
    let output = taratura(&[
        "iaga",
        "compare",
        reference.to_str().expect("UTF-8 path"),
        candidate.to_str().expect("UTF-8 path"),
        "--no-drift",
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: Value = serde_json::from_slice(&output.stdout).expect("JSON on stdout");
    assert_eq!(report["reference_station"], "BOU");
    assert_eq!(report["start"], "2014-11-04T00:00:00Z");
    assert_eq!(report["end"], "2014-11-04T23:59:00Z");
    let elements = report["elements"].as_array().expect("elements");
    let codes: Vec<&str> = elements
        .iter()
        .map(|e| e["reference_element"].as_str().expect("code"))
        .collect();
    assert_eq!(codes, ["H", "D", "Z", "F"]);
    let number = |e: &Value, key: &str| e[key].as_f64().unwrap_or_else(|| panic!("{key} in {e}"));

    let h = &elements[0];
    assert_eq!(h["pairs"], 1440 - 40);
    // Oracle: the least-squares slope over the two files' H columns as written, split by
    // whitespace and parsed by the standard library.
    let column = |path: &std::path::Path| -> Vec<f64> {
        std::fs::read_to_string(path)
            .expect("readable")
            .lines()
            .filter(|line| line.starts_with("2014-"))
            .map(|line| {
                line.split_whitespace()
                    .nth(3)
                    .expect("H")
                    .parse()
                    .expect("number")
            })
            .collect()
    };
    let (x, y): (Vec<f64>, Vec<f64>) = column(&reference)
        .into_iter()
        .zip(column(&candidate))
        .filter(|&(x, y)| x < 88_888.0 && y < 88_888.0)
        .unzip();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let slope = sxy / sxx;
    assert!((number(h, "scale_ratio") - slope).abs() < 1e-12, "{h}");
    // The scatter-only standard error of the old formula, √(Σ residual² / (n − 2) / Sxx).
    let ssr: f64 = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (b - my - slope * (a - mx)).powi(2))
        .sum();
    let std_error = (ssr / (n - 2.0) / sxx).sqrt();
    assert!(
        (number(h, "scale_ratio_std_error_scatter") - std_error).abs() < 1e-6 * std_error,
        "{h} vs {std_error}"
    );
    // H spans only 62 nT that day and the candidate was rounded to 0.01 nT: rounding a pure
    // scaling errs in step with the level, so the recovered 500 ppm is off by tens of ppm.
    // The honest standard error sees the residuals follow the level and says so: the known
    // ratio lies within two of it, where the scatter-only one put it 14 away.
    assert!((number(h, "scale_error_ppm") - 500.0).abs() < 100.0, "{h}");
    let honest = number(h, "scale_ratio_std_error");
    assert!(honest > 2.0 * std_error, "{h}");
    assert!(
        (number(h, "scale_ratio") - 1.0005).abs() < 2.0 * honest,
        "{h}"
    );
    assert!(
        (number(h, "scale_ratio_std_error_ppm") - honest * 1e6).abs() < 1e-9,
        "{h}"
    );
    assert_eq!(h["reference_resolution"], 0.01);
    assert_eq!(h["candidate_resolution"], 0.01);
    assert_eq!(h["resolvable"], true, "{h}");
    // The mean difference is the offset plus 500 ppm of the ~20 900 nT level.
    assert!(
        (number(h, "mean_difference") - (10.0 + 0.0005 * 20_873.0)).abs() < 0.1,
        "{h}"
    );

    let d = &elements[1];
    assert_eq!(number(d, "mean_difference"), 0.0);
    assert_eq!(number(d, "std_difference"), 0.0);
    assert!((number(d, "scale_ratio") - 1.0).abs() < 1e-12);
    let z = &elements[2];
    assert!((number(z, "mean_difference") + 3.5).abs() < 1e-6, "{z}");
    assert!(number(z, "std_difference") < 0.01, "{z}");

    // By default a drift line is fitted beside the scale: the ratio moves by less than its
    // (wider) error, and the known one is still within two of it.
    let drifting = compare(&reference, &candidate, &["--pair", "H"]);
    let with_drift = &drifting["elements"][0];
    let error = number(with_drift, "scale_ratio_std_error");
    assert!(error >= honest, "{with_drift}");
    assert!(
        (number(with_drift, "scale_ratio") - 1.0005).abs() < 2.0 * error,
        "{with_drift}"
    );
    assert!(with_drift["drift_per_day"].is_number(), "{with_drift}");
}

#[test]
fn compare_names_what_is_wrong() {
    let dir = testdata();
    let day4 = dir.join("bou20141104vmin.min");
    let day5 = dir.join("bou20141105vmin.min");
    let run = |args: &[&str]| {
        let output = taratura(args);
        assert!(!output.status.success(), "{args:?} succeeded");
        assert!(output.stdout.is_empty());
        let message = String::from_utf8_lossy(&output.stderr).trim().to_string();
        assert_eq!(message.lines().count(), 1, "{message}");
        message
    };
    let (p4, p5) = (
        day4.to_str().expect("UTF-8 path"),
        day5.to_str().expect("UTF-8 path"),
    );
    // Two different days share no minute.
    let message = run(&["iaga", "compare", p4, p5]);
    assert!(
        message.contains(
            "the two files do not overlap in time: the reference covers 2014-11-04 00:00:00 – \
             2014-11-04 23:59:00 UT, the candidate 2014-11-05 00:00:00 – 2014-11-05 23:59:00 UT"
        ),
        "{message}"
    );
    let message = run(&["iaga", "compare", p4, p4, "--pair", "H=X"]);
    assert!(
        message.contains("the candidate file has no element X (its elements are H,D,Z,F)"),
        "{message}"
    );
    // A malformed pair is a usage error: clap's message, with its hint, and exit status 2.
    let output = taratura(&["iaga", "compare", p4, p4, "--pair", "=X"]);
    assert_eq!(output.status.code(), Some(2));
    let message = String::from_utf8_lossy(&output.stderr);
    assert!(message.contains("'=X' is not an element pair"), "{message}");

    let tmp = tempfile::tempdir().expect("temp dir");
    let broken = tmp.path().join("broken.min");
    std::fs::write(
        &broken,
        SMALL.replace("23:59:59.000 181", "23:59:59.000 180"),
    )
    .expect("write");
    let message = run(&["iaga", "compare", p4, broken.to_str().expect("UTF-8 path")]);
    assert!(message.contains("broken.min"), "{message}");
    assert!(message.contains("line 4: day of year 180"), "{message}");
}

/// The repository's own real files (USGS Boulder, public domain; see tests/fixtures/usgs/README.md).
fn repo_testdata(name: &str) -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/usgs"
    ))
    .join(name)
}

/// Writes `reference` with H replaced by `H·ratio + offset`, through the strict writer (two
/// decimals, as a user's file would be); the other columns as they are.
fn scaled_copy(reference: &std::path::Path, out: &std::path::Path, ratio: f64, offset: f64) {
    use taratura_shared::iaga::{IagaValue, parse_iaga, write_iaga};
    let bytes = std::fs::read(reference).expect("readable");
    let mut file = parse_iaga(&bytes).expect("a real file parses");
    for record in &mut file.records {
        if let Some(h) = record.values[0].value() {
            record.values[0] = IagaValue::from_number(h * ratio + offset);
        }
    }
    let text = write_iaga(&file.header, &file.records).expect("the strict writer");
    std::fs::write(out, text).expect("write the copy");
}

fn compare(reference: &std::path::Path, candidate: &std::path::Path, extra: &[&str]) -> Value {
    let mut args = vec![
        "iaga",
        "compare",
        reference.to_str().expect("UTF-8 path"),
        candidate.to_str().expect("UTF-8 path"),
    ];
    args.extend_from_slice(extra);
    let output = taratura(&args);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("JSON on stdout")
}

/// The keys of an element that existed before the honest standard error: a contract.
const CONTRACT_KEYS: [&str; 11] = [
    "reference_element",
    "candidate_element",
    "pairs",
    "mean_difference",
    "std_difference",
    "scale_ratio",
    "scale_ratio_std_error",
    "offset",
    "fit_rms",
    "correlation",
    "scale_error_ppm",
];

#[test]
fn a_scaled_copy_of_a_quiet_quarter_hour_is_not_resolvable() {
    // 15 quiet minutes of 1-second data: H spans 0.64 nT. A copy with H 500 ppm high and
    // 3 nT up, written at 0.01 nT, differs by 13.41 nT at every second: the rounding hides
    // the scale error, and the comparison must say so rather than claim a ratio of 1 to 1e-11.
    let reference = repo_testdata("BOU20200101vsec.sec");
    let tmp = tempfile::tempdir().expect("temp dir");
    let candidate = tmp.path().join("scaled.sec");
    scaled_copy(&reference, &candidate, 1.0005, 3.0);
    // The floor's arithmetic below is the plain line's; the drift's line only widens it.
    let report = compare(&reference, &candidate, &["--no-drift"]);
    let with_drift = compare(&reference, &candidate, &[]);
    let h = &report["elements"][0];
    assert!(
        with_drift["elements"][0]["scale_ratio_std_error"].as_f64()
            >= h["scale_ratio_std_error"].as_f64(),
        "{with_drift}"
    );
    for key in CONTRACT_KEYS {
        assert!(h.get(key).is_some(), "{key} missing from {h}");
    }
    let number = |key: &str| h[key].as_f64().unwrap_or_else(|| panic!("{key} in {h}"));
    assert_eq!(h["reference_element"], "H");
    assert_eq!(h["pairs"], 901);
    assert!((number("reference_span") - 0.64).abs() < 1e-9, "{h}");
    assert!((number("mean_difference") - 13.41).abs() < 0.005, "{h}");
    // Before: 1.18e-11, from residuals that rounding made zero. Now at least the rounding
    // floor √((0.01² + 0.01²)/12) = 0.0041 nT per point over Sxx ≈ 21.5 nT² (≈ 900 ppm were
    // every point's rounding independent); and the 901 readings take only 64 values (0.64 nT
    // at 0.01), whose repeats share one rounding error — the copy's rounding is the same for
    // every equal reference value — so the floor counts each value once (docs/comparison.md).
    assert!(number("scale_ratio_std_error_scatter") < 1e-9, "{h}");
    let error = number("scale_ratio_std_error");
    assert!(error > 9e-4 && error < 5e-3, "{h}");
    assert!((number("rounding_noise") - (2e-4f64 / 12.0).sqrt()).abs() < 1e-6);
    let effective = number("effective_pairs");
    assert!(effective > 20.0 && effective < 200.0, "{h}");
    assert!((number("scale_ratio") - 1.0005).abs() < error, "{h}");
    assert_eq!(h["resolvable"], false);
    assert_eq!(h["tolerance"], 5e-4);
    let verdict = h["verdict"].as_str().expect("a verdict");
    assert!(
        verdict.starts_with("not resolvable from these data"),
        "{verdict}"
    );
    assert!(verdict.contains("spans only 0.640 nT"), "{verdict}");
    // A span of a few nT with the same noise and points would resolve 500 ppm.
    let needed = number("span_to_resolve");
    assert!(needed > 2.0 && needed < 8.0, "{h}");
    assert!(verdict.contains(&format!("{needed:.2} nT")), "{verdict}");
    // The mean difference is still well measured: its error is the floor over the groups.
    assert!(number("mean_difference_std_error") < 1e-3, "{h}");

    // A user who cares only about 1 % gets a resolved ratio from the same data.
    let lenient = compare(
        &reference,
        &candidate,
        &["--tolerance", "0.01", "--no-drift"],
    );
    let h = &lenient["elements"][0];
    assert_eq!(h["resolvable"], true, "{h}");
    assert!(
        h["verdict"]
            .as_str()
            .is_some_and(|v| v.starts_with("resolved: ")),
        "{h}"
    );
    // A coarser stated resolution widens the error in proportion.
    let coarse = compare(
        &reference,
        &candidate,
        &["--resolution", "0.1", "--no-drift"],
    );
    let coarse_error = coarse["elements"][0]["scale_ratio_std_error"]
        .as_f64()
        .expect("error");
    assert!(coarse_error > 9.0 * error, "{coarse_error} vs {error}");
}

#[test]
fn a_month_resolves_a_known_ratio_within_its_standard_error() {
    // January 2016 at Boulder, one-minute: H spans 134 nT.
    let reference = repo_testdata("BOU201601vmin.min");
    let tmp = tempfile::tempdir().expect("temp dir");
    let candidate = tmp.path().join("scaled.min");
    scaled_copy(&reference, &candidate, 1.0005, 3.0);
    let report = compare(&reference, &candidate, &["--pair", "H"]);
    let h = &report["elements"][0];
    let number = |key: &str| h[key].as_f64().unwrap_or_else(|| panic!("{key} in {h}"));
    assert!(number("reference_span") > 100.0, "{h}");
    assert_eq!(h["resolvable"], true, "{h}");
    assert!(
        h["verdict"]
            .as_str()
            .is_some_and(|v| v.starts_with("resolved: the scale ratio is 1 + ")),
        "{h}"
    );
    let error = number("scale_ratio_std_error");
    assert!(error < 1e-4, "{h}");
    assert!((number("scale_ratio") - 1.0005).abs() <= 2.0 * error, "{h}");
    assert!(number("span_to_resolve") < number("reference_span"), "{h}");
}

#[test]
fn a_bad_tolerance_or_resolution_is_a_usage_error() {
    let reference = repo_testdata("BOU20200101vsec.sec");
    let path = reference.to_str().expect("UTF-8 path");
    for (option, value, message) in [
        ("--tolerance", "0", "'0' is not a tolerance"),
        ("--tolerance", "x", "'x' is not a tolerance"),
        ("--resolution", "-0.01", "'-0.01' is not a resolution"),
    ] {
        let output = taratura(&["iaga", "compare", path, path, option, value]);
        assert_eq!(output.status.code(), Some(2), "{option} {value}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(message), "{stderr}");
    }
}

/// Writes `reference` through `edit` (header and records) and the strict writer.
fn edited_copy(
    reference: &std::path::Path,
    out: &std::path::Path,
    edit: impl FnOnce(&mut taratura_shared::iaga::IagaFile),
) {
    use taratura_shared::iaga::{parse_iaga, write_iaga};
    let mut file = parse_iaga(&std::fs::read(reference).expect("readable")).expect("parses");
    edit(&mut file);
    let text = write_iaga(&file.header, &file.records).expect("the strict writer");
    std::fs::write(out, text).expect("write the copy");
}

#[test]
fn mismatched_files_are_named_and_a_second_file_meets_minutes_filtered() {
    use taratura_shared::iaga::IagaValue;
    let month = repo_testdata("BOU201601vmin.min");
    let tmp = tempfile::tempdir().expect("temp dir");
    let refused = |reference: &std::path::Path, candidate: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "iaga",
            "compare",
            reference.to_str().expect("UTF-8 path"),
            candidate.to_str().expect("UTF-8 path"),
        ];
        args.extend_from_slice(extra);
        let output = taratura(&args);
        assert!(!output.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&output.stderr).trim().to_string()
    };

    // Another station's file: refused as the likely wrong file, compared when asked.
    let elsewhere = tmp.path().join("frn.min");
    edited_copy(&month, &elsewhere, |file| {
        for record in &mut file.header.records {
            if record.label == "IAGA CODE" {
                record.value = "FRN".into();
            }
        }
    });
    let message = refused(&month, &elsewhere, &[]);
    assert!(
        message.contains("the reference is from station BOU but the candidate from FRN"),
        "{message}"
    );
    let report = compare(&month, &elsewhere, &["--any-station"]);
    assert_eq!(report["candidate_station"], "FRN", "{report}");

    // An element with no value at all: named when asked for, left out with its reason when
    // the pairs are found.
    let no_z = tmp.path().join("no_z.min");
    edited_copy(&month, &no_z, |file| {
        for record in &mut file.records {
            record.values[2] = IagaValue::from_number(99_999.0);
        }
    });
    let message = refused(&month, &no_z, &["--pair", "Z"]);
    assert!(message.contains("Z:"), "{message}");
    let report = compare(&month, &no_z, &[]);
    let skipped = report["skipped"].to_string();
    assert!(skipped.contains("\"Z\""), "{report}");

    // The 1-second quarter hour against minutes made from it: the seconds are filtered to
    // minutes first, and said to be.
    let seconds = repo_testdata("BOU20200101vsec.sec");
    let minutes = tmp.path().join("bou_min.min");
    edited_copy(&seconds, &minutes, |file| {
        *file = taratura_shared::comparison::seconds_to_minutes(file);
    });
    let report = compare(&minutes, &seconds, &[]);
    let note = report["cadence_note"].as_str().unwrap_or_default();
    assert!(
        note.starts_with("the candidate's 1-second values were filtered to 1 minute"),
        "{report}"
    );
    let h = &report["elements"][0];
    assert_eq!(h["candidate_element"], "H", "{h}");
    let pairs = h["pairs"].as_u64().unwrap_or(0);
    assert!((12..=15).contains(&pairs), "{h}");
    // The same filter on the same seconds: the minutes agree to their last decimal.
    assert!(
        h["mean_difference"].as_f64().unwrap_or(1.0).abs() < 0.006,
        "{h}"
    );
    let same = compare(&seconds, &seconds, &[]);
    assert!(same["cadence_note"].is_null(), "{same}");
}

#[test]
fn a_candidate_three_seconds_late_reports_its_clock_offset() {
    // Three hours of Conrad Observatory seconds (tests/fixtures/magpy). The candidate writes
    // at every second the field of three seconds before, 200 ppm high: its file shows every
    // event 3 s later than the reference's.
    use taratura_shared::iaga::{IagaValue, parse_iaga, write_iaga};
    let reference = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/magpy/wic20180829_0400-0659vsec.sec"
    ));
    let mut file = parse_iaga(&std::fs::read(&reference).expect("readable")).expect("parses");
    let original = file.records.clone();
    // The candidate's own noise, 0.01 nT (an instrument never reads the same rounded numbers
    // as another: a noiseless scaled copy errs in step with the level, docs/comparison.md).
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut noise = move || {
        let mut sum = 0.0;
        for _ in 0..12 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            sum += (state >> 11) as f64 / (1u64 << 53) as f64;
        }
        0.01 * (sum - 6.0)
    };
    for (k, record) in file.records.iter_mut().enumerate() {
        for column in 0..3 {
            let late = k
                .checked_sub(3)
                .and_then(|j| original[j].values[column].value());
            record.values[column] = match late {
                Some(value) => IagaValue::from_number(value * 1.0002 + 1.5 + noise()),
                None => IagaValue::Missing,
            };
        }
    }
    let tmp = tempfile::tempdir().expect("temp dir");
    let candidate = tmp.path().join("late.sec");
    std::fs::write(
        &candidate,
        write_iaga(&file.header, &file.records).expect("writes"),
    )
    .expect("write the candidate");

    let report = compare(&reference, &candidate, &["--pair", "H"]);
    let h = &report["elements"][0];
    let number = |h: &Value, key: &str| h[key].as_f64().unwrap_or_else(|| panic!("{key} in {h}"));
    let shift = number(h, "time_shift_s");
    let error = number(h, "time_shift_std_error_s");
    assert!((shift - 3.0).abs() <= 3.0 * error, "{h}");
    assert!(error < 0.05, "{h}");
    assert_eq!(h["time_shift_resolvable"], true, "{h}");
    assert_eq!(h["time_aligned"], false, "{h}");
    let verdict = h["verdict"].as_str().expect("a verdict");
    assert!(verdict.contains("later than the reference"), "{verdict}");

    // Asked to, the comparison moves the candidate back before the fit: the residuals shrink
    // to the rounding, and the ratio is found within its (smaller) error.
    let aligned = compare(&reference, &candidate, &["--pair", "H", "--align-time"]);
    let a = &aligned["elements"][0];
    assert_eq!(a["time_aligned"], true, "{a}");
    assert!(
        number(a, "fit_rms") < 0.5 * number(h, "fit_rms"),
        "{a}\n{h}"
    );
    let ratio_error = number(a, "scale_ratio_std_error");
    assert!(
        (number(a, "scale_ratio") - 1.0002).abs() <= 3.0 * ratio_error,
        "{a}"
    );
    assert!(ratio_error < number(h, "scale_ratio_std_error"), "{a}\n{h}");

    // Without the drift term the report says no drift was fitted.
    let plain = compare(&reference, &candidate, &["--pair", "H", "--no-drift"]);
    assert_eq!(
        plain["elements"][0]["drift_per_day"],
        Value::Null,
        "{plain}"
    );
    assert!(h["drift_per_day"].is_number(), "{h}");
}
