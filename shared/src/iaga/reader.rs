//! The streaming IAGA-2002 reader.
//!
//! The header is read eagerly (it is small); data records are then parsed one line at a time,
//! straight from the input bytes, with no allocation per record — so statistics over a long
//! file need no more memory than one record.
//!
//! Tolerated beyond the strict format: any number of header records (including none), comment
//! records anywhere before the column header, blank lines, LF or CRLF line ends, header text
//! that is not UTF-8 (read lossily), any amount of
//! whitespace between the fields of a data record, marker values in any decimal form
//! (`99999`, `99999.00`), times without milliseconds.

use chrono::{Datelike, NaiveDate, NaiveDateTime, NaiveTime};

use super::error::{IagaError, IagaErrorKind};
use super::number::{parse_decimal, parse_unsigned};
use super::record::{DataRecord, HeaderRecord, IagaHeader, IagaValue};

/// A whole file in memory: header and every data record.
#[derive(Debug, Clone, PartialEq)]
pub struct IagaFile {
    pub header: IagaHeader,
    pub records: Vec<DataRecord>,
}

/// Reads a whole IAGA-2002 text (bytes of a `.min`/`.sec` file, or `text.as_bytes()`).
pub fn parse_iaga(input: &[u8]) -> Result<IagaFile, IagaError> {
    let mut reader = IagaReader::new(input)?;
    // Data records are 70 characters and a line end.
    let mut records = Vec::with_capacity(reader.rest.len() / 71 + 1);
    for record in &mut reader {
        records.push(record?);
    }
    Ok(IagaFile {
        header: reader.header,
        records,
    })
}

/// Iterates over the data records of an IAGA-2002 text, after reading its header.
///
/// Each item is a record or the error of its line; after an error the iterator ends.
#[derive(Debug, Clone)]
pub struct IagaReader<'a> {
    rest: &'a [u8],
    /// Number of the last line taken from the input (1-based; 0 before the first).
    line: usize,
    header: IagaHeader,
    /// Consecutive records nearly always share their date: parse and validate it once.
    last_date: Option<([u8; 10], NaiveDate)>,
    finished: bool,
}

impl<'a> IagaReader<'a> {
    /// Reads the header records, comments and column-header line; the data records follow
    /// through the iterator.
    pub fn new(input: &'a [u8]) -> Result<IagaReader<'a>, IagaError> {
        let mut reader = IagaReader {
            rest: input,
            line: 0,
            header: IagaHeader::new(Vec::new(), Vec::new(), Default::default()),
            last_date: None,
            finished: false,
        };
        reader.read_header()?;
        Ok(reader)
    }

    /// The header: records, comments and element codes.
    pub fn header(&self) -> &IagaHeader {
        &self.header
    }

    /// Gives up the reader, keeping the header.
    pub fn into_header(self) -> IagaHeader {
        self.header
    }

    /// Number of the last line read (1-based).
    pub fn line(&self) -> usize {
        self.line
    }

    fn next_line(&mut self) -> Option<&'a [u8]> {
        if self.rest.is_empty() {
            return None;
        }
        let (line, rest) = match self.rest.iter().position(|&byte| byte == b'\n') {
            Some(end) => (&self.rest[..end], &self.rest[end + 1..]),
            None => (self.rest, &self.rest[self.rest.len()..]),
        };
        self.rest = rest;
        self.line += 1;
        Some(line.strip_suffix(b"\r").unwrap_or(line))
    }

    fn error(&self, kind: IagaErrorKind) -> IagaError {
        IagaError {
            line: self.line,
            kind,
        }
    }

    fn read_header(&mut self) -> Result<(), IagaError> {
        let mut records = Vec::new();
        let mut comments = Vec::new();
        loop {
            let Some(raw) = self.next_line() else {
                return Err(self.error(IagaErrorKind::MissingColumnHeader));
            };
            let trimmed = raw.trim_ascii();
            match trimmed.first() {
                None => continue,
                Some(first) if first.is_ascii_digit() => {
                    return Err(self.error(IagaErrorKind::MissingColumnHeader));
                }
                Some(_) => {}
            }
            // Header text in another encoding (a Latin-1 station name) must not make the
            // data unreadable: undecodable bytes become U+FFFD.
            let text = String::from_utf8_lossy(raw);
            let text = text.as_ref();
            let content = text.trim_start();
            if content
                .as_bytes()
                .get(..4)
                .is_some_and(|w| w.eq_ignore_ascii_case(b"DATE"))
            {
                let station = records
                    .iter()
                    .find(|r: &&HeaderRecord| super::record::same_label(&r.label, "IAGA CODE"))
                    .map(|r| r.value.clone());
                let elements = parse_column_header(text, station.as_deref())
                    .ok_or_else(|| self.error(IagaErrorKind::BadColumnHeader(text.into())))?;
                self.header = IagaHeader::new(records, comments, elements);
                return Ok(());
            }
            match content.strip_prefix('#') {
                Some(comment) => comments.push(comment_text(comment)),
                None => records.push(header_record(text)),
            }
        }
    }

    fn parse_data(&mut self, raw: &[u8]) -> Result<DataRecord, IagaError> {
        let mut fields: [&[u8]; 7] = [&[]; 7];
        let count = split_fields(raw, &mut fields);
        if count != fields.len() {
            return Err(self.error(IagaErrorKind::WrongColumnCount { found: count }));
        }
        let date = self.date(fields[0])?;
        let time = parse_time(fields[1])
            .ok_or_else(|| self.error(IagaErrorKind::BadTime(lossy(fields[1]))))?;
        let doy = parse_unsigned(fields[2], 3)
            .filter(|doy| (1..=366).contains(doy))
            .ok_or_else(|| self.error(IagaErrorKind::BadDoy(lossy(fields[2]))))?
            as u16;
        let expected = date.ordinal() as u16;
        if doy != expected {
            return Err(self.error(IagaErrorKind::DoyMismatch {
                found: doy,
                expected,
            }));
        }
        let mut values = [IagaValue::Missing; 4];
        for (index, (value, field)) in values.iter_mut().zip(&fields[3..]).enumerate() {
            let number = parse_decimal(field).ok_or_else(|| {
                self.error(IagaErrorKind::BadNumber {
                    column: 4 + index,
                    element: self.header.elements[index].clone(),
                    text: lossy(field),
                })
            })?;
            *value = IagaValue::from_number(number);
        }
        Ok(DataRecord {
            time: NaiveDateTime::new(date, time),
            doy,
            values,
        })
    }

    fn date(&mut self, field: &[u8]) -> Result<NaiveDate, IagaError> {
        self.cached_date(field)
            .ok_or_else(|| self.error(IagaErrorKind::BadDate(lossy(field))))
    }
}

impl Iterator for IagaReader<'_> {
    type Item = Result<DataRecord, IagaError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.finished {
            return None;
        }
        if let Some(record) = self.next_fixed_layout() {
            return Some(Ok(record));
        }
        loop {
            let raw = self.next_line()?;
            if raw.trim_ascii().is_empty() {
                continue;
            }
            let record = self.parse_data(raw);
            self.finished = record.is_err();
            return Some(record);
        }
    }
}

/// Length of a data record in the format's fixed columns.
const RECORD_LENGTH: usize = 70;

impl IagaReader<'_> {
    /// Fast path for a record in the format's exact columns (what almost every file holds):
    /// fields are taken at their fixed positions, so the line is neither searched for its
    /// end nor split at whitespace. Every byte of the 70 is checked on the way (digits,
    /// separators, leading spaces of a value), so success implies the same fields the
    /// general path would find; on any doubt it returns `None` without consuming anything and
    /// the general path reads the line (and reports its error, if any).
    fn next_fixed_layout(&mut self) -> Option<DataRecord> {
        let rest = self.rest;
        let line = rest.get(..RECORD_LENGTH)?;
        let consumed = match &rest[RECORD_LENGTH..] {
            [b'\r', b'\n', ..] => RECORD_LENGTH + 2,
            [b'\n', ..] => RECORD_LENGTH + 1,
            [] => RECORD_LENGTH,
            _ => return None,
        };
        if line[10] != b' ' || line[23] != b' ' || &line[27..30] != b"   " {
            return None;
        }
        let date = self.cached_date(&line[..10])?;
        let time = parse_time(&line[11..23])?;
        let doy = parse_unsigned(&line[24..27], 3)?;
        if doy != date.ordinal() {
            return None;
        }
        let mut values = [IagaValue::Missing; 4];
        for (value, column) in values.iter_mut().zip(line[30..].chunks_exact(10)) {
            // The first character separates the value from the previous field.
            let start = column.iter().position(|&byte| byte != b' ')?;
            if start == 0 {
                return None;
            }
            *value = IagaValue::from_number(parse_decimal(&column[start..])?);
        }
        self.rest = &rest[consumed..];
        self.line += 1;
        Some(DataRecord {
            time: NaiveDateTime::new(date, time),
            doy: doy as u16,
            values,
        })
    }

    /// The date of a `YYYY-MM-DD` field, parsed once per run of equal dates.
    fn cached_date(&mut self, field: &[u8]) -> Option<NaiveDate> {
        if let Some((bytes, date)) = &self.last_date
            && bytes.as_slice() == field
        {
            return Some(*date);
        }
        let date = parse_date(field)?;
        if let Ok(bytes) = <[u8; 10]>::try_from(field) {
            self.last_date = Some((bytes, date));
        }
        Some(date)
    }
}

/// Splits a line at runs of whitespace into `fields`; returns how many fields the line has
/// (possibly more than fit).
fn split_fields<'l>(line: &'l [u8], fields: &mut [&'l [u8]]) -> usize {
    let mut count = 0;
    let mut at = 0;
    let end = line.len();
    while at < end {
        while at < end && line[at].is_ascii_whitespace() {
            at += 1;
        }
        if at == end {
            break;
        }
        let start = at;
        while at < end && !line[at].is_ascii_whitespace() {
            at += 1;
        }
        if let Some(slot) = fields.get_mut(count) {
            *slot = &line[start..at];
        }
        count += 1;
    }
    count
}

fn lossy(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `YYYY-MM-DD`.
fn parse_date(field: &[u8]) -> Option<NaiveDate> {
    if field.len() != 10 || field[4] != b'-' || field[7] != b'-' {
        return None;
    }
    let year = parse_unsigned(&field[0..4], 4)?;
    let month = parse_unsigned(&field[5..7], 2)?;
    let day = parse_unsigned(&field[8..10], 2)?;
    NaiveDate::from_ymd_opt(i32::try_from(year).ok()?, month, day)
}

/// `hh:mm:ss`, optionally followed by `.` and 1 to 9 fraction digits.
fn parse_time(field: &[u8]) -> Option<NaiveTime> {
    if field.len() < 8 || field[2] != b':' || field[5] != b':' {
        return None;
    }
    let hour = parse_unsigned(&field[0..2], 2)?;
    let minute = parse_unsigned(&field[3..5], 2)?;
    let second = parse_unsigned(&field[6..8], 2)?;
    let nanosecond = match &field[8..] {
        [] => 0,
        [b'.', fraction @ ..] if !fraction.is_empty() => {
            let digits = parse_unsigned(fraction, 9)?;
            digits * 10u32.pow(9 - fraction.len() as u32)
        }
        _ => return None,
    };
    // Rejects 24:00, minute 60 and second 60 (leap seconds are not used in IAGA-2002 data).
    if second > 59 {
        return None;
    }
    NaiveTime::from_hms_nano_opt(hour, minute, second, nanosecond)
}

/// The element codes of the column-header line, e.g. `BOUH BOUD BOUZ BOUF` → `H D Z F`.
/// The station code is removed when it prefixes the column code; without one, the element is
/// the last character.
fn parse_column_header(text: &str, station: Option<&str>) -> Option<[String; 4]> {
    let mut words = text
        .split_whitespace()
        .map(|word| word.trim_end_matches('|'))
        .filter(|word| !word.is_empty());
    for expected in ["DATE", "TIME", "DOY"] {
        if !words.next()?.eq_ignore_ascii_case(expected) {
            return None;
        }
    }
    let codes: Vec<&str> = words.collect();
    let codes: [&str; 4] = codes.try_into().ok()?;
    let mut elements: [String; 4] = Default::default();
    for (element, code) in elements.iter_mut().zip(codes) {
        *element = element_of(code, station)?.to_string();
    }
    Some(elements)
}

fn element_of<'c>(code: &'c str, station: Option<&str>) -> Option<&'c str> {
    if let Some(station) = station.filter(|s| !s.is_empty())
        && code.len() > station.len()
        && code.is_char_boundary(station.len())
        && code[..station.len()].eq_ignore_ascii_case(station)
    {
        return Some(&code[station.len()..]);
    }
    let last = code.char_indices().next_back()?.0;
    Some(&code[last..])
}

/// ` # text …   |` → `text …` (the one space after `#` and the padding removed).
fn comment_text(after_hash: &str) -> String {
    let text = after_hash.strip_prefix(' ').unwrap_or(after_hash);
    strip_bar(text).to_string()
}

/// ` Station Name           Boulder          |` → (`Station Name`, `Boulder`). The label ends
/// at the first run of two or more spaces (labels hold single spaces), so the record need not
/// sit in the format's exact columns.
fn header_record(text: &str) -> HeaderRecord {
    let content = strip_bar(text).trim_start();
    let split = content
        .find("  ")
        .into_iter()
        .chain(content.find('\t'))
        .min();
    let (label, value) = match split {
        Some(at) => (&content[..at], &content[at..]),
        None => (content, ""),
    };
    HeaderRecord {
        label: label.trim().to_string(),
        value: value.trim().to_string(),
    }
}

/// Removes the trailing padding and the closing `|` of a header or comment record.
fn strip_bar(text: &str) -> &str {
    let text = text.trim_end();
    text.strip_suffix('|').unwrap_or(text).trim_end()
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    const SMALL: &str = " Format                 IAGA-2002                                    |\r
 IAGA CODE              BOU                                          |\r
 # a comment                                                         |\r
DATE       TIME         DOY     BOUH      BOUD      BOUZ      BOUF   |\r
2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30  52397.33\r
2014-11-01 00:01:00.000 305     99999.00  88888.00  99999     88888\r
";

    fn time(text: &str) -> NaiveDateTime {
        NaiveDateTime::parse_from_str(text, "%Y-%m-%d %H:%M:%S%.f").expect("valid time")
    }

    #[test]
    fn reads_header_elements_and_records() {
        let file = parse_iaga(SMALL.as_bytes()).expect("valid");
        assert_eq!(file.header.get("Format"), Some("IAGA-2002"));
        assert_eq!(file.header.station(), Some("BOU"));
        assert_eq!(file.header.comments, ["a comment"]);
        assert_eq!(file.header.elements, ["H", "D", "Z", "F"]);
        assert_eq!(
            file.records,
            [
                DataRecord {
                    time: time("2014-11-01 00:00:00"),
                    doy: 305,
                    values: [
                        IagaValue::Value(20873.75),
                        IagaValue::Value(-9.99),
                        IagaValue::Value(47477.30),
                        IagaValue::Value(52397.33)
                    ],
                },
                DataRecord {
                    time: time("2014-11-01 00:01:00"),
                    doy: 305,
                    values: [
                        IagaValue::Missing,
                        IagaValue::NotRecorded,
                        IagaValue::Missing,
                        IagaValue::NotRecorded
                    ],
                }
            ]
        );
    }

    #[test]
    fn no_header_records_at_all_and_other_elements() {
        let text = "DATE TIME DOY XYZX XYZY XYZZ XYZG\n\
                    2020-02-29 12:30:15 060 1 2 3 4\n\n";
        let file = parse_iaga(text.as_bytes()).expect("valid");
        assert!(file.header.records.is_empty());
        assert_eq!(file.header.station(), None);
        // Without an IAGA CODE record the element is the last character.
        assert_eq!(file.header.elements, ["X", "Y", "Z", "G"]);
        assert_eq!(file.records.len(), 1);
        assert_eq!(file.records[0].time, time("2020-02-29 12:30:15"));
        assert_eq!(file.records[0].values[3], IagaValue::Value(4.0));
    }

    #[test]
    fn station_prefix_is_stripped_from_longer_element_codes() {
        let text = " IAGA CODE   ABC\nDATE TIME DOY ABCH ABCD ABCZ ABCF4 |\n";
        let reader = IagaReader::new(text.as_bytes()).expect("valid");
        assert_eq!(reader.header().elements, ["H", "D", "Z", "F4"]);
        assert_eq!(reader.header().get("IAGA CODE"), Some("ABC"));
    }

    #[test]
    fn iterator_streams_records_and_stops_after_an_error() {
        let text = format!(
            "{SMALL}2014-11-01 00:02:00.000 305 1 2 3\n2014-11-01 00:03:00.000 305 1 2 3 4\n"
        );
        let mut reader = IagaReader::new(text.as_bytes()).expect("header");
        assert!(matches!(reader.next(), Some(Ok(_))));
        assert!(matches!(reader.next(), Some(Ok(_))));
        let err = reader.next().expect("item").expect_err("3 values");
        assert_eq!(err.line, 7);
        assert_eq!(err.kind, IagaErrorKind::WrongColumnCount { found: 6 });
        assert_eq!(reader.next(), None);
    }

    fn error_of(data_line: &str) -> IagaError {
        let text = format!("{SMALL}{data_line}\n");
        parse_iaga(text.as_bytes()).expect_err("bad line")
    }

    #[test]
    fn errors_name_the_line_and_the_problem() {
        let cases = [
            (
                "2014-11-31 00:02:00.000 305 1 2 3 4",
                "line 7: bad date \"2014-11-31\": expected YYYY-MM-DD",
            ),
            (
                "2014/11/01 00:02:00.000 305 1 2 3 4",
                "line 7: bad date \"2014/11/01\": expected YYYY-MM-DD",
            ),
            (
                "2014-11-01 24:00:00.000 305 1 2 3 4",
                "line 7: bad time \"24:00:00.000\": expected hh:mm:ss.sss",
            ),
            (
                "2014-11-01 00:02:00.000 306 1 2 3 4",
                "line 7: day of year 306 does not match the date (day 305)",
            ),
            (
                "2014-11-01 00:02:00.000 0 1 2 3 4",
                "line 7: bad day of year \"0\": expected 1 to 366",
            ),
            (
                "2014-11-01 00:02:00.000 305 1 2 3.3.3 4",
                "line 7: bad number \"3.3.3\" for element Z (column 6)",
            ),
            (
                "2014-11-01 00:02:00.000 305 1 2 3 4 5",
                "line 7: wrong column count: 8 fields, expected 7 (date, time, day of year, 4 values)",
            ),
        ];
        for (line, message) in cases {
            assert_eq!(error_of(line).to_string(), message, "{line}");
        }
    }

    #[test]
    fn missing_column_header_is_an_error() {
        let text = " Format    IAGA-2002 |\n2014-11-01 00:00:00.000 305 1 2 3 4\n";
        let err = parse_iaga(text.as_bytes()).expect_err("no column header");
        assert_eq!(
            err,
            IagaError {
                line: 2,
                kind: IagaErrorKind::MissingColumnHeader
            }
        );
        let err = parse_iaga(b" Format    IAGA-2002 |\n # only comments\n").expect_err("empty");
        assert_eq!(err.line, 2);
        assert_eq!(err.kind, IagaErrorKind::MissingColumnHeader);
    }

    #[test]
    fn non_ascii_header_text_is_read_lossily() {
        let text = b" Station Name    Troms\xf8\n # DAT\xe2\x82\xac\nDAT\xe2\x82\xac\n";
        let err = parse_iaga(text).expect_err("no column header");
        assert_eq!(err.line, 3);
        let text = b" Station Name    Troms\xf8\nDATE TIME DOY TROH TROD TROZ TROF\n";
        let reader = IagaReader::new(text).expect("valid");
        assert_eq!(reader.header().get("Station Name"), Some("Troms\u{fffd}"));
    }

    #[test]
    fn bad_column_header_is_an_error() {
        let err = parse_iaga(b"DATE TIME DOY BOUH BOUD BOUZ\n").expect_err("three columns");
        assert_eq!(err.line, 1);
        assert!(matches!(err.kind, IagaErrorKind::BadColumnHeader(_)));
    }

    #[test]
    fn header_records_outside_the_exact_columns() {
        let header = header_record("  Station Name    Boulder Colorado  |");
        assert_eq!(header.label, "Station Name");
        assert_eq!(header.value, "Boulder Colorado");
        let header = header_record(" Elevation\t1682");
        assert_eq!(
            (header.label.as_str(), header.value.as_str()),
            ("Elevation", "1682")
        );
        let header = header_record(" Reported |");
        assert_eq!(
            (header.label.as_str(), header.value.as_str()),
            ("Reported", "")
        );
    }

    #[test]
    fn comment_layout_is_kept() {
        assert_eq!(
            comment_text("                      tenths of  |"),
            "                     tenths of"
        );
        assert_eq!(comment_text("|"), "");
    }

    #[test]
    fn times_with_any_fraction() {
        assert_eq!(parse_time(b"12:30:15"), NaiveTime::from_hms_opt(12, 30, 15));
        assert_eq!(
            parse_time(b"12:30:15.5"),
            NaiveTime::from_hms_milli_opt(12, 30, 15, 500)
        );
        assert_eq!(
            parse_time(b"12:30:15.123456789"),
            NaiveTime::from_hms_nano_opt(12, 30, 15, 123_456_789)
        );
        assert_eq!(parse_time(b"12:30:60"), None);
        assert_eq!(parse_time(b"12:30:15."), None);
        assert_eq!(parse_time(b"12-30-15"), None);
    }

    #[test]
    fn fixed_layout_fast_path_takes_only_exact_records() {
        let header = "DATE       TIME         DOY     BOUH      BOUD      BOUZ      BOUF   |\r\n";
        let exact = "2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30  52397.33";
        for (line, fast) in [
            (exact.to_string(), true),
            (exact.replace("     -9.99", "\t    -9.99"), false),
            (exact.replace("305", "306"), false),
            (exact.replace("  47477.30", "4747730.00"), false),
            (exact.replace("20873.75", "20873 75"), false),
            (format!("{exact} "), false),
        ] {
            let text = format!("{header}{line}\r\n");
            let mut reader = IagaReader::new(text.as_bytes()).expect("header");
            let taken = reader.next_fixed_layout();
            assert_eq!(taken.is_some(), fast, "{line:?}");
            if !fast {
                // Nothing consumed: the general path still sees the line.
                assert_eq!(reader.line(), 1);
                assert!(reader.next().is_some());
            }
        }
    }

    proptest! {
        /// The fixed-layout fast path and the general whitespace-splitting path read the
        /// same records from the same values.
        #[test]
        fn fast_and_general_paths_agree(
            values in proptest::collection::vec(
                proptest::array::uniform4(-9_999_999i64..=99_999_999), 1..30),
            step_ms in 1i64..100_000_000,
        ) {
            let start = NaiveDate::from_ymd_opt(2023, 12, 31)
                .and_then(|d| d.and_hms_opt(0, 0, 0))
                .expect("valid");
            let mut fixed = String::from("DATE       TIME         DOY     TSTX      TSTY      TSTZ      TSTF   |\r\n");
            let mut loose = String::from("DATE TIME DOY TSTX TSTY TSTZ TSTF\n");
            for (index, hundredths) in values.iter().enumerate() {
                let time = start + chrono::Duration::milliseconds(step_ms * index as i64);
                let doy = time.ordinal();
                let stamp = time.format("%Y-%m-%d %H:%M:%S%.3f");
                let texts = hundredths.map(|h| format!("{:.2}", h as f64 / 100.0));
                fixed.push_str(&format!(
                    "{stamp} {doy:03}   {:>10}{:>10}{:>10}{:>10}\r\n",
                    texts[0], texts[1], texts[2], texts[3]
                ));
                loose.push_str(&format!(
                    "{stamp}\t{doy} {}\t{} {}  {}\n",
                    texts[0], texts[1], texts[2], texts[3]
                ));
            }
            let fast = parse_iaga(fixed.as_bytes()).expect("fixed layout");
            let general = parse_iaga(loose.as_bytes()).expect("loose layout");
            prop_assert_eq!(fast.records.len(), values.len());
            prop_assert_eq!(fast.records, general.records);
        }
    }
}
