//! Finding frames in the byte stream of the serial line.
//!
//! Frames have a fixed length, so once aligned the decoder takes 153 bytes at a time. When a
//! candidate is not believable (bad tag, failed [`Plausibility`], or a check-byte mismatch with
//! [`MismatchAction::Drop`]) the decoder advances **one** byte and searches for the next `L025`
//! whose 153 bytes are believable. `L` (0x4C) and even `L025` can occur inside the float
//! payload, so a tag alone is never trusted; and because a rejected candidate costs only one
//! byte, it can never swallow the good frame that follows it.
//!
//! Two ways to feed it, neither allocating per frame:
//! - [`FrameDecoder::decode_slice`] works on the caller's buffer and says how many bytes it
//!   consumed: the shape of a `tokio_util::codec::Decoder` (`decode_slice(&buf)`, then
//!   `buf.advance(consumed)`).
//! - [`FrameDecoder::push`] then [`FrameDecoder::next_frame`] (or [`FrameDecoder::frames`]) keep
//!   the unconsumed tail in an internal buffer that is reused (compacted, not reallocated).

use super::checksum::{ChecksumPolicy, MismatchAction};
use super::frame::{DataFrame, FRAME_LEN, FRAME_TAG, Plausibility};

/// Settings of a [`FrameDecoder`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DecoderConfig {
    /// Whether and how the check byte is verified (default: ignored, the algorithm is unknown).
    pub checksum: ChecksumPolicy,
    /// What a check-byte mismatch does under [`ChecksumPolicy::Verify`] (default: drop).
    pub on_checksum_mismatch: MismatchAction,
    /// Limits a frame must respect to be believed.
    pub plausibility: Plausibility,
}

/// Counters of a [`FrameDecoder`] since it was created.
///
/// Every consumed byte is either in a delivered frame or skipped:
/// `consumed = frames × 153 + skipped_bytes`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct DecoderStats {
    /// Frames delivered.
    pub frames: u64,
    /// Bytes that were not part of a delivered frame (garbage, broken or dropped frames, and
    /// with [`FrameDecoder::finish`] a truncated last frame).
    pub skipped_bytes: u64,
    /// Times the decoder lost alignment: each run of skipped bytes counts once, including a
    /// partial frame at the start of the stream.
    pub resyncs: u64,
    /// Frames whose check byte did not match under [`ChecksumPolicy::Verify`], dropped or kept.
    pub checksum_mismatches: u64,
}

/// Result of one [`FrameDecoder::decode_slice`] call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodeStep {
    /// Bytes at the start of the input that are done with (skipped, plus the frame if any).
    /// The rest must be offered again, followed by more input.
    pub consumed: usize,
    /// The frame found, if any. `None` means more input is needed.
    pub frame: Option<DataFrame>,
}

/// Initial capacity of the internal buffer of the `push` API: a few seconds of stream.
const BUFFER_CAPACITY: usize = 4096;

/// Streaming decoder of data frames; see the module documentation.
#[derive(Debug, Clone)]
pub struct FrameDecoder {
    config: DecoderConfig,
    stats: DecoderStats,
    /// Inside a run of skipped bytes (so the next skipped byte is not a new resync).
    skipping: bool,
    buffer: Vec<u8>,
    /// Start of the unconsumed part of `buffer`.
    start: usize,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new(DecoderConfig::default())
    }
}

impl FrameDecoder {
    /// A decoder with these settings and zeroed stats.
    pub fn new(config: DecoderConfig) -> Self {
        Self {
            config,
            stats: DecoderStats::default(),
            skipping: false,
            buffer: Vec::with_capacity(BUFFER_CAPACITY),
            start: 0,
        }
    }

    /// Its settings.
    pub fn config(&self) -> &DecoderConfig {
        &self.config
    }

    /// Counters so far.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Finds the next frame at the start of `input`. Skipped bytes are counted in the stats
    /// when they are consumed; bytes that may start a frame (`L`, `L0`... up to a complete
    /// tag with fewer than 153 bytes behind it) are left unconsumed.
    pub fn decode_slice(&mut self, input: &[u8]) -> DecodeStep {
        let mut pos = 0;
        loop {
            let rest = &input[pos..];
            let Some(at) = find_tag_candidate(rest) else {
                self.skip(rest.len());
                return DecodeStep {
                    consumed: input.len(),
                    frame: None,
                };
            };
            self.skip(at);
            pos += at;
            let Some(candidate) = input
                .get(pos..pos + FRAME_LEN)
                .and_then(|bytes| <&[u8; FRAME_LEN]>::try_from(bytes).ok())
            else {
                return DecodeStep {
                    consumed: pos,
                    frame: None,
                };
            };
            if let Some(frame) = self.accept(candidate) {
                self.stats.frames += 1;
                self.skipping = false;
                return DecodeStep {
                    consumed: pos + FRAME_LEN,
                    frame: Some(frame),
                };
            }
            self.skip(1);
            pos += 1;
        }
    }

    /// Accounts for the end of the stream when `leftover` bytes were never consumed (a
    /// truncated last frame): they count as skipped.
    pub fn end_of_input(&mut self, leftover: usize) {
        self.skip(leftover);
    }

    /// Appends received bytes to the internal buffer.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 {
            // Move the unconsumed tail (less than a frame, normally) to the front so the
            // buffer's capacity is reused instead of growing.
            self.buffer.drain(..self.start);
            self.start = 0;
        }
        self.buffer.extend_from_slice(bytes);
    }

    /// The next frame from the pushed bytes, or `None` when more bytes are needed.
    pub fn next_frame(&mut self) -> Option<DataFrame> {
        let buffer = std::mem::take(&mut self.buffer);
        let step = self.decode_slice(&buffer[self.start..]);
        self.buffer = buffer;
        self.start += step.consumed;
        step.frame
    }

    /// Iterator over the frames available from the pushed bytes.
    pub fn frames(&mut self) -> Frames<'_> {
        Frames { decoder: self }
    }

    /// Bytes pushed but not yet consumed (at most a frame's worth once the frames are drained).
    pub fn buffered_len(&self) -> usize {
        self.buffer.len() - self.start
    }

    /// Capacity of the internal buffer: stays put while pushes are smaller than it.
    pub fn buffer_capacity(&self) -> usize {
        self.buffer.capacity()
    }

    /// Ends the stream: the buffered bytes (a truncated frame) are counted as skipped and
    /// dropped. Returns the final stats.
    pub fn finish(&mut self) -> DecoderStats {
        let leftover = self.buffered_len();
        self.end_of_input(leftover);
        self.buffer.clear();
        self.start = 0;
        self.stats
    }

    fn skip(&mut self, count: usize) {
        if count == 0 {
            return;
        }
        if !self.skipping {
            self.stats.resyncs += 1;
            self.skipping = true;
        }
        self.stats.skipped_bytes += count as u64;
    }

    /// The frame, if the candidate is believable and passes the check-byte policy.
    fn accept(&mut self, candidate: &[u8; FRAME_LEN]) -> Option<DataFrame> {
        let frame = DataFrame::decode_with(candidate, &self.config.plausibility).ok()?;
        if let ChecksumPolicy::Verify(algorithm) = self.config.checksum
            && !algorithm.matches(candidate)
        {
            self.stats.checksum_mismatches += 1;
            if self.config.on_checksum_mismatch == MismatchAction::Drop {
                return None;
            }
        }
        Some(frame)
    }
}

/// Iterator returned by [`FrameDecoder::frames`].
#[derive(Debug)]
pub struct Frames<'a> {
    decoder: &'a mut FrameDecoder,
}

impl Iterator for Frames<'_> {
    type Item = DataFrame;
    fn next(&mut self) -> Option<DataFrame> {
        self.decoder.next_frame()
    }
}

/// Position of the first byte that may start a frame: a full `L025`, or a prefix of it that
/// runs to the end of `bytes`. `None` if no byte can.
fn find_tag_candidate(bytes: &[u8]) -> Option<usize> {
    let mut from = 0;
    while let Some(offset) = bytes[from..].iter().position(|&b| b == FRAME_TAG[0]) {
        let at = from + offset;
        let available = &bytes[at..];
        let n = available.len().min(FRAME_TAG.len());
        if available[..n] == FRAME_TAG[..n] {
            return Some(at);
        }
        from = at + 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tag_candidates() {
        assert_eq!(find_tag_candidate(b"xxL025yy"), Some(2));
        assert_eq!(find_tag_candidate(b"L0L025"), Some(2));
        assert_eq!(find_tag_candidate(b"LLL025"), Some(2));
        assert_eq!(find_tag_candidate(b"abcL0"), Some(3));
        assert_eq!(find_tag_candidate(b"abcL"), Some(3));
        assert_eq!(find_tag_candidate(b"abcL02"), Some(3));
        assert_eq!(find_tag_candidate(b"abcL03"), None);
        assert_eq!(find_tag_candidate(b""), None);
        assert_eq!(find_tag_candidate(b"no tag here"), None);
    }
}
