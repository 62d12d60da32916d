//! The serial line as a `tokio_util` codec: data frames and answers in, commands out.
//!
//! Frames are found by the shared [`FrameDecoder`], which resynchronises over anything that is
//! not a believable frame and counts what it skipped. Answers have no length prefix and no
//! tag beyond `3F code`, so they can only be recognised when the session says which command
//! it is waiting for ([`LemiCodec::expect`]); otherwise `3F` bytes are line noise like any
//! other and are skipped by the frame decoder.
//!
//! An expected answer is taken where `3F code` starts, provided no frame spans that position
//! (`3F` and any code byte can occur inside a frame's float payload). Only "read coefficients
//! 1" (0x34) is answered while frames stream; for the other commands the stream is stopped
//! first, so the answer is alone on the line.

use bytes::{Buf, BytesMut};
use taratura_shared::protocol::{
    Answer, AnswerError, ChecksumPolicy, Command, CommandCode, DataFrame, DateOrder, DecoderConfig,
    DecoderStats, FRAME_LEN, FrameDecoder, MismatchAction, decode_answer_with,
};
use tokio_util::codec::{Decoder, Encoder};

/// What the codec found on the line.
// A frame is kept inline: boxing it would allocate for every frame.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Incoming {
    /// A data frame with its 153 bytes exactly as received.
    Frame {
        raw: [u8; FRAME_LEN],
        frame: DataFrame,
    },
    /// The answer to the command that was expected (expecting is cleared).
    Answer(Answer),
    /// `3F code` of the expected answer, but what follows is not a valid answer. One byte was
    /// skipped (counted) and the search goes on: the real answer may still follow.
    RejectedAnswer {
        command: CommandCode,
        error: AnswerError,
    },
}

/// Decoder of frames and expected answers, encoder of commands.
#[derive(Debug, Clone)]
pub struct LemiCodec {
    frames: FrameDecoder,
    date_order: DateOrder,
    expecting: Option<CommandCode>,
}

impl Default for LemiCodec {
    fn default() -> Self {
        Self::new(DecoderConfig::default(), DateOrder::default())
    }
}

impl LemiCodec {
    /// A codec with these frame-decoding settings and this order of the time-answer bytes.
    pub fn new(decoder: DecoderConfig, date_order: DateOrder) -> Self {
        Self {
            frames: FrameDecoder::new(decoder),
            date_order,
            expecting: None,
        }
    }

    /// Waits for the answer to `code` from now on (`None`: no answer expected). Commands that
    /// have no answer (stop, set DAC) are ignored.
    pub fn expect(&mut self, code: Option<CommandCode>) {
        self.expecting = code.filter(|code| code.expects_answer());
    }

    /// The command whose answer is awaited.
    pub fn expecting(&self) -> Option<CommandCode> {
        self.expecting
    }

    /// Frame statistics since the codec was created (across reconnections if reused).
    pub fn stats(&self) -> DecoderStats {
        self.frames.stats()
    }

    /// Drops bytes that can no longer become a frame or answer (the stream stopped mid-frame):
    /// they count as skipped.
    pub fn discard(&mut self, buf: &mut BytesMut) {
        self.frames.end_of_input(buf.len());
        buf.clear();
    }

    /// Position of the first `3F code` of the expected answer in `buf` (a lone `3F` at the end
    /// counts: its code byte is still to come).
    fn answer_start(&self, code: CommandCode, buf: &[u8]) -> Option<usize> {
        buf.iter().enumerate().position(|(at, &byte)| {
            byte == taratura_shared::protocol::command::ANSWER_START && {
                let header = &buf[at..buf.len().min(at + 2)];
                // The shared decoder knows which code bytes answer `code` (read config has
                // two): a header it accepts is Incomplete (or complete for 2-byte answers).
                matches!(
                    decode_answer_with(code, header, self.date_order),
                    Ok(_) | Err(AnswerError::Incomplete { .. })
                )
            }
        })
    }

    /// Whether the frame decoder would deliver these 153 bytes as a frame.
    fn accepts(&self, candidate: &[u8; FRAME_LEN]) -> bool {
        let config = self.frames.config();
        if DataFrame::decode_with(candidate, &config.plausibility).is_err() {
            return false;
        }
        match config.checksum {
            ChecksumPolicy::Ignore => true,
            ChecksumPolicy::Verify(algorithm) => {
                algorithm.matches(candidate) || config.on_checksum_mismatch == MismatchAction::Keep
            }
        }
    }

    /// Runs the frame decoder over `buf[..limit]`; takes the consumed bytes off `buf`.
    fn decode_frames(&mut self, buf: &mut BytesMut, limit: usize) -> Option<Incoming> {
        let step = self.frames.decode_slice(&buf[..limit]);
        let found = step.frame.map(|frame| {
            let mut raw = [0u8; FRAME_LEN];
            raw.copy_from_slice(&buf[step.consumed - FRAME_LEN..step.consumed]);
            Incoming::Frame { raw, frame }
        });
        buf.advance(step.consumed);
        found
    }

    /// Skips one byte that starts neither a frame nor the answer.
    fn skip_one(&mut self, buf: &mut BytesMut) {
        self.frames.end_of_input(1);
        buf.advance(1);
    }
}

impl Decoder for LemiCodec {
    type Item = Incoming;
    type Error = std::io::Error;

    fn decode(&mut self, buf: &mut BytesMut) -> Result<Option<Incoming>, std::io::Error> {
        loop {
            let Some(code) = self.expecting else {
                return Ok(self.decode_frames(buf, buf.len()));
            };
            let Some(at) = self.answer_start(code, buf) else {
                return Ok(self.decode_frames(buf, buf.len()));
            };
            if at == 0 {
                return Ok(match decode_answer_with(code, buf, self.date_order) {
                    Ok((answer, len)) => {
                        buf.advance(len);
                        self.expecting = None;
                        Some(Incoming::Answer(answer))
                    }
                    Err(AnswerError::Incomplete { .. }) => None,
                    Err(error) => {
                        self.skip_one(buf);
                        Some(Incoming::RejectedAnswer {
                            command: code,
                            error,
                        })
                    }
                });
            }
            // Bytes before the answer's start: frames or noise, but no further than `at`...
            let before = buf.len();
            if let Some(frame) = self.decode_frames(buf, at) {
                return Ok(Some(frame));
            }
            if buf.len() < before {
                continue;
            }
            // ...unless a frame starts at 0 and runs past `at` (the `3F code` is its payload).
            let Some(candidate) = buf
                .get(..FRAME_LEN)
                .and_then(|bytes| <&[u8; FRAME_LEN]>::try_from(bytes).ok())
            else {
                return Ok(None);
            };
            if self.accepts(candidate) {
                return Ok(self.decode_frames(buf, FRAME_LEN));
            }
            self.skip_one(buf);
        }
    }

    fn decode_eof(&mut self, buf: &mut BytesMut) -> Result<Option<Incoming>, std::io::Error> {
        if let Some(item) = self.decode(buf)? {
            return Ok(Some(item));
        }
        // A truncated last frame or answer: counted as skipped, not an error.
        self.discard(buf);
        Ok(None)
    }
}

impl Encoder<Command> for LemiCodec {
    type Error = std::io::Error;

    fn encode(&mut self, command: Command, dst: &mut BytesMut) -> Result<(), std::io::Error> {
        dst.extend_from_slice(&command.encode_with(self.date_order));
        Ok(())
    }
}
