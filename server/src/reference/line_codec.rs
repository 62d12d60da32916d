//! Splitting a serial byte stream into text lines without ever giving up on it.
//!
//! `tokio_util`'s `LinesCodec` errors on an over-long line or on bytes that are not UTF-8, and
//! a `FramedRead` ends after an error; a noisy serial line must instead keep going. This codec
//! ends a line at `\n` or `\r` (so CR, LF and CR LF all work), skips empty lines, reads text
//! lossily, and reports an over-long line once, dropping its bytes up to the next line end.

use bytes::BytesMut;
use tokio_util::codec::Decoder;

/// One item of the stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReceivedLine {
    /// A non-empty line, without its line end; bytes that are not UTF-8 become U+FFFD.
    Line(String),
    /// A line longer than the limit, dropped.
    TooLong {
        /// Bytes dropped before the decision (at least the limit).
        dropped: usize,
    },
}

/// A line codec with a length limit that never fails.
#[derive(Debug, Clone)]
pub struct BoundedLineCodec {
    max_len: usize,
    /// Inside an over-long line: drop bytes up to the next line end.
    discarding: bool,
}

impl BoundedLineCodec {
    /// Lines of at most `max_len` bytes (line end excluded).
    pub fn new(max_len: usize) -> Self {
        Self {
            max_len,
            discarding: false,
        }
    }
}

fn is_line_end(byte: &u8) -> bool {
    matches!(byte, b'\n' | b'\r')
}

impl Decoder for BoundedLineCodec {
    type Item = ReceivedLine;
    type Error = std::io::Error;

    fn decode(&mut self, buf: &mut BytesMut) -> Result<Option<ReceivedLine>, std::io::Error> {
        loop {
            if self.discarding {
                match buf.iter().position(is_line_end) {
                    Some(end) => {
                        let _ = buf.split_to(end + 1);
                        self.discarding = false;
                    }
                    None => {
                        buf.clear();
                        return Ok(None);
                    }
                }
            }
            match buf.iter().position(is_line_end) {
                Some(0) => {
                    // An empty line, or the `\n` of a CR LF.
                    let _ = buf.split_to(1);
                }
                Some(end) if end <= self.max_len => {
                    let line = buf.split_to(end + 1);
                    let text = String::from_utf8_lossy(&line[..end]).into_owned();
                    return Ok(Some(ReceivedLine::Line(text)));
                }
                Some(end) => {
                    let _ = buf.split_to(end + 1);
                    return Ok(Some(ReceivedLine::TooLong { dropped: end }));
                }
                None if buf.len() > self.max_len => {
                    let dropped = buf.len();
                    buf.clear();
                    self.discarding = true;
                    return Ok(Some(ReceivedLine::TooLong { dropped }));
                }
                None => return Ok(None),
            }
        }
    }

    fn decode_eof(&mut self, buf: &mut BytesMut) -> Result<Option<ReceivedLine>, std::io::Error> {
        if let Some(line) = self.decode(buf)? {
            return Ok(Some(line));
        }
        // A last line without its line end.
        if buf.is_empty() || self.discarding {
            buf.clear();
            return Ok(None);
        }
        let line = buf.split();
        Ok(Some(ReceivedLine::Line(
            String::from_utf8_lossy(&line).into_owned(),
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode_all(codec: &mut BoundedLineCodec, chunks: &[&[u8]]) -> Vec<ReceivedLine> {
        let mut buf = BytesMut::new();
        let mut out = Vec::new();
        for chunk in chunks {
            buf.extend_from_slice(chunk);
            while let Some(line) = codec.decode(&mut buf).expect("never fails") {
                out.push(line);
            }
        }
        while let Some(line) = codec.decode_eof(&mut buf).expect("never fails") {
            out.push(line);
        }
        out
    }

    fn line(text: &str) -> ReceivedLine {
        ReceivedLine::Line(text.into())
    }

    #[test]
    fn cr_lf_and_crlf_end_lines_split_anywhere() {
        let mut codec = BoundedLineCodec::new(64);
        let lines = decode_all(
            &mut codec,
            &[
                b"120000.0 47",
                b"513.27 99\r",
                b"\n120001.0 47513.30 99\n\n",
                b"a\rb",
            ],
        );
        assert_eq!(
            lines,
            [
                line("120000.0 47513.27 99"),
                line("120001.0 47513.30 99"),
                line("a"),
                line("b")
            ]
        );
    }

    #[test]
    fn an_overlong_line_is_reported_once_and_the_next_line_survives() {
        let mut codec = BoundedLineCodec::new(8);
        let lines = decode_all(
            &mut codec,
            &[
                b"12345678\n",
                b"0123456789",
                b"abcdef",
                b"ghij\nok\n",
                b"123456789\n",
            ],
        );
        assert_eq!(
            lines,
            [
                line("12345678"),
                ReceivedLine::TooLong { dropped: 10 },
                line("ok"),
                ReceivedLine::TooLong { dropped: 9 },
            ]
        );
    }

    #[test]
    fn bytes_that_are_not_utf8_are_replaced() {
        let mut codec = BoundedLineCodec::new(64);
        let lines = decode_all(&mut codec, &[b"12\xff34\n"]);
        assert_eq!(lines, [line("12\u{fffd}34")]);
    }
}
