//! Reference readings from an uploaded IAGA-2002 file: the total field of its F column.

use chrono::{DateTime, Utc};
use taratura_shared::api::{ReferenceReading, ReferenceSource};
use taratura_shared::iaga::{IagaError, IagaReader};
use taratura_shared::reference::{F_MAX_NT, F_MIN_NT};
use thiserror::Error;

/// Why an IAGA-2002 file gives no reference readings.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IagaReferenceError {
    #[error("malformed IAGA-2002 file: {0}")]
    Malformed(#[from] IagaError),
    #[error("no F column: the file has columns {}", .0.join(", "))]
    NoFColumn([String; 4]),
    #[error(
        "the F column holds no value: all {records} records are missing (99999) or not recorded (88888)"
    )]
    NoFValues { records: usize },
    #[error(
        "record at {time}: F = {value} nT is outside the plausible range {min}-{max} nT",
        min = F_MIN_NT,
        max = F_MAX_NT
    )]
    Implausible { time: DateTime<Utc>, value: f64 },
}

/// The readings of a file.
#[derive(Debug, Clone, PartialEq)]
pub struct IagaReference {
    /// One per record with an F value, in file order, source [`ReferenceSource::Iaga`].
    pub readings: Vec<ReferenceReading>,
    /// Records whose F is missing (99999) or not recorded (88888).
    pub skipped: usize,
    /// The file's IAGA station code, if it has one.
    pub station: Option<String>,
}

/// Reads an IAGA-2002 text (UT times) and takes the column whose element code is `F`.
pub fn readings_from_iaga(text: &[u8]) -> Result<IagaReference, IagaReferenceError> {
    let reader = IagaReader::new(text)?;
    let header = reader.header().clone();
    let column = header
        .elements
        .iter()
        .position(|element| element == "F")
        .ok_or_else(|| IagaReferenceError::NoFColumn(header.elements.clone()))?;
    let mut readings = Vec::new();
    let mut skipped = 0;
    for record in reader {
        let record = record?;
        let Some(f_nt) = record.values[column].value() else {
            skipped += 1;
            continue;
        };
        let time = record.time.and_utc();
        if !(F_MIN_NT..=F_MAX_NT).contains(&f_nt) {
            return Err(IagaReferenceError::Implausible { time, value: f_nt });
        }
        readings.push(ReferenceReading {
            time,
            f_nt,
            quality: None,
            source: ReferenceSource::Iaga,
        });
    }
    if readings.is_empty() {
        return Err(IagaReferenceError::NoFValues { records: skipped });
    }
    Ok(IagaReference {
        readings,
        skipped,
        station: header.station().map(str::to_owned),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = " Format                 IAGA-2002                                    |
 IAGA CODE              BOU                                          |
";

    fn file(columns: &str, records: &[&str]) -> String {
        let mut text = format!("{HEADER}DATE       TIME         DOY     {columns}   |\n");
        for record in records {
            text.push_str(record);
            text.push('\n');
        }
        text
    }

    const BOU_COLUMNS: &str = "BOUH      BOUD      BOUZ      BOUF";

    #[test]
    fn takes_the_f_column_and_skips_markers() {
        let text = file(
            BOU_COLUMNS,
            &[
                "2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30  52397.33",
                "2014-11-01 00:01:00.000 305     20873.82    -10.00  47477.23  99999.00",
                "2014-11-01 00:02:00.000 305     20873.94    -10.01  47477.21  88888.00",
                "2014-11-01 00:03:00.000 305     20874.00    -10.02  47477.18  52397.34",
            ],
        );
        let got = readings_from_iaga(text.as_bytes()).expect("readings");
        assert_eq!(got.skipped, 2);
        assert_eq!(got.station.as_deref(), Some("BOU"));
        let summary: Vec<(String, f64)> = got
            .readings
            .iter()
            .map(|r| (r.time.to_rfc3339(), r.f_nt))
            .collect();
        assert_eq!(
            summary,
            [
                ("2014-11-01T00:00:00+00:00".to_string(), 52_397.33),
                ("2014-11-01T00:03:00+00:00".to_string(), 52_397.34)
            ]
        );
        assert!(
            got.readings
                .iter()
                .all(|r| r.source == ReferenceSource::Iaga && r.quality.is_none())
        );
    }

    #[test]
    fn the_f_column_may_be_anywhere() {
        let text = file(
            "BOUF      BOUX      BOUY      BOUZ",
            &["2014-11-01 00:00:00.000 305     52397.33  20873.75     -9.99  47477.30"],
        );
        let got = readings_from_iaga(text.as_bytes()).expect("readings");
        assert_eq!(got.readings[0].f_nt, 52_397.33);
    }

    #[test]
    fn no_f_column_names_the_columns_found() {
        let text = file(
            "BOUX      BOUY      BOUZ      BOUG",
            &["2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30      1.20"],
        );
        let err = readings_from_iaga(text.as_bytes()).expect_err("no F");
        assert_eq!(
            err.to_string(),
            "no F column: the file has columns X, Y, Z, G"
        );
    }

    #[test]
    fn all_missing_and_implausible_values_are_errors() {
        let text = file(
            BOU_COLUMNS,
            &["2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30  99999.00"],
        );
        assert_eq!(
            readings_from_iaga(text.as_bytes()),
            Err(IagaReferenceError::NoFValues { records: 1 })
        );
        let text = file(
            BOU_COLUMNS,
            &["2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30   5239.73"],
        );
        let err = readings_from_iaga(text.as_bytes()).expect_err("implausible");
        assert_eq!(
            err.to_string(),
            "record at 2014-11-01 00:00:00 UTC: F = 5239.73 nT is outside the plausible range \
             15000-120000 nT"
        );
    }

    #[test]
    fn malformed_files_name_the_line() {
        let text = file(
            BOU_COLUMNS,
            &["2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30  52x97.33"],
        );
        let err = readings_from_iaga(text.as_bytes()).expect_err("bad number");
        assert!(
            err.to_string()
                .starts_with("malformed IAGA-2002 file: line 4: bad number \"52x97.33\""),
            "{err}"
        );
        let err = readings_from_iaga(b"hello\n").expect_err("not IAGA");
        assert!(matches!(err, IagaReferenceError::Malformed(_)), "{err}");
    }

    #[test]
    fn a_real_usgs_file() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/fixtures/usgs/bou20141101vmin.min"
        );
        let text = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let got = readings_from_iaga(&text).expect("readings");
        assert_eq!(got.readings.len() + got.skipped, 1440);
        let first = &got.readings[0];
        assert_eq!(first.time.to_rfc3339(), "2014-11-01T00:00:00+00:00");
        assert_eq!(first.f_nt, 52_397.33);
    }
}
