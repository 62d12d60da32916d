//! The codec on byte streams: frames with their raw bytes, expected answers among frames and
//! noise, resynchronisation counts, commands out.

use bytes::BytesMut;
use proptest::prelude::*;
use taratura_shared::Axis;
use taratura_shared::protocol::{
    AcquisitionMode, Answer, AnswerError, Command, CommandCode, DataFrame, FRAME_LEN, RecorderState,
};
use tokio_util::codec::{Decoder, Encoder};

use super::support::test_frame;
use crate::instrument::{Incoming, LemiCodec};

/// Feeds `bytes` in chunks of `chunk` bytes, collecting everything decoded.
fn decode_all(codec: &mut LemiCodec, bytes: &[u8], chunk: usize) -> Vec<Incoming> {
    let mut buf = BytesMut::new();
    let mut out = Vec::new();
    for piece in bytes.chunks(chunk.max(1)) {
        buf.extend_from_slice(piece);
        while let Some(item) = codec.decode(&mut buf).expect("decoding never fails") {
            out.push(item);
        }
    }
    while let Some(item) = codec.decode_eof(&mut buf).expect("decoding never fails") {
        out.push(item);
    }
    out
}

fn frame_item(frame: &DataFrame) -> Incoming {
    Incoming::Frame {
        raw: frame.encode(),
        frame: *frame,
    }
}

/// A frame whose first X reading has the bytes `3F 34 80 3F` (≈1.0016 µT): the header of a
/// "read coefficients 1" answer inside the payload.
fn frame_with_answer_header_inside(n: u32) -> DataFrame {
    let mut frame = test_frame(n, [0, 0, 0]);
    frame.readings_ut[0][0] = f32::from_le_bytes([0x3F, 0x34, 0x80, 0x3F]);
    frame
}

#[test]
fn frames_come_out_with_their_raw_bytes() {
    let frames: Vec<DataFrame> = (0..3).map(|n| test_frame(n, [1, -2, 3])).collect();
    let stream: Vec<u8> = frames.iter().flat_map(|f| f.encode()).collect();
    let mut codec = LemiCodec::default();
    let items = decode_all(&mut codec, &stream, 64);
    assert_eq!(items, frames.iter().map(frame_item).collect::<Vec<_>>());
    let stats = codec.stats();
    assert_eq!(
        (stats.frames, stats.skipped_bytes, stats.resyncs),
        (3, 0, 0)
    );
}

#[test]
fn noise_between_frames_is_skipped_and_counted() {
    let a = test_frame(0, [0; 3]);
    let b = test_frame(1, [0; 3]);
    let noise = [0x3F, 0x36, b'L', b'0', 0x00, 0xFF, b'L'];
    let mut stream = a.encode().to_vec();
    stream.extend_from_slice(&noise);
    stream.extend_from_slice(&b.encode());
    let mut codec = LemiCodec::default();
    let items = decode_all(&mut codec, &stream, 5);
    assert_eq!(items, vec![frame_item(&a), frame_item(&b)]);
    let stats = codec.stats();
    assert_eq!(
        (stats.frames, stats.skipped_bytes, stats.resyncs),
        (2, 7, 1)
    );
}

#[test]
fn an_expected_answer_alone_on_the_line() {
    let block: [f32; 20] = std::array::from_fn(|i| i as f32 * -0.25);
    let answer = Answer::Coefficients2(block);
    let mut codec = LemiCodec::default();
    codec.expect(Some(CommandCode::ReadCoefficients2));
    // Two bytes at a time: Incomplete until the 84th byte.
    let items = decode_all(&mut codec, &answer.encode(), 2);
    assert_eq!(items, vec![Incoming::Answer(answer)]);
    assert_eq!(codec.expecting(), None);
    assert_eq!(codec.stats().skipped_bytes, 0);
}

#[test]
fn an_unexpected_answer_is_noise() {
    let mut codec = LemiCodec::default();
    let items = decode_all(&mut codec, &Answer::Started.encode(), 1);
    assert_eq!(items, vec![]);
    assert_eq!(codec.stats().skipped_bytes, 2);
}

#[test]
fn the_start_answer_followed_by_frames() {
    let frame = test_frame(5, [0; 3]);
    let mut stream = Answer::Started.encode();
    stream.extend_from_slice(&frame.encode());
    let mut codec = LemiCodec::default();
    codec.expect(Some(CommandCode::StartAcquisition));
    let items = decode_all(&mut codec, &stream, 200);
    assert_eq!(
        items,
        vec![Incoming::Answer(Answer::Started), frame_item(&frame)]
    );
}

#[test]
fn an_answer_header_inside_a_frame_is_not_taken_for_the_answer() {
    let inside = frame_with_answer_header_inside(0);
    let next = test_frame(1, [0; 3]);
    let answer = Answer::Coefficients1 {
        mode: AcquisitionMode::FlashAndPc,
        supply_raw: 121,
        state: RecorderState::Recording,
    };
    let mut stream = inside.encode().to_vec();
    stream.extend_from_slice(&answer.encode());
    stream.extend_from_slice(&next.encode());
    for chunk in [1, 7, 30, 153, 400] {
        let mut codec = LemiCodec::default();
        codec.expect(Some(CommandCode::ReadCoefficients1));
        let items = decode_all(&mut codec, &stream, chunk);
        assert_eq!(
            items,
            vec![
                frame_item(&inside),
                Incoming::Answer(answer),
                frame_item(&next)
            ],
            "chunks of {chunk}"
        );
        assert_eq!(codec.stats().skipped_bytes, 0);
    }
}

#[test]
fn a_false_answer_header_is_rejected_and_the_real_answer_still_found() {
    // "3F 30" then not the model "025 ": rejected; the real config answer follows.
    let real = Answer::Config { serial_number: 9 };
    let mut stream = vec![0x3F, 0x30, b'X', b'Y', b'Z', b' ', 1];
    stream.extend_from_slice(&real.encode());
    let mut codec = LemiCodec::default();
    codec.expect(Some(CommandCode::ReadConfig));
    let items = decode_all(&mut codec, &stream, 100);
    assert_eq!(
        items,
        vec![
            Incoming::RejectedAnswer {
                command: CommandCode::ReadConfig,
                error: AnswerError::InvalidField {
                    offset: 2,
                    field: "model \"025 \"",
                    byte: b'X'
                }
            },
            Incoming::Answer(real)
        ]
    );
    assert_eq!(codec.stats().skipped_bytes, 7);
}

#[test]
fn a_truncated_frame_before_the_answer_is_skipped_once_enough_bytes_are_in() {
    // 160 bytes of a frame cut short by "stop" (its first 100 bytes), then the answer.
    let cut = test_frame(3, [0; 3]).encode();
    let answer = Answer::Coefficients2([0.5; 20]);
    let mut stream = cut[..100].to_vec();
    stream.extend_from_slice(&answer.encode());
    let mut codec = LemiCodec::default();
    codec.expect(Some(CommandCode::ReadCoefficients2));
    let items = decode_all(&mut codec, &stream, 10);
    assert_eq!(items, vec![Incoming::Answer(answer)]);
    assert_eq!(codec.stats().skipped_bytes, 100);
}

#[test]
fn discard_counts_what_it_drops() {
    let cut = test_frame(3, [0; 3]).encode();
    let mut codec = LemiCodec::default();
    let mut buf = BytesMut::from(&cut[..40]);
    assert_eq!(codec.decode(&mut buf).expect("never fails"), None);
    assert_eq!(buf.len(), 40, "a tag with too few bytes behind it waits");
    codec.discard(&mut buf);
    assert!(buf.is_empty());
    assert_eq!(codec.stats().skipped_bytes, 40);
}

#[test]
fn commands_are_encoded_as_the_protocol_says() {
    let mut codec = LemiCodec::default();
    let mut out = BytesMut::new();
    codec
        .encode(
            Command::SetDac {
                axis: Axis::Y,
                code: -2,
            },
            &mut out,
        )
        .expect("encoding never fails");
    codec
        .encode(Command::StopAcquisition, &mut out)
        .expect("encoding never fails");
    assert_eq!(&out[..], &[0x3D, 0x3E, 0xFE, 0xFF, 0x3D, 0x38]);
}

proptest! {
    /// Whatever the chunking and wherever noise and the answer fall between frames, every
    /// frame comes out once with its bytes, the answer once, and every byte is accounted for.
    #[test]
    fn frames_noise_and_an_answer_in_any_chunks(
        count in 2u32..8,
        noise in proptest::collection::vec(any::<u8>(), 0..40),
        noise_after in 0usize..8,
        answer_after in 0usize..8,
        chunk in 1usize..300,
    ) {
        let noise_after = noise_after % count as usize;
        let answer_after = answer_after % count as usize;
        // Noise of non-tag bytes, so that it can never complete a frame or an answer.
        let noise: Vec<u8> = noise.into_iter().filter(|b| *b != b'L' && *b != 0x3F).collect();
        let frames: Vec<DataFrame> = (0..count).map(frame_with_answer_header_inside).collect();
        let answer = Answer::Coefficients1 {
            mode: AcquisitionMode::Pc,
            supply_raw: 118,
            state: RecorderState::Recording,
        };
        let mut stream = Vec::new();
        let mut expected = Vec::new();
        for (i, frame) in frames.iter().enumerate() {
            stream.extend_from_slice(&frame.encode());
            expected.push(frame_item(frame));
            if i == noise_after {
                stream.extend_from_slice(&noise);
            }
            if i == answer_after {
                stream.extend_from_slice(&answer.encode());
                expected.push(Incoming::Answer(answer));
            }
        }
        let mut codec = LemiCodec::default();
        codec.expect(Some(CommandCode::ReadCoefficients1));
        let items = decode_all(&mut codec, &stream, chunk);
        // The answer may come out before noise that precedes it: compare frames in order and
        // the answer by count.
        let frames_out: Vec<&Incoming> =
            items.iter().filter(|i| matches!(i, Incoming::Frame { .. })).collect();
        let frames_in: Vec<&Incoming> =
            expected.iter().filter(|i| matches!(i, Incoming::Frame { .. })).collect();
        prop_assert_eq!(frames_out, frames_in);
        prop_assert_eq!(
            items.iter().filter(|i| **i == Incoming::Answer(answer)).count(),
            1
        );
        let stats = codec.stats();
        prop_assert_eq!(stats.frames, u64::from(count));
        prop_assert_eq!(stats.skipped_bytes, noise.len() as u64);
        prop_assert_eq!(
            stats.frames * FRAME_LEN as u64 + stats.skipped_bytes + 6,
            stream.len() as u64
        );
    }
}
