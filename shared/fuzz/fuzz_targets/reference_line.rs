//! The reference magnetometer's serial lines (GSM-90, GSM-19): any line is a reading or an
//! error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::reference::parse_reference_line;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    for line in text.lines() {
        let _ = parse_reference_line(line);
    }
});
