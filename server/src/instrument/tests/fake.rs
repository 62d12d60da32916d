//! A small scripted LEMI-025 for tests: streams frames once a second while recording and
//! answers commands, honouring the firmware's rules (commands sent in the wrong state are
//! ignored, as the instrument does). Every command it decodes is reported with its bytes.

use std::time::Duration;

use taratura_shared::protocol::{
    AcquisitionMode, Answer, Command, CommandCode, CommandError, Precondition, RecorderState,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt, DuplexStream};
use tokio::sync::mpsc;
use tokio::time::MissedTickBehavior;

use super::support::{test_frame, wait_status};
use crate::instrument::{InstrumentHandle, SessionConfig, spawn_on_io};

/// How the fake behaves.
#[derive(Debug, Clone)]
pub struct FakeConfig {
    pub recording: bool,
    pub coefficients: [f32; 20],
    pub dac: [i16; 3],
    pub serial_number: u8,
    /// Commands it receives but never answers.
    pub mute: Vec<CommandCode>,
    /// Commands it stops answering once it has stored a "set coefficients 2" (a link that
    /// fails right after the write).
    pub mute_after_write: Vec<CommandCode>,
    /// Whether a "set coefficients 2" has been stored.
    pub written: bool,
    /// After answering the first "read coefficients 2", holds this value at this position
    /// (someone changed it from the instrument's own menu).
    pub change_after_first_read: Option<(usize, f32)>,
    /// Stores this value at this position instead of what "set coefficients 2" sent.
    pub alter_written: Option<(usize, f32)>,
    /// When the first frame is sent (while recording).
    pub first_frame_after: Duration,
}

impl Default for FakeConfig {
    fn default() -> Self {
        Self {
            recording: true,
            coefficients: std::array::from_fn(|i| 1.5 + i as f32),
            dac: [1200, -340, 25_000],
            serial_number: 42,
            mute: Vec::new(),
            mute_after_write: Vec::new(),
            change_after_first_read: None,
            written: false,
            alter_written: None,
            first_frame_after: Duration::ZERO,
        }
    }
}

/// A command as the fake saw it.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    pub command: Command,
    pub bytes: Vec<u8>,
    /// Whether the fake was recording when it arrived.
    pub while_recording: bool,
}

/// The driver on one end of a duplex, the fake on the other; waits for the first frame when
/// the fake records.
pub async fn connect(config: FakeConfig) -> (InstrumentHandle, mpsc::UnboundedReceiver<Received>) {
    let (fake_end, driver_end) = tokio::io::duplex(8192);
    let recording = config.recording;
    let received = spawn_fake(fake_end, config);
    let handle = spawn_on_io(driver_end, "fake", SessionConfig::default());
    if recording {
        let mut status = handle.status_changes();
        wait_status(&mut status, Duration::from_secs(30), "recording", |s| {
            s.recording
        })
        .await;
    }
    (handle, received)
}

/// Starts the fake on its end of a duplex; returns the stream of commands it decodes.
pub fn spawn_fake(io: DuplexStream, config: FakeConfig) -> mpsc::UnboundedReceiver<Received> {
    let (seen, received) = mpsc::unbounded_channel();
    tokio::spawn(run(io, config, seen));
    received
}

async fn run(mut io: DuplexStream, mut config: FakeConfig, seen: mpsc::UnboundedSender<Received>) {
    let first = tokio::time::Instant::now() + config.first_frame_after;
    let mut ticker = tokio::time::interval_at(first, Duration::from_secs(1));
    ticker.set_missed_tick_behavior(MissedTickBehavior::Delay);
    let mut frame_number = 0;
    let mut input = Vec::new();
    let mut chunk = [0u8; 256];
    loop {
        tokio::select! {
            _ = ticker.tick() => {
                if config.recording {
                    let frame = test_frame(frame_number, config.dac).encode();
                    frame_number += 1;
                    if io.write_all(&frame).await.is_err() {
                        return;
                    }
                }
            }
            read = io.read(&mut chunk) => {
                let Ok(n @ 1..) = read else { return };
                input.extend_from_slice(&chunk[..n]);
                loop {
                    match Command::decode(&input) {
                        Ok((command, len)) => {
                            let bytes: Vec<u8> = input.drain(..len).collect();
                            let _ = seen.send(Received {
                                command,
                                bytes,
                                while_recording: config.recording,
                            });
                            if let Some(answer) = obey(&mut config, command) {
                                if io.write_all(&answer.encode()).await.is_err() {
                                    return;
                                }
                                if command == Command::StartAcquisition {
                                    // The first frame comes a second after the start.
                                    ticker.reset();
                                }
                            }
                        }
                        Err(CommandError::Incomplete { .. } | CommandError::Empty) => break,
                        Err(_) => {
                            input.remove(0);
                        }
                    }
                }
            }
        }
    }
}

/// Applies a command like the firmware; the answer to send, if any.
fn obey(config: &mut FakeConfig, command: Command) -> Option<Answer> {
    let code = command.code();
    let allowed = match code.precondition() {
        Precondition::Recording => config.recording,
        Precondition::Stopped => !config.recording,
    };
    if !allowed
        || config.mute.contains(&code)
        || (config.written && config.mute_after_write.contains(&code))
    {
        return None;
    }
    match command {
        Command::SetDac { axis, code } => {
            config.dac[axis.index()] = code;
            None
        }
        Command::StopAcquisition => {
            config.recording = false;
            None
        }
        Command::StartAcquisition => {
            config.recording = true;
            Some(Answer::Started)
        }
        Command::ReadCoefficients2 => {
            let answer = Answer::Coefficients2(config.coefficients);
            if let Some((index, value)) = config.change_after_first_read.take() {
                config.coefficients[index] = value;
            }
            Some(answer)
        }
        Command::SetCoefficients2(mut block) => {
            if let Some((index, value)) = config.alter_written {
                block[index] = value;
            }
            config.coefficients = block;
            config.written = true;
            Some(Answer::Coefficients2Set)
        }
        Command::ReadConfig => Some(Answer::Config {
            serial_number: config.serial_number,
        }),
        Command::SetTime(time) => Some(Answer::TimeSet(time)),
        Command::ReadCoefficients1 => Some(Answer::Coefficients1 {
            mode: AcquisitionMode::Pc,
            supply_raw: 124,
            state: RecorderState::Recording,
        }),
        Command::SetAcquisitionMode(mode) => Some(Answer::AcquisitionModeSet(mode)),
        Command::ReadTime | Command::ReadGps | Command::CheckFlash => None,
    }
}
