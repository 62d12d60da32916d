//! The LEMI-025 on a byte stream: one 153-byte frame per virtual second while acquisition
//! runs, answers to commands as the protocol sheet describes them. Generic over
//! `AsyncRead + AsyncWrite`, so tests run it on `tokio::io::duplex` and the simulator on a
//! pseudo-terminal.

use std::io;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio_util::sync::CancellationToken;

use super::commands::CommandReader;
use super::state::{FrameSchedule, SimShared};

/// Why a device loop ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeviceExit {
    /// The other end closed the stream (end of file).
    PeerClosed,
    /// A hang-up fault: the port should disappear for this many wall seconds.
    HangUp { seconds: f64 },
    /// Cancelled.
    Shutdown,
}

/// Runs the instrument on `io` until cancelled, the peer closes, or a hang-up fault asks for
/// the port to go away. The instrument's state lives in `shared` and survives the loop.
pub async fn run_device<T: AsyncRead + AsyncWrite>(
    io: T,
    shared: &SimShared,
    cancel: &CancellationToken,
) -> io::Result<DeviceExit> {
    let (mut reader, mut writer) = tokio::io::split(io);
    let mut commands = CommandReader::default();
    let mut schedule = FrameSchedule::default();
    let mut input = [0u8; 1024];
    loop {
        if let Some(seconds) = shared.take_hang_up() {
            return Ok(DeviceExit::HangUp { seconds });
        }
        let frame_at = shared.next_frame_at(&mut schedule);
        let command_timeout = commands.deadline();
        let out = tokio::select! {
            _ = cancel.cancelled() => return Ok(DeviceExit::Shutdown),
            // Loops round to take the hang-up (other faults act on the bytes).
            _ = shared.fault_added() => Vec::new(),
            read = reader.read(&mut input) => {
                let n = read?;
                if n == 0 {
                    return Ok(DeviceExit::PeerClosed);
                }
                shared.receive(&input[..n], &mut commands)
            }
            _ = sleep_until(frame_at) => shared.due_frames(&mut schedule),
            _ = sleep_until(command_timeout) => shared.expire_commands(&mut commands),
        };
        if !out.is_empty() {
            writer.write_all(&out).await?;
            writer.flush().await?;
        }
    }
}

/// Sleeps until `deadline`, or forever without one.
async fn sleep_until(deadline: Option<tokio::time::Instant>) {
    match deadline {
        Some(deadline) => tokio::time::sleep_until(deadline).await,
        None => std::future::pending().await,
    }
}
