//! The vendor `.def` coefficient file: `Ax1= 0.00000000000000E+0000` … `KVBAT= 1.2327…E+0000`.
//!
//! **Reading is liberal**, because the exact layout of a real file is not known (the only
//! example, in the seed report, may have been typeset in two columns): any number of
//! `key=value` entries per line, spaces or tabs around `=` or none, any whitespace between
//! entries, blank lines, LF or CRLF line ends, an optional UTF-8 byte-order mark. Every one of
//! the 20 keys must appear exactly once, spelled as the vendor spells it (`K1x`, `KTF0`).
//!
//! **Writing is canonical**: 20 lines `Key=value`, in block order (Ax1 … KVBAT), each value in
//! the vendor number format (sign or space, 15 digits, four-digit exponent; see
//! [`format_vendor_number`]), every line ended by CRLF — the vendor software is a Windows
//! program, and CRLF is what its other text files use.
//!
//! Writing then reading gives bit-identical values for every float32 value (all instrument
//! values); see [`parse_vendor_number`].

use std::fmt::Write as _;

use thiserror::Error;

use super::{CoefficientKey, Coefficients, format_vendor_number, parse_vendor_number};

/// The example `.def` of the seed report, in the report's two-column layout.
pub const SEED_EXAMPLE_DEF: &str = "\
Ax1= 0.00000000000000E+0000    K1x= 2.11668395996094E+0000
Ay1= 0.00000000000000E+0000    K1y= 2.17790079116821E+0000
Az1= 0.00000000000000E+0000    K1z=-2.14964461326599E+0000
Ax2= 0.00000000000000E+0000    K2x=-9.33269984670915E-0005
Ay2= 0.00000000000000E+0000    K2y=-9.61365149123594E-0005
Az2= 0.00000000000000E+0000    K2z= 9.48717788560316E-0005
Kxy= 0.00000000000000E+0000    KTF= 7.51599948853254E-0003
Kyz= 0.00000000000000E+0000    KTE= 7.51599948853254E-0003
Kxz= 0.00000000000000E+0000    KTF0=-2.36000000000000E+0002
                               KTE0=-2.37000000000000E+0002
                               KVBAT= 1.23275101184845E+0000
";

/// Why a `.def` text cannot be read. Line numbers count from 1.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DefError {
    #[error("line {line}: expected `key=value`, found {token:?}")]
    NotKeyValue { line: usize, token: String },
    #[error("line {line}: {key} has no value")]
    MissingValue { line: usize, key: String },
    #[error("line {line}: unknown key {key:?}{}", suggestion_text(*.suggestion))]
    UnknownKey {
        line: usize,
        key: String,
        /// The coefficient the key probably means (other letter case, or a protocol name).
        suggestion: Option<CoefficientKey>,
    },
    #[error("line {line}: duplicate key {key} (first given on line {first_line})")]
    DuplicateKey {
        line: usize,
        key: CoefficientKey,
        first_line: usize,
    },
    #[error("line {line}: value of {key} is not a finite number: {value:?}")]
    NotANumber {
        line: usize,
        key: CoefficientKey,
        value: String,
    },
    #[error("missing {}: the file ends at line {last_line}", missing_text(.keys))]
    MissingKeys {
        last_line: usize,
        keys: Vec<CoefficientKey>,
    },
}

fn suggestion_text(suggestion: Option<CoefficientKey>) -> String {
    match suggestion {
        Some(key) => format!(" (a .def file calls it {})", key.def_name()),
        None => " (expected one of Ax1 … KVBAT)".to_string(),
    }
}

fn missing_text(keys: &[CoefficientKey]) -> String {
    let names: Vec<&str> = keys.iter().map(|k| k.def_name()).collect();
    let noun = if keys.len() == 1 { "key" } else { "keys" };
    format!("{noun} {}", names.join(", "))
}

/// Why coefficients cannot be written as a `.def` file.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum DefWriteError {
    #[error("{key} is not a finite number ({value}): a .def file cannot hold it")]
    NotFinite { key: CoefficientKey, value: f64 },
}

/// One `key=value` entry found in the text.
struct Entry<'a> {
    line: usize,
    key: &'a str,
    value: &'a str,
}

/// Reads a `.def` text (see the module documentation for what is accepted). The error is the
/// first problem in the file; [`check_def`] lists them all.
pub fn parse_def(text: &str) -> Result<Coefficients, DefError> {
    check_def(text).map_err(|mut errors| errors.swap_remove(0))
}

/// Reads a `.def` text like [`parse_def`], but on failure lists every problem found, in line
/// order (a file's missing keys last), so that a broken file can be fixed in one go. A line
/// whose text cannot be split into `key=value` entries is reported once, and the rest of that
/// line skipped; a key whose value is not a number counts as given (it is not reported missing
/// too). The error list is never empty.
pub fn check_def(text: &str) -> Result<Coefficients, Vec<DefError>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut coefficients = Coefficients::zero();
    let mut seen_on_line: [Option<usize>; 20] = [None; 20];
    let mut errors = Vec::new();
    let mut last_line = 0;
    for (index, line) in text.lines().enumerate() {
        last_line = index + 1;
        let mut rest = line;
        loop {
            let entry = match next_entry(&mut rest, last_line) {
                Ok(Some(entry)) => entry,
                Ok(None) => break,
                Err(error) => {
                    errors.push(error);
                    break;
                }
            };
            let key = match known_key(&entry) {
                Ok(key) => key,
                Err(error) => {
                    errors.push(error);
                    continue;
                }
            };
            if let Some(first_line) = seen_on_line[key.index()] {
                errors.push(DefError::DuplicateKey {
                    line: entry.line,
                    key,
                    first_line,
                });
                continue;
            }
            seen_on_line[key.index()] = Some(entry.line);
            match parse_vendor_number(entry.value) {
                Some(value) => coefficients.set(key, value),
                None => errors.push(DefError::NotANumber {
                    line: entry.line,
                    key,
                    value: entry.value.to_string(),
                }),
            }
        }
    }
    let missing: Vec<CoefficientKey> = CoefficientKey::ALL
        .into_iter()
        .filter(|key| seen_on_line[key.index()].is_none())
        .collect();
    if !missing.is_empty() {
        errors.push(DefError::MissingKeys {
            last_line,
            keys: missing,
        });
    }
    if errors.is_empty() {
        Ok(coefficients)
    } else {
        Err(errors)
    }
}

/// Takes the next `key = value` entry off the front of `rest`; `None` at the end of the line.
fn next_entry<'a>(rest: &mut &'a str, line: usize) -> Result<Option<Entry<'a>>, DefError> {
    let text = rest.trim_start();
    if text.is_empty() {
        *rest = text;
        return Ok(None);
    }
    let key_end = text
        .find(|c: char| c == '=' || c.is_whitespace())
        .unwrap_or(text.len());
    let key = &text[..key_end];
    let after_key = text[key_end..].trim_start();
    let Some(after_equals) = after_key.strip_prefix('=').filter(|_| !key.is_empty()) else {
        return Err(DefError::NotKeyValue {
            line,
            token: first_word(text).to_string(),
        });
    };
    let after_equals = after_equals.trim_start();
    let value_end = after_equals
        .find(char::is_whitespace)
        .unwrap_or(after_equals.len());
    let value = &after_equals[..value_end];
    // `Ax1=   K1x= 2.1`: the word after `=` is the next entry, not a value.
    if value.is_empty() || value.contains('=') {
        return Err(DefError::MissingValue {
            line,
            key: key.to_string(),
        });
    }
    *rest = &after_equals[value_end..];
    Ok(Some(Entry { line, key, value }))
}

fn first_word(text: &str) -> &str {
    text.split_whitespace().next().unwrap_or(text)
}

fn known_key(entry: &Entry<'_>) -> Result<CoefficientKey, DefError> {
    CoefficientKey::from_def_name(entry.key).ok_or_else(|| DefError::UnknownKey {
        line: entry.line,
        key: entry.key.to_string(),
        suggestion: entry.key.parse().ok(),
    })
}

/// Writes the canonical `.def` text: 20 CRLF-terminated lines `Key=value` in block order.
pub fn write_def(coefficients: &Coefficients) -> Result<String, DefWriteError> {
    let mut text = String::with_capacity(20 * 30);
    for key in CoefficientKey::ALL {
        let value = coefficients.get(key);
        let number = format_vendor_number(value).ok_or(DefWriteError::NotFinite { key, value })?;
        // Writing to a String cannot fail.
        let _ = write!(text, "{}={}\r\n", key.def_name(), number);
    }
    Ok(text)
}

impl Coefficients {
    /// Reads a `.def` text; see [`parse_def`].
    pub fn from_def(text: &str) -> Result<Coefficients, DefError> {
        parse_def(text)
    }

    /// Writes the canonical `.def` text; see [`write_def`].
    pub fn to_def(&self) -> Result<String, DefWriteError> {
        write_def(self)
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    /// Every `key=value` of a text, in order, as written.
    fn entries(text: &str) -> Vec<(String, String)> {
        let mut found = Vec::new();
        for (index, line) in text.lines().enumerate() {
            let mut rest = line;
            while let Some(entry) = next_entry(&mut rest, index + 1).expect("well formed") {
                found.push((entry.key.to_string(), entry.value.to_string()));
            }
        }
        found
    }

    #[test]
    fn reads_the_seed_example() {
        let c = parse_def(SEED_EXAMPLE_DEF).expect("seed example");
        assert_eq!(c, Coefficients::seed_example());
        assert_eq!(c.k1z, f64::from(-2.149_644_6_f32));
        assert_eq!(c.ktf0, -236.0);
        assert_eq!(c.ax2, 0.0);
    }

    #[test]
    fn reading_then_writing_the_seed_gives_the_same_text_for_every_value() {
        let c = parse_def(SEED_EXAMPLE_DEF).expect("seed example");
        let written = write_def(&c).expect("finite");
        let mut original = entries(SEED_EXAMPLE_DEF);
        let mut rewritten = entries(&written);
        assert_eq!(original.len(), 20);
        original.sort();
        rewritten.sort();
        assert_eq!(original, rewritten);
    }

    #[test]
    fn canonical_layout() {
        let written = write_def(&Coefficients::seed_example()).expect("finite");
        let lines: Vec<&str> = written.split_inclusive("\r\n").collect();
        assert_eq!(lines.len(), 20);
        assert!(lines.iter().all(|l| l.ends_with("\r\n")));
        assert_eq!(lines[0], "Ax1= 0.00000000000000E+0000\r\n");
        assert_eq!(lines[11], "K1z=-2.14964461326599E+0000\r\n");
        assert_eq!(lines[12], "K2x=-9.33269984670915E-0005\r\n");
        assert_eq!(lines[19], "KVBAT= 1.23275101184845E+0000\r\n");
        for (line, key) in lines.iter().zip(CoefficientKey::ALL) {
            assert!(line.starts_with(&format!("{}=", key.def_name())), "{line}");
        }
    }

    #[test]
    fn reads_any_layout() {
        let canonical = write_def(&Coefficients::seed_example()).expect("finite");
        // LF only, tabs, spaces around `=`, blank lines, all on a few lines, reversed order.
        let lf = canonical.replace("\r\n", "\n");
        let spaced = canonical.replace('=', " = ").replace("\r\n", "\r\n\r\n\t");
        let one_line = canonical.replace("\r\n", "\t ");
        let reversed: String = lf.lines().rev().map(|l| format!("{l}\n")).collect();
        let bom = format!("\u{feff}{canonical}");
        let tight = canonical.replace("= ", "=");
        for text in [lf, spaced, one_line, reversed, bom, tight] {
            assert_eq!(
                parse_def(&text),
                Ok(Coefficients::seed_example()),
                "{text:?}"
            );
        }
    }

    #[test]
    fn missing_key_is_named_with_the_last_line() {
        let text = SEED_EXAMPLE_DEF.replace("KTE0=-2.37000000000000E+0002", "");
        let err = parse_def(&text).expect_err("KTE0 missing");
        assert_eq!(
            err,
            DefError::MissingKeys {
                last_line: 11,
                keys: vec![CoefficientKey::Kte0]
            }
        );
        assert_eq!(
            err.to_string(),
            "missing key KTE0: the file ends at line 11"
        );
    }

    #[test]
    fn truncated_file_names_the_cut_value_or_the_missing_keys() {
        // Cut in the middle of the last number's exponent.
        let cut = &SEED_EXAMPLE_DEF[..SEED_EXAMPLE_DEF.len() - 5];
        let err = parse_def(cut).expect_err("truncated number");
        assert_eq!(
            err,
            DefError::NotANumber {
                line: 11,
                key: CoefficientKey::Kvbat,
                value: "1.23275101184845E+".to_string(),
            }
        );
        // Cut right after `KVBAT=`.
        let cut = &SEED_EXAMPLE_DEF[..SEED_EXAMPLE_DEF.len() - 24];
        assert!(cut.ends_with("KVBAT="), "{cut:?}");
        let err = parse_def(cut).expect_err("no value");
        assert_eq!(err.to_string(), "line 11: KVBAT has no value");
        // Cut after line 6: the keys of the last 5 lines are missing.
        let cut: String = SEED_EXAMPLE_DEF
            .lines()
            .take(6)
            .map(|l| format!("{l}\n"))
            .collect();
        let err = parse_def(&cut).expect_err("short file");
        assert_eq!(
            err.to_string(),
            "missing keys Kxy, Kyz, Kxz, KTF, KTE, KTF0, KTE0, KVBAT: the file ends at line 6"
        );
    }

    #[test]
    fn duplicate_key_names_both_lines() {
        let text = format!("{SEED_EXAMPLE_DEF}\n K1y=2.2\n");
        let err = parse_def(&text).expect_err("duplicate");
        assert_eq!(
            err,
            DefError::DuplicateKey {
                line: 13,
                key: CoefficientKey::K1y,
                first_line: 2
            }
        );
        assert_eq!(
            err.to_string(),
            "line 13: duplicate key K1y (first given on line 2)"
        );
    }

    #[test]
    fn non_numeric_value_names_line_and_key() {
        let text =
            SEED_EXAMPLE_DEF.replace("K2y=-9.61365149123594E-0005", "K2y=-9.6136514912359O-0005");
        let err = parse_def(&text).expect_err("letter O");
        assert_eq!(
            err.to_string(),
            "line 5: value of K2y is not a finite number: \"-9.6136514912359O-0005\""
        );
        let text = SEED_EXAMPLE_DEF.replace("KTF= 7.51599948853254E-0003", "KTF=NaN");
        let err = parse_def(&text).expect_err("NaN");
        assert!(matches!(
            err,
            DefError::NotANumber {
                line: 7,
                key: CoefficientKey::Ktf,
                ..
            }
        ));
    }

    #[test]
    fn unknown_key_names_line_and_key_and_suggests_the_def_name() {
        let text = SEED_EXAMPLE_DEF.replace("Ax2=", "Beta=");
        let err = parse_def(&text).expect_err("protocol name");
        assert_eq!(
            err.to_string(),
            "line 4: unknown key \"Beta\" (a .def file calls it Ax2)"
        );
        let text = SEED_EXAMPLE_DEF.replace("KVBAT=", "kvbat=");
        let err = parse_def(&text).expect_err("wrong case");
        assert!(
            err.to_string().contains("a .def file calls it KVBAT"),
            "{err}"
        );
        let text = format!("{SEED_EXAMPLE_DEF}K3x=1\n");
        let err = parse_def(&text).expect_err("unknown");
        assert_eq!(
            err.to_string(),
            "line 12: unknown key \"K3x\" (expected one of Ax1 … KVBAT)"
        );
    }

    #[test]
    fn text_without_equals_is_named() {
        let text = format!("[LEMI-025]\n{SEED_EXAMPLE_DEF}");
        let err = parse_def(&text).expect_err("section header");
        assert_eq!(
            err,
            DefError::NotKeyValue {
                line: 1,
                token: "[LEMI-025]".to_string()
            }
        );
        let err = parse_def("Ax1= 0.0 = 1\n").expect_err("stray =");
        assert_eq!(err.to_string(), "line 1: expected `key=value`, found \"=\"");
    }

    #[test]
    fn value_missing_before_the_next_entry() {
        let text = SEED_EXAMPLE_DEF.replace("Ay1= 0.00000000000000E+0000", "Ay1=   ");
        let err = parse_def(&text).expect_err("empty value");
        assert_eq!(err.to_string(), "line 2: Ay1 has no value");
    }

    #[test]
    fn check_def_lists_every_problem_in_line_order() {
        let text = SEED_EXAMPLE_DEF
            .replace("K1y= 2.17790079116821E+0000", "K1y= 2.1779OO79E+0000")
            .replace("Az2= 0.00000000000000E+0000", "Az2 0.0")
            .replace("KTE=", "Kte=")
            .replace(
                "                               KVBAT= 1.23275101184845E+0000\n",
                "",
            );
        let errors = check_def(&text).expect_err("four problems");
        let lines: Vec<String> = errors.iter().map(ToString::to_string).collect();
        assert_eq!(errors.len(), 4, "{lines:#?}");
        assert!(lines[0].starts_with("line 2: value of K1y"), "{lines:#?}");
        assert!(
            lines[1].starts_with("line 6: expected `key=value`"),
            "{lines:#?}"
        );
        assert!(
            lines[2].starts_with("line 8: unknown key \"Kte\""),
            "{lines:#?}"
        );
        // Az2 and K2z (on the skipped half of line 6), KTE (misspelt) and KVBAT are missing.
        assert_eq!(
            errors[3],
            DefError::MissingKeys {
                last_line: 10,
                keys: vec![
                    CoefficientKey::Az2,
                    CoefficientKey::K2z,
                    CoefficientKey::Kte,
                    CoefficientKey::Kvbat
                ],
            }
        );
        // parse_def reports the first of them.
        assert_eq!(parse_def(&text), Err(errors[0].clone()));
        assert_eq!(
            check_def(SEED_EXAMPLE_DEF),
            Ok(Coefficients::seed_example())
        );
    }

    #[test]
    fn non_finite_values_cannot_be_written() {
        let mut c = Coefficients::seed_example();
        c.k2z = f64::INFINITY;
        assert_eq!(
            write_def(&c),
            Err(DefWriteError::NotFinite {
                key: CoefficientKey::K2z,
                value: f64::INFINITY
            })
        );
    }

    fn float32_values() -> impl Strategy<Value = [f64; 20]> {
        proptest::array::uniform20(any::<u32>().prop_map(|bits| {
            let value = f32::from_bits(bits);
            // NaN/inf are not instrument values; map them to a finite float32 instead of
            // rejecting the whole case.
            if value.is_finite() {
                f64::from(value)
            } else {
                f64::from(f32::from_bits(bits & 0x807f_ffff))
            }
        }))
    }

    proptest! {
        /// write → read is bit-identical for every set of float32 values.
        #[test]
        fn write_read_is_bit_identical_for_float32_values(values in float32_values()) {
            let c = Coefficients::from_values(values);
            let text = write_def(&c).expect("finite");
            let back = parse_def(&text).expect("canonical text");
            for key in CoefficientKey::ALL {
                prop_assert_eq!(back.get(key).to_bits(), c.get(key).to_bits(), "{}", key);
            }
            // And the text is stable: writing what was read gives the same text.
            prop_assert_eq!(write_def(&back).expect("finite"), text);
        }

        /// Instrument-like values from the protocol block survive a .def round trip.
        #[test]
        fn protocol_block_survives_a_def_round_trip(block in proptest::array::uniform20(-1.0e6_f32..1.0e6_f32)) {
            let c = Coefficients::from_protocol_block(block);
            let back = parse_def(&write_def(&c).expect("finite")).expect("canonical text");
            prop_assert_eq!(back.to_protocol_block().map(f32::to_bits), block.map(f32::to_bits));
        }
    }
}
