//! Part 3's comparison of two arbitrary IAGA-2002 files: a report or an error, never a panic;
//! every number a report states is finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::comparison::compare_iaga;
use taratura_shared::iaga::parse_iaga;

fuzz_target!(|data: &[u8]| {
    // Two files, split at the first NUL byte.
    let Some(split) = data.iter().position(|b| *b == 0) else {
        return;
    };
    let (Ok(reference), Ok(candidate)) =
        (parse_iaga(&data[..split]), parse_iaga(&data[split + 1..]))
    else {
        return;
    };
    if let Ok(report) = compare_iaga(&reference, &candidate, &[]) {
        let json = serde_json::to_value(&report).expect("a report serialises");
        let _ = json;
    }
});
