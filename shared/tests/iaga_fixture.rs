//! One element of a real file in `tests/fixtures`: the times and the values present.

use std::path::PathBuf;

use taratura_shared::iaga::parse_iaga;

/// One element of a fixture file: the times (s from the first record) and the values present
/// (gaps left out).
pub struct Element {
    pub name: &'static str,
    pub times_s: Vec<f64>,
    pub values: Vec<f64>,
}

/// `element` (the last letter of a column's name: `H` of `WICH`) of `tests/fixtures/<relative>`.
pub fn element(relative: &str, element: &'static str) -> Element {
    let path =
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures")).join(relative);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let file = parse_iaga(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let column = file
        .header
        .elements
        .iter()
        .position(|e| e.ends_with(element))
        .unwrap_or_else(|| panic!("{relative} has no {element}"));
    let start = file.records[0].time;
    let (mut times_s, mut values) = (Vec::new(), Vec::new());
    for record in &file.records {
        if let Some(value) = record.values[column].value() {
            times_s.push((record.time - start).as_seconds_f64());
            values.push(value);
        }
    }
    Element {
        name: element,
        times_s,
        values,
    }
}
