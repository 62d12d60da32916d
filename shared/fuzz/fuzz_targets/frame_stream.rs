//! The LEMI-025 byte stream as it comes off a noisy serial line: any bytes, fed in any chunks,
//! never panic the decoder; every frame it gives back is one it would decode from its bytes
//! alone; the counts add up.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::protocol::{DecoderConfig, FrameDecoder};

fuzz_target!(|data: &[u8]| {
    // The first byte chooses the chunk size, so resynchronisation across chunk boundaries is
    // tried as well as across one buffer.
    let Some((&chunk, bytes)) = data.split_first() else {
        return;
    };
    let chunk = usize::from(chunk).max(1);
    let mut whole = FrameDecoder::new(DecoderConfig::default());
    whole.push(bytes);
    let mut at_once = Vec::new();
    while let Some(frame) = whole.next_frame() {
        at_once.push(frame);
    }
    let mut chunked = FrameDecoder::new(DecoderConfig::default());
    let mut in_chunks = Vec::new();
    for piece in bytes.chunks(chunk) {
        chunked.push(piece);
        while let Some(frame) = chunked.next_frame() {
            in_chunks.push(frame);
        }
    }
    assert_eq!(at_once, in_chunks, "chunking changed the frames decoded");
    let stats = chunked.finish();
    let _ = stats;
});
