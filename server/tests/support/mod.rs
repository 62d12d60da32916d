//! Helpers for the simulator's integration tests: a simulated instrument on
//! `tokio::io::duplex` and a PC-side client that reads its frames and answers.
#![allow(dead_code)] // each test file uses a different part

use std::sync::Arc;
use std::time::Duration;

use chrono::{DateTime, Utc};
use taratura_server::simulator::SimControl;
use taratura_server::simulator::clock::VirtualClock;
use taratura_server::simulator::device::{DeviceExit, run_device};
use taratura_server::simulator::state::SimShared;
use taratura_server::simulator::truth::Truth;
use taratura_shared::protocol::{
    Answer, AnswerError, Command, CommandCode, DataFrame, FRAME_LEN, FRAME_TAG, decode_answer,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt, DuplexStream};
use tokio::task::JoinHandle;
use tokio_util::sync::CancellationToken;

/// 2026-01-01 12:00:00.2 UT.
pub fn start_time() -> DateTime<Utc> {
    DateTime::from_timestamp(1_767_268_800, 200_000_000).expect("valid time")
}

/// A simulated instrument on one end of a duplex stream.
pub struct Bench {
    pub client: Client,
    pub control: SimControl,
    pub cancel: CancellationToken,
    pub device: JoinHandle<std::io::Result<DeviceExit>>,
}

impl Bench {
    /// The default truth, seed 7, 10 frames per second.
    pub fn new() -> Self {
        Self::with_truth(Truth::default())
    }

    pub fn with_truth(truth: Truth) -> Self {
        let clock = VirtualClock::new(start_time(), 10.0);
        let shared = Arc::new(SimShared::new(truth, 7, clock).expect("valid truth"));
        let (pc_end, instrument_end) = tokio::io::duplex(1 << 16);
        let cancel = CancellationToken::new();
        let device = {
            let shared = shared.clone();
            let cancel = cancel.clone();
            tokio::spawn(async move { run_device(instrument_end, &shared, &cancel).await })
        };
        Self {
            client: Client::new(pc_end),
            control: SimControl::new(shared),
            cancel,
            device,
        }
    }
}

/// The PC's side of the line.
pub struct Client {
    stream: DuplexStream,
    pub raw: Vec<u8>,
}

/// Longest wait for expected bytes (tests run with paused time, so this costs nothing).
const WAIT: Duration = Duration::from_secs(30);

impl Client {
    pub fn new(stream: DuplexStream) -> Self {
        Self {
            stream,
            raw: Vec::new(),
        }
    }

    /// Reads more bytes; panics if none come within 30 s.
    pub async fn fill(&mut self) {
        let mut buf = [0u8; 4096];
        let n = tokio::time::timeout(WAIT, self.stream.read(&mut buf))
            .await
            .expect("bytes within 30 s")
            .expect("read");
        assert!(n > 0, "instrument closed the line");
        self.raw.extend_from_slice(&buf[..n]);
    }

    /// Bytes received within `wait` (without blocking beyond it), appended to `raw`.
    pub async fn collect_for(&mut self, wait: Duration) -> usize {
        let before = self.raw.len();
        let deadline = tokio::time::Instant::now() + wait;
        let mut buf = [0u8; 4096];
        while let Ok(read) = tokio::time::timeout_at(deadline, self.stream.read(&mut buf)).await {
            let n = read.expect("read");
            if n == 0 {
                break;
            }
            self.raw.extend_from_slice(&buf[..n]);
        }
        self.raw.len() - before
    }

    /// Discards everything received so far and for `wait` more.
    pub async fn drain(&mut self, wait: Duration) {
        self.collect_for(wait).await;
        self.raw.clear();
    }

    pub async fn send(&mut self, command: Command) {
        self.stream
            .write_all(&command.encode())
            .await
            .expect("write");
    }

    /// The next frame: the next `L025` tag in the received bytes and the 152 bytes after it.
    pub async fn next_frame(&mut self) -> DataFrame {
        loop {
            if let Some(at) = self.raw.windows(4).position(|w| w == FRAME_TAG)
                && self.raw.len() >= at + FRAME_LEN
            {
                let mut bytes = [0u8; FRAME_LEN];
                bytes.copy_from_slice(&self.raw[at..at + FRAME_LEN]);
                self.raw.drain(..at + FRAME_LEN);
                return DataFrame::decode(&bytes).expect("a valid frame");
            }
            self.fill().await;
        }
    }

    /// The first frame whose time mark is at least `seconds` after the start.
    pub async fn frame_after(&mut self, seconds: i64) -> DataFrame {
        let from = start_time().timestamp() + seconds;
        loop {
            let frame = self.next_frame().await;
            if frame.time_mark.to_utc().expect("calendar time").timestamp() >= from {
                return frame;
            }
        }
    }

    /// The answer to `code`, expected at the start of the received bytes.
    pub async fn answer(&mut self, code: CommandCode) -> Answer {
        loop {
            match decode_answer(code, &self.raw) {
                Ok((answer, len)) => {
                    self.raw.drain(..len);
                    return answer;
                }
                Err(AnswerError::Incomplete { .. }) => self.fill().await,
                Err(other) => panic!("bad answer to {code}: {other} in {:02X?}", self.raw),
            }
        }
    }
}

/// Mean variation per axis (nT) of `frames` frames.
pub async fn mean_variation(client: &mut Client, frames: usize) -> [f64; 3] {
    let mut sum = [0.0; 3];
    for _ in 0..frames {
        let frame = client.next_frame().await;
        for reading in frame.variations_nt() {
            for a in 0..3 {
                sum[a] += reading[a];
            }
        }
    }
    sum.map(|s| s / (frames * 10) as f64)
}
