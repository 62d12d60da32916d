//! The LEMI-025's compact-flash card files and the vendor program's 10 Hz text files: any
//! bytes are read block by block (line by line), with the bad ones named, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::protocol::card::read_card;
use taratura_shared::protocol::text::read_text;

fuzz_target!(|data: &[u8]| {
    let _ = read_card(data);
    let _ = read_text(data);
});
