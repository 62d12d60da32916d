//! The instrument's answers to every command, and commands as the simulator reads them: any
//! bytes are an answer or an error, never a panic, and an answer never claims more bytes than
//! it was given.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::protocol::{Command, CommandCode, decode_answer};

fuzz_target!(|data: &[u8]| {
    for code in CommandCode::ALL {
        if let Ok((_, used)) = decode_answer(code, data) {
            assert!(
                used <= data.len(),
                "{code:?} used {used} of {} bytes",
                data.len()
            );
        }
    }
    if let Ok((_, used)) = Command::decode(data) {
        assert!(used <= data.len());
    }
});
