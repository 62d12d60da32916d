//! The vendor's `.def` coefficient files: any text is a coefficient set or an error. A set
//! that parses and is written again parses to the same set.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::coefficients::parse_def;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(coefficients) = parse_def(text) else {
        return;
    };
    // A set the writer refuses (a value it cannot write in the vendor's format) is an error,
    // not a panic; one it writes must read back to the same file.
    let Ok(written) = coefficients.to_def() else {
        return;
    };
    let again = parse_def(&written).expect("a written .def parses");
    assert_eq!(
        again.to_def().expect("and is written again"),
        written,
        "write → read → write changed the file"
    );
});
