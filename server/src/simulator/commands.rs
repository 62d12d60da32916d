//! Splitting the bytes the PC sends into commands, the way a firmware parser would: bytes
//! before a `0x3D` are skipped, an unknown code skips its `0x3D`, a malformed command (bad BCD
//! time, bad mode) is dropped whole, and a command left incomplete for [`INCOMPLETE_TIMEOUT`]
//! loses its first byte so that the parser can find the next command.

use serde::{Deserialize, Serialize};
use taratura_shared::protocol::command::COMMAND_START;
use taratura_shared::protocol::{Command, CommandCode, CommandError};
use tokio::time::{Duration, Instant};

/// How long an incomplete command may wait for its remaining bytes (at 57600 baud the longest
/// command, 84 bytes, takes 15 ms).
pub const INCOMPLETE_TIMEOUT: Duration = Duration::from_millis(500);

/// What the parser has thrown away.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReaderCounters {
    /// Bytes that were not part of any command.
    pub skipped_bytes: u64,
    /// Complete commands with an invalid payload (dropped).
    pub malformed_commands: u64,
    /// Incomplete commands abandoned after the timeout.
    pub timed_out_commands: u64,
}

/// The command parser of one connection.
#[derive(Debug, Clone, Default)]
pub struct CommandReader {
    buffer: Vec<u8>,
    incomplete_since: Option<Instant>,
    counters: ReaderCounters,
}

impl CommandReader {
    /// Adds received bytes (at `now`) and returns the complete commands now available.
    pub fn push(&mut self, bytes: &[u8], now: Instant) -> Vec<Command> {
        self.buffer.extend_from_slice(bytes);
        self.parse(now)
    }

    /// When an incomplete command times out, if one is waiting.
    pub fn deadline(&self) -> Option<Instant> {
        self.incomplete_since
            .map(|since| since + INCOMPLETE_TIMEOUT)
    }

    /// Abandons an incomplete command that has waited too long; returns commands found in
    /// the bytes after it.
    pub fn expire(&mut self, now: Instant) -> Vec<Command> {
        match self.deadline() {
            Some(deadline) if now >= deadline => {
                self.incomplete_since = None;
                if !self.buffer.is_empty() {
                    self.buffer.remove(0);
                    self.counters.skipped_bytes += 1;
                    self.counters.timed_out_commands += 1;
                }
                self.parse(now)
            }
            _ => Vec::new(),
        }
    }

    /// Throws away a partly received command (the line was cut).
    pub fn clear(&mut self) {
        self.counters.skipped_bytes += self.buffer.len() as u64;
        self.buffer.clear();
        self.incomplete_since = None;
    }

    /// Counters so far.
    pub fn counters(&self) -> ReaderCounters {
        self.counters
    }

    fn parse(&mut self, now: Instant) -> Vec<Command> {
        let mut commands = Vec::new();
        loop {
            if self.buffer.is_empty() {
                self.incomplete_since = None;
                break;
            }
            match Command::decode(&self.buffer) {
                Ok((command, len)) => {
                    self.buffer.drain(..len);
                    self.incomplete_since = None;
                    commands.push(command);
                }
                Err(CommandError::Incomplete { .. } | CommandError::Empty) => {
                    self.incomplete_since.get_or_insert(now);
                    break;
                }
                Err(CommandError::WrongLeadingByte { .. }) => {
                    let skip = self
                        .buffer
                        .iter()
                        .position(|&byte| byte == COMMAND_START)
                        .unwrap_or(self.buffer.len());
                    self.skip(skip);
                }
                Err(CommandError::UnknownCode { .. }) => self.skip(1),
                Err(CommandError::Time { .. } | CommandError::BadMode(_)) => {
                    // The code is known (decode got past it): drop the whole command.
                    let len = self
                        .buffer
                        .get(1)
                        .and_then(|&code| CommandCode::from_byte(code))
                        .map_or(1, CommandCode::request_len)
                        .min(self.buffer.len());
                    self.buffer.drain(..len);
                    self.counters.malformed_commands += 1;
                    self.incomplete_since = None;
                }
            }
        }
        commands
    }

    fn skip(&mut self, bytes: usize) {
        self.buffer.drain(..bytes);
        self.counters.skipped_bytes += bytes as u64;
        self.incomplete_since = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use taratura_shared::Axis;

    #[test]
    fn commands_split_across_pushes_and_after_garbage() {
        let now = Instant::now();
        let mut reader = CommandReader::default();
        let mut bytes = vec![0x00, 0x4C, 0x99];
        bytes.extend(
            Command::SetDac {
                axis: Axis::Z,
                code: -1700,
            }
            .encode(),
        );
        bytes.extend(Command::ReadCoefficients2.encode());
        let write = Command::SetCoefficients2([1.5; 20]).encode();
        bytes.extend(&write[..10]);
        let got = reader.push(&bytes, now);
        assert_eq!(
            got,
            vec![
                Command::SetDac {
                    axis: Axis::Z,
                    code: -1700
                },
                Command::ReadCoefficients2
            ]
        );
        assert_eq!(reader.counters().skipped_bytes, 3);
        assert!(reader.deadline().is_some());
        let got = reader.push(&write[10..], now);
        assert_eq!(got, vec![Command::SetCoefficients2([1.5; 20])]);
        assert_eq!(reader.deadline(), None);
    }

    #[test]
    fn unknown_codes_and_malformed_commands_are_skipped() {
        let now = Instant::now();
        let mut reader = CommandReader::default();
        // 3D 20: no such code. 3D 33 00 07: mode 7 is invalid. Then a valid start.
        let mut bytes = vec![0x3D, 0x20, 0x3D, 0x33, 0x00, 0x07];
        bytes.extend(Command::StartAcquisition.encode());
        assert_eq!(reader.push(&bytes, now), vec![Command::StartAcquisition]);
        let counters = reader.counters();
        assert_eq!(counters.skipped_bytes, 2); // 3D, then 20 as a wrong leading byte
        assert_eq!(counters.malformed_commands, 1);
    }

    #[test]
    fn clear_drops_a_partial_command() {
        let now = Instant::now();
        let mut reader = CommandReader::default();
        assert!(reader.push(&[0x3D, 0x3D, 0x10], now).is_empty());
        reader.clear();
        assert_eq!(reader.deadline(), None);
        assert_eq!(reader.counters().skipped_bytes, 3);
        // The next command is read from scratch (without the clear, 3D 3D 10 3D would have
        // been taken for "set DAC X to 0x3D10").
        assert_eq!(
            reader.push(&Command::StartAcquisition.encode(), now),
            vec![Command::StartAcquisition]
        );
    }

    #[test]
    fn a_stale_incomplete_command_times_out() {
        let now = Instant::now();
        let mut reader = CommandReader::default();
        // A lone "3D 35" (set coefficients 2 needs 84 bytes) then a stop command.
        assert!(reader.push(&[0x3D, 0x35], now).is_empty());
        assert!(
            reader
                .push(&Command::StopAcquisition.encode(), now)
                .is_empty()
        );
        assert!(reader.expire(now + Duration::from_millis(100)).is_empty());
        let later = now + INCOMPLETE_TIMEOUT;
        // Dropping 3D leaves 35 3D 38: 35 is skipped, then the stop.
        assert_eq!(reader.expire(later), vec![Command::StopAcquisition]);
        assert_eq!(reader.counters().timed_out_commands, 1);
        assert_eq!(reader.deadline(), None);
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;
        use taratura_shared::protocol::{AcquisitionMode, InstrumentTime};

        fn command() -> impl Strategy<Value = Command> {
            let axis = prop_oneof![Just(Axis::X), Just(Axis::Y), Just(Axis::Z)];
            let mode = prop_oneof![
                Just(AcquisitionMode::Flash),
                Just(AcquisitionMode::Pc),
                Just(AcquisitionMode::FlashAndPc)
            ];
            let time = (0u8..100, 1u8..13, 1u8..29, 0u8..24, 0u8..60, 0u8..60).prop_map(
                |(y, mo, d, h, mi, s)| InstrumentTime::new(y, mo, d, h, mi, s).expect("valid"),
            );
            let block = proptest::array::uniform20(-1e6f32..1e6f32);
            prop_oneof![
                (axis, any::<i16>()).prop_map(|(axis, code)| Command::SetDac { axis, code }),
                Just(Command::ReadConfig),
                Just(Command::ReadTime),
                time.prop_map(Command::SetTime),
                mode.prop_map(Command::SetAcquisitionMode),
                Just(Command::ReadCoefficients1),
                block.prop_map(Command::SetCoefficients2),
                Just(Command::ReadCoefficients2),
                Just(Command::ReadGps),
                Just(Command::StopAcquisition),
                Just(Command::StartAcquisition),
                Just(Command::CheckFlash),
            ]
        }

        /// Line noise that cannot start a command.
        fn garbage() -> impl Strategy<Value = Vec<u8>> {
            proptest::collection::vec(any::<u8>().prop_filter("not 0x3D", |b| *b != 0x3D), 0..8)
        }

        proptest! {
            #[test]
            fn commands_survive_garbage_and_any_chunking(
                items in proptest::collection::vec((garbage(), command()), 0..12),
                chunk in 1usize..40,
            ) {
                let mut bytes = Vec::new();
                let mut noise = 0;
                for (junk, command) in &items {
                    noise += junk.len();
                    bytes.extend(junk);
                    bytes.extend(command.encode());
                }
                let now = Instant::now();
                let mut reader = CommandReader::default();
                let mut got = Vec::new();
                for piece in bytes.chunks(chunk) {
                    got.extend(reader.push(piece, now));
                }
                let expected: Vec<Command> = items.iter().map(|(_, c)| *c).collect();
                prop_assert_eq!(got, expected);
                prop_assert_eq!(reader.counters().skipped_bytes, noise as u64);
                prop_assert_eq!(reader.deadline(), None);
            }

            #[test]
            fn arbitrary_bytes_never_panic_and_drain_with_timeouts(
                bytes in proptest::collection::vec(any::<u8>(), 0..300),
            ) {
                let now = Instant::now();
                let mut reader = CommandReader::default();
                reader.push(&bytes, now);
                let mut later = now;
                for _ in 0..=bytes.len() {
                    if reader.deadline().is_none() {
                        break;
                    }
                    later += INCOMPLETE_TIMEOUT;
                    reader.expire(later);
                }
                // Everything was either a command or thrown away: nothing waits forever.
                prop_assert_eq!(reader.deadline(), None);
                prop_assert!(reader.counters().skipped_bytes <= bytes.len() as u64);
            }
        }
    }
}
