//! The reader, writer and statistics against the seven real USGS Boulder one-minute files.

use std::path::PathBuf;

use chrono::{Datelike, Duration, NaiveDate};
use taratura_shared::iaga::{IagaValue, iaga_stats, parse_iaga, write_iaga};

const FILES: [&str; 7] = [
    "bou20141101vmin.min",
    "bou20141102vmin.min",
    "bou20141103vmin.min",
    "bou20141104vmin.min",
    "bou20141105vmin.min",
    "bou20141106vmin.min",
    "bou20141107vmin.min",
];

/// The real files, kept in the repository (`tests/fixtures/usgs/README.md`).
fn testdata() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/usgs"
    ))
}

fn read_all() -> Vec<(&'static str, Vec<u8>)> {
    let dir = testdata();
    FILES
        .iter()
        .map(|name| {
            let bytes = std::fs::read(dir.join(name)).expect("readable test file");
            (*name, bytes)
        })
        .collect()
}

/// The data lines of a file, found independently of the reader: lines starting with a digit.
fn data_lines(bytes: &[u8]) -> Vec<&str> {
    std::str::from_utf8(bytes)
        .expect("ASCII file")
        .split("\r\n")
        .filter(|line| line.starts_with(|c: char| c.is_ascii_digit()))
        .collect()
}

#[test]
fn every_file_holds_one_record_per_minute_of_its_day() {
    let files = read_all();
    for (name, bytes) in &files {
        let file = parse_iaga(bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(file.records.len(), 1440, "{name}");
        assert_eq!(file.records.len(), data_lines(bytes).len(), "{name}");
        // bouYYYYMMDDvmin.min
        let date = NaiveDate::parse_from_str(&name[3..11], "%Y%m%d").expect("date in name");
        let midnight = date.and_hms_opt(0, 0, 0).expect("midnight");
        for (minute, record) in file.records.iter().enumerate() {
            assert_eq!(
                record.time,
                midnight + Duration::minutes(minute as i64),
                "{name}"
            );
            // 2014 is not a leap year: 1 November is day 304 + 1.
            assert_eq!(record.doy, 305 + date.day0() as u16, "{name}");
        }
        assert_eq!(file.header.station(), Some("BOU"));
        assert_eq!(file.header.elements, ["H", "D", "Z", "F"]);
        assert_eq!(file.header.get("Data Type"), Some("variation"));
        assert_eq!(file.header.get("Station Name"), Some("Boulder"));
        assert_eq!(file.header.records.len(), 12);
        assert_eq!(file.header.comments.len(), 12);
        assert_eq!(
            file.header.comments[0],
            "DECBAS               5527    (Baseline declination value in"
        );
    }
}

#[test]
fn spot_checked_values() {
    let files = read_all();
    // (file, minute of the day, H, D, Z, F) copied from the files' lines.
    let spots = [
        // 2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30  52397.33
        (0, 0, 20873.75, -9.99, 47477.30, 52397.33),
        // 2014-11-02 06:31:00.000 306     20880.24     -8.00  47472.96  52395.93
        (1, 6 * 60 + 31, 20880.24, -8.00, 47472.96, 52395.93),
        // 2014-11-02 15:24:00.000 306     20870.28     -0.80  47469.43  52388.63
        (1, 15 * 60 + 24, 20870.28, -0.80, 47469.43, 52388.63),
        // 2014-11-04 12:00:00.000 308     20877.65     -8.36  47457.00  52380.50
        (3, 12 * 60, 20877.65, -8.36, 47457.00, 52380.50),
        // 2014-11-07 23:59:00.000 311     20863.08     -9.83  47472.73  52389.47
        (6, 1439, 20863.08, -9.83, 47472.73, 52389.47),
    ];
    for (file_index, minute, h, d, z, f) in spots {
        let (name, bytes) = &files[file_index];
        let file = parse_iaga(bytes).expect("valid file");
        let record = file.records[minute];
        assert_eq!(
            record.values,
            [h, d, z, f].map(IagaValue::Value),
            "{name} minute {minute}"
        );
    }
}

#[test]
fn reading_then_writing_reproduces_each_file_byte_for_byte() {
    let files = read_all();
    for (name, bytes) in &files {
        let file = parse_iaga(bytes).expect("valid file");
        let written = write_iaga(&file.header, &file.records).expect("writable");
        // Data lines first, for a readable failure.
        assert_eq!(data_lines(written.as_bytes()), data_lines(bytes), "{name}");
        assert_eq!(written.as_bytes(), bytes.as_slice(), "{name}");
    }
}

#[test]
fn stats_agree_with_an_independent_computation() {
    let files = read_all();
    for (name, bytes) in &files {
        let stats = iaga_stats(bytes).expect("valid file");
        assert_eq!(stats.station.as_deref(), Some("BOU"));
        assert_eq!(stats.records, 1440);
        assert_eq!(stats.channels, ["H", "D", "Z", "F"]);
        assert_eq!(stats.cadence_s, Some(60.0));
        let date = &name[3..11];
        let start = stats
            .start
            .expect("records")
            .format("%Y%m%d %H:%M:%S")
            .to_string();
        let end = stats
            .end
            .expect("records")
            .format("%Y%m%d %H:%M:%S")
            .to_string();
        assert_eq!(start, format!("{date} 00:00:00"));
        assert_eq!(end, format!("{date} 23:59:00"));

        // Oracle: split the data lines on whitespace and parse with the standard library.
        let lines = data_lines(bytes);
        for (column, channel) in stats.per_channel.iter().enumerate() {
            let values: Vec<f64> = lines
                .iter()
                .map(|line| {
                    line.split_whitespace()
                        .nth(3 + column)
                        .expect("7 fields")
                        .parse::<f64>()
                        .expect("number")
                })
                .filter(|v| *v != 99999.0 && *v != 88888.0)
                .collect();
            assert_eq!(channel.missing, lines.len() - values.len(), "{name}");
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            let min = values.iter().copied().fold(f64::INFINITY, f64::min);
            let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let got_mean = channel.mean.expect("values present");
            assert!(
                (got_mean - mean).abs() <= mean.abs() * 1e-12,
                "{name} {}",
                channel.element
            );
            assert_eq!(channel.min, Some(min), "{name} {}", channel.element);
            assert_eq!(channel.max, Some(max), "{name} {}", channel.element);
        }
    }
}

#[test]
fn general_path_reads_the_same_records_as_the_fixed_layout_path() {
    let files = read_all();
    for (name, bytes) in &files {
        let fixed = parse_iaga(bytes).expect("valid file");
        // Same file with every data line's fields separated by one tab and LF line ends:
        // no line is in the fixed columns any more.
        let text = std::str::from_utf8(bytes).expect("ASCII");
        let loose: String = text
            .split("\r\n")
            .map(|line| {
                if line.starts_with(|c: char| c.is_ascii_digit()) {
                    line.split_whitespace().collect::<Vec<_>>().join("\t")
                } else {
                    line.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let general = parse_iaga(loose.as_bytes()).expect("valid loose file");
        assert_eq!(general.records, fixed.records, "{name}");
        assert_eq!(general.header, fixed.header, "{name}");
    }
}
