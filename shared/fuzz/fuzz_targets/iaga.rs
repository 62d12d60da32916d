//! IAGA-2002 files: any bytes parse or give an error naming the line, never a panic; the
//! streaming statistics and the whole-file reader agree on which files are good.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::iaga::{iaga_stats, parse_iaga};

fuzz_target!(|data: &[u8]| {
    let whole = parse_iaga(data);
    let streamed = iaga_stats(data);
    assert_eq!(
        whole.is_ok(),
        streamed.is_ok(),
        "the reader and the statistics disagree: {:?} / {:?}",
        whole.as_ref().err(),
        streamed.as_ref().err()
    );
});
