//! Stream decoder: alignment, resynchronisation, garbage, chunking, check-byte policies.

use proptest::prelude::*;

use super::strategies;
use crate::protocol::{
    ChecksumAlgorithm, ChecksumPolicy, DataFrame, DecoderConfig, DecoderStats, FRAME_LEN,
    FrameDecoder, MismatchAction,
};

fn frames_of(seed: &[DataFrame]) -> Vec<[u8; FRAME_LEN]> {
    seed.iter().map(DataFrame::encode).collect()
}

/// A believable frame whose readings are chosen so that the payload holds `L`, `L025` and `?`.
fn tricky_frame(second: u8) -> DataFrame {
    let mut bytes = [0u8; FRAME_LEN];
    bytes[..4].copy_from_slice(b"L025");
    bytes[4] = 0x4C; // station 76 = 'L'
    bytes[5..11].copy_from_slice(&[0x26, 0x03, 0x14, 0x15, 0x09, second]);
    bytes[148] = 2;
    bytes[151] = b'P';
    let mut frame = DataFrame::decode(&bytes).expect("believable");
    // 0x3532304C is "L025" little-endian: 6.6e-7 µT, a plausible reading.
    let tag_float = f32::from_le_bytes(*b"L025");
    frame.readings_ut[0] = [tag_float, 1.5, tag_float];
    frame.readings_ut[5] = [f32::from_le_bytes(*b"LLL0"), -0.75, tag_float];
    frame.with_checksum(ChecksumAlgorithm::Sum8)
}

fn decode_all(config: DecoderConfig, bytes: &[u8]) -> (Vec<[u8; FRAME_LEN]>, DecoderStats) {
    let mut decoder = FrameDecoder::new(config);
    decoder.push(bytes);
    let frames = decoder.frames().map(|f| f.encode()).collect();
    (frames, decoder.finish())
}

fn bcd(value: u8) -> u8 {
    ((value / 10) << 4) | (value % 10)
}

#[test]
fn aligned_stream_with_tags_inside_the_payload() {
    let frames: Vec<_> = (0..5).map(|s| tricky_frame(bcd(s))).collect();
    let bytes = frames_of(&frames).concat();
    assert!(bytes.windows(4).filter(|w| w == b"L025").count() > 5);
    let (decoded, stats) = decode_all(DecoderConfig::default(), &bytes);
    assert_eq!(decoded, frames_of(&frames));
    assert_eq!(
        stats,
        DecoderStats {
            frames: 5,
            skipped_bytes: 0,
            resyncs: 0,
            checksum_mismatches: 0
        }
    );
}

#[test]
fn joining_in_the_middle_of_a_frame_resyncs_on_the_next_one() {
    let frames: Vec<_> = (0..4).map(|s| tricky_frame(bcd(s))).collect();
    let bytes = frames_of(&frames).concat();
    // Start 10 bytes into the first frame: its payload still holds false tags.
    let (decoded, stats) = decode_all(DecoderConfig::default(), &bytes[10..]);
    assert_eq!(decoded, frames_of(&frames[1..]));
    assert_eq!(stats.frames, 3);
    assert_eq!(stats.skipped_bytes, 143);
    assert_eq!(stats.resyncs, 1);
}

#[test]
fn an_implausible_frame_costs_only_itself() {
    let frames: Vec<_> = (0..3).map(|s| tricky_frame(bcd(s))).collect();
    let mut encoded = frames_of(&frames);
    encoded[1][27] = 0x01; // reserved byte not zero
    let (decoded, stats) = decode_all(DecoderConfig::default(), &encoded.concat());
    assert_eq!(decoded, vec![encoded[0], encoded[2]]);
    assert_eq!(stats.skipped_bytes, 153);
    assert_eq!(stats.resyncs, 1);
}

#[test]
fn a_frame_cut_short_is_skipped_without_losing_the_next() {
    let frames: Vec<_> = (0..3).map(|s| tricky_frame(bcd(s))).collect();
    let encoded = frames_of(&frames);
    // Frame 1 loses its last 40 bytes: its 153-byte window then ends inside frame 2.
    let mut bytes = encoded[0].to_vec();
    bytes.extend_from_slice(&encoded[1][..113]);
    bytes.extend_from_slice(&encoded[2]);
    let (decoded, stats) = decode_all(DecoderConfig::default(), &bytes);
    assert_eq!(decoded, vec![encoded[0], encoded[2]]);
    assert_eq!(stats.skipped_bytes, 113);
}

#[test]
fn truncated_last_frame_is_counted_at_the_end() {
    let frames: Vec<_> = (0..2).map(|s| tricky_frame(bcd(s))).collect();
    let bytes = frames_of(&frames).concat();
    let mut decoder = FrameDecoder::default();
    decoder.push(&bytes[..153 + 100]);
    assert_eq!(decoder.frames().count(), 1);
    assert_eq!(
        decoder.buffered_len(),
        100,
        "a possible frame start waits for more bytes"
    );
    assert_eq!(decoder.stats().skipped_bytes, 0);
    let stats = decoder.finish();
    assert_eq!(
        (stats.frames, stats.skipped_bytes, stats.resyncs),
        (1, 100, 1)
    );
    assert_eq!(decoder.buffered_len(), 0);
}

#[test]
fn decode_slice_reports_what_it_consumed() {
    let frame = tricky_frame(0x01).encode();
    let mut decoder = FrameDecoder::default();
    let mut input = b"xyz".to_vec();
    input.extend_from_slice(&frame[..50]);
    let step = decoder.decode_slice(&input);
    assert_eq!((step.consumed, step.frame), (3, None));
    input.drain(..step.consumed);
    input.extend_from_slice(&frame[50..]);
    input.extend_from_slice(b"L0");
    let step = decoder.decode_slice(&input);
    assert_eq!(step.consumed, FRAME_LEN);
    assert_eq!(step.frame.map(|f| f.encode()), Some(frame));
    input.drain(..step.consumed);
    // "L0" could start a frame: kept.
    let step = decoder.decode_slice(&input);
    assert_eq!((step.consumed, step.frame), (0, None));
    input.push(b'x');
    let step = decoder.decode_slice(&input);
    assert_eq!((step.consumed, step.frame), (3, None));
    let stats = decoder.stats();
    assert_eq!(
        (stats.frames, stats.skipped_bytes, stats.resyncs),
        (1, 6, 2)
    );
}

#[test]
fn checksum_policies() {
    let good = tricky_frame(0x01).encode();
    let mut bad = tricky_frame(0x02).encode();
    bad[152] = bad[152].wrapping_add(1);
    let third = tricky_frame(0x03).encode();
    let bytes = [good, bad, third].concat();

    let (decoded, stats) = decode_all(DecoderConfig::default(), &bytes);
    assert_eq!(decoded.len(), 3);
    assert_eq!(stats.checksum_mismatches, 0, "ignored: nothing is counted");

    let verify = |on_checksum_mismatch| DecoderConfig {
        checksum: ChecksumPolicy::Verify(ChecksumAlgorithm::Sum8),
        on_checksum_mismatch,
        ..DecoderConfig::default()
    };
    let (decoded, stats) = decode_all(verify(MismatchAction::Drop), &bytes);
    assert_eq!(decoded, vec![good, third]);
    assert_eq!(stats.checksum_mismatches, 1);
    assert_eq!(stats.skipped_bytes, 153);

    let (decoded, stats) = decode_all(verify(MismatchAction::Keep), &bytes);
    assert_eq!(decoded, vec![good, bad, third]);
    assert_eq!(stats.checksum_mismatches, 1);
    assert_eq!(stats.skipped_bytes, 0);

    // The wrong candidate counts every frame.
    let config = DecoderConfig {
        checksum: ChecksumPolicy::Verify(ChecksumAlgorithm::Xor8),
        on_checksum_mismatch: MismatchAction::Keep,
        ..DecoderConfig::default()
    };
    let xor_matches = [good, bad, third]
        .iter()
        .filter(|f| ChecksumAlgorithm::Xor8.matches(f))
        .count() as u64;
    let (_, stats) = decode_all(config, &bytes);
    assert_eq!(stats.checksum_mismatches, 3 - xor_matches);
}

#[test]
fn internal_buffer_is_reused_not_grown() {
    let frame = tricky_frame(0x01).encode();
    let mut decoder = FrameDecoder::default();
    let capacity = decoder.buffer_capacity();
    for _ in 0..2000 {
        // Odd pieces, so a partial frame is often left over and compacted.
        decoder.push(&frame[..100]);
        assert_eq!(decoder.frames().count(), 0);
        decoder.push(&frame[100..]);
        decoder.push(&frame[..7]);
        assert_eq!(decoder.frames().count(), 1);
        decoder.push(&frame[7..]);
        assert_eq!(decoder.frames().count(), 1);
    }
    assert_eq!(decoder.stats().frames, 4000);
    assert_eq!(decoder.buffer_capacity(), capacity);
}

/// A stream of frames with garbage inserted at given positions of the clean stream.
struct Corrupted {
    bytes: Vec<u8>,
    /// Frame indices with garbage strictly inside them.
    broken: Vec<usize>,
    /// Where each frame (broken or not) starts in `bytes`.
    starts: Vec<usize>,
    garbage_len: usize,
    /// Non-empty garbage runs between frames (a run at a boundary counts once).
    boundary_runs: usize,
}

impl Corrupted {
    /// Whether frame `k`, although garbage went inside it, still appears whole in its part of
    /// the stream (garbage that splits the tag and ends with a copy of its first bytes).
    fn recreated(&self, k: usize, frame: &[u8; FRAME_LEN]) -> bool {
        let end = self.starts.get(k + 1).copied().unwrap_or(self.bytes.len());
        self.bytes[self.starts[k]..end]
            .windows(FRAME_LEN)
            .any(|window| window == frame)
    }
}

fn corrupt(frames: &[[u8; FRAME_LEN]], insertions: &[(usize, Vec<u8>)]) -> Corrupted {
    let clean = frames.concat();
    let mut insertions: Vec<_> = insertions
        .iter()
        .map(|(position, garbage)| (position % (clean.len() + 1), garbage.clone()))
        .collect();
    insertions.sort_by_key(|(position, _)| *position);
    let mut bytes = Vec::with_capacity(clean.len() + 256);
    let mut broken = Vec::new();
    let mut starts = Vec::new();
    let mut boundaries = std::collections::BTreeSet::new();
    let mut next = insertions.iter().peekable();
    for (position, &byte) in clean.iter().enumerate() {
        while let Some((at, garbage)) = next.next_if(|(at, _)| *at == position) {
            bytes.extend_from_slice(garbage);
            if at % FRAME_LEN == 0 {
                boundaries.insert(*at);
            } else {
                broken.push(at / FRAME_LEN);
            }
        }
        if position % FRAME_LEN == 0 {
            starts.push(bytes.len());
        }
        bytes.push(byte);
    }
    for (at, garbage) in next {
        bytes.extend_from_slice(garbage);
        boundaries.insert(*at);
    }
    broken.dedup();
    Corrupted {
        garbage_len: insertions.iter().map(|(_, g)| g.len()).sum(),
        boundary_runs: boundaries.len(),
        bytes,
        broken,
        starts,
    }
}

fn insertions(max: usize) -> impl Strategy<Value = Vec<(usize, Vec<u8>)>> {
    proptest::collection::vec((any::<usize>(), strategies::garbage()), 0..max)
}

/// Feeds `bytes` in chunks of the given sizes (cycled) through the push API.
fn decode_chunked(
    config: DecoderConfig,
    bytes: &[u8],
    chunks: &[usize],
) -> (Vec<[u8; FRAME_LEN]>, DecoderStats) {
    let mut decoder = FrameDecoder::new(config);
    let mut frames = Vec::new();
    let mut rest = bytes;
    for size in chunks.iter().cycle() {
        if rest.is_empty() {
            break;
        }
        let (chunk, tail) = rest.split_at((*size).min(rest.len()));
        decoder.push(chunk);
        frames.extend(decoder.frames().map(|f| f.encode()));
        rest = tail;
    }
    (frames, decoder.finish())
}

/// Feeds `bytes` in chunks through `decode_slice`, the way a tokio `Decoder` would.
fn decode_sliced(
    config: DecoderConfig,
    bytes: &[u8],
    chunks: &[usize],
) -> (Vec<[u8; FRAME_LEN]>, DecoderStats) {
    let mut decoder = FrameDecoder::new(config);
    let mut frames = Vec::new();
    let mut buffer = Vec::new();
    let mut rest = bytes;
    for size in chunks.iter().cycle() {
        if rest.is_empty() {
            break;
        }
        let (chunk, tail) = rest.split_at((*size).min(rest.len()));
        buffer.extend_from_slice(chunk);
        rest = tail;
        loop {
            let step = decoder.decode_slice(&buffer);
            buffer.drain(..step.consumed);
            match step.frame {
                Some(frame) => frames.push(frame.encode()),
                None => break,
            }
        }
    }
    decoder.end_of_input(buffer.len());
    (frames, decoder.stats())
}

proptest! {
    #[test]
    fn garbage_between_frames_is_skipped_exactly(
        seed in proptest::collection::vec(strategies::frame(), 1..10),
        gaps in proptest::collection::vec(proptest::option::weighted(0.6, strategies::garbage()), 11),
    ) {
        let frames = frames_of(&seed);
        let mut bytes = Vec::new();
        let mut garbage_len = 0;
        let mut runs = 0;
        for (i, frame) in frames.iter().enumerate() {
            if let Some(garbage) = &gaps[i] {
                bytes.extend_from_slice(garbage);
                garbage_len += garbage.len();
                runs += 1;
            }
            bytes.extend_from_slice(frame);
        }
        if let Some(trailing) = &gaps[frames.len()] {
            bytes.extend_from_slice(trailing);
            garbage_len += trailing.len();
            runs += 1;
        }
        let (decoded, stats) = decode_all(DecoderConfig::default(), &bytes);
        prop_assert_eq!(&decoded, &frames);
        prop_assert_eq!(stats.frames, frames.len() as u64);
        prop_assert_eq!(stats.skipped_bytes, garbage_len as u64);
        prop_assert_eq!(stats.resyncs, runs as u64);
    }

    #[test]
    fn garbage_anywhere_loses_only_the_frames_it_hits(
        seed in proptest::collection::vec(strategies::frame(), 1..10),
        inserted in insertions(6),
    ) {
        let frames: Vec<_> = seed
            .iter()
            .map(|f| f.with_checksum(ChecksumAlgorithm::Sum8).encode())
            .collect();
        let corrupted = corrupt(&frames, &inserted);
        // A broken frame can only be taken for a frame if its 153-byte window happens to pass
        // the check sum (1 in 256): leave those cases out rather than guess.
        for &k in corrupted.broken.iter().filter(|&&k| !corrupted.recreated(k, &frames[k])) {
            let window = corrupted.bytes.get(corrupted.starts[k]..corrupted.starts[k] + FRAME_LEN);
            if let Some(window) = window.and_then(|w| <&[u8; FRAME_LEN]>::try_from(w).ok()) {
                prop_assume!(!ChecksumAlgorithm::Sum8.matches(window));
            }
        }
        let intact: Vec<_> = frames
            .iter()
            .enumerate()
            .filter(|(k, frame)| !corrupted.broken.contains(k) || corrupted.recreated(*k, frame))
            .map(|(_, f)| *f)
            .collect();
        let config = DecoderConfig {
            checksum: ChecksumPolicy::Verify(ChecksumAlgorithm::Sum8),
            ..DecoderConfig::default()
        };
        let (decoded, stats) = decode_all(config, &corrupted.bytes);
        prop_assert_eq!(&decoded, &intact);
        prop_assert_eq!(stats.frames, intact.len() as u64);
        prop_assert_eq!(
            stats.skipped_bytes + stats.frames * FRAME_LEN as u64,
            corrupted.bytes.len() as u64
        );
        if corrupted.broken.is_empty() {
            prop_assert_eq!(stats.skipped_bytes, corrupted.garbage_len as u64);
            prop_assert_eq!(stats.resyncs, corrupted.boundary_runs as u64);
        }

        // Without the check sum a broken frame may pass for a frame (garbage in the payload
        // is undetectable), but every intact frame is still found, in order.
        let (decoded, _) = decode_all(DecoderConfig::default(), &corrupted.bytes);
        let mut found = decoded.iter();
        for frame in &intact {
            prop_assert!(found.any(|d| d == frame), "intact frame lost");
        }
        prop_assert!(decoded.len() <= frames.len());
    }

    #[test]
    fn chunking_does_not_change_the_result(
        seed in proptest::collection::vec(strategies::frame(), 1..8),
        inserted in insertions(5),
        chunks in proptest::collection::vec(1usize..400, 1..20),
    ) {
        let frames = frames_of(&seed);
        let corrupted = corrupt(&frames, &inserted);
        let whole = decode_all(DecoderConfig::default(), &corrupted.bytes);
        let chunked = decode_chunked(DecoderConfig::default(), &corrupted.bytes, &chunks);
        let sliced = decode_sliced(DecoderConfig::default(), &corrupted.bytes, &chunks);
        prop_assert_eq!(&chunked, &whole);
        prop_assert_eq!(&sliced, &whole);
        let one_byte = decode_chunked(DecoderConfig::default(), &corrupted.bytes, &[1]);
        prop_assert_eq!(&one_byte, &whole);
    }
}
