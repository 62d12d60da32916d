//! The LEMI-025 wire protocol and raw recording format, without I/O.
//!
//! - [`frame`]: the 153-byte data frame, every field, encode/decode, physical units.
//! - [`sample`]: the ten 10 Hz readings of a frame with their times.
//! - [`stream`]: [`FrameDecoder`], finding frames in a byte stream and resynchronising.
//! - [`checksum`]: candidate check-byte algorithms and the verification policy.
//! - [`command`], [`answer`]: PC → instrument commands and their answers.
//! - [`lemibin`]: MagPy's raw recording format.
//! - [`card`], [`text`]: the instrument's own compact-flash files and the vendor program's
//!   10 Hz text files.
//! - [`bcd`], [`time`]: BCD bytes and the instrument clock.

pub mod answer;
pub mod bcd;
pub mod card;
pub mod checksum;
pub mod command;
pub mod frame;
pub mod lemibin;
pub mod sample;
pub mod stream;
pub mod text;
pub mod time;

#[cfg(test)]
mod tests;

pub use answer::{
    Answer, AnswerError, GpsPosition, RecorderState, decode_answer, decode_answer_with,
};
pub use checksum::{ChecksumAlgorithm, ChecksumPolicy, MismatchAction};
pub use command::{Command, CommandCode, CommandError, Precondition};
pub use frame::{
    AcquisitionMode, DataFrame, FRAME_LEN, FRAME_TAG, FrameError, GpsStatus, Plausibility,
    READINGS_PER_FRAME,
};
pub use lemibin::{LemiBinError, LemiBinHeader, LemiBinReader, LemiBinRecord, PcTime, RECORD_LEN};
pub use sample::{DEFAULT_TIME_SHIFT, SAMPLE_INTERVAL, Sample};
pub use stream::{DecodeStep, DecoderConfig, DecoderStats, FrameDecoder};
pub use time::{DateOrder, InstrumentTime, TimeError};
