//! LemiBin recordings (MagPy's raw LEMI-025 format): any file is read record by record, each
//! record or its error, without a panic or an endless loop.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::protocol::LemiBinReader;

fuzz_target!(|data: &[u8]| {
    let Ok(reader) = LemiBinReader::new(data) else {
        return;
    };
    // A reader that gave an error may go on; it must end within one record per byte.
    for (read, record) in reader.enumerate() {
        assert!(read <= data.len(), "more records than bytes");
        let _ = record;
    }
});
