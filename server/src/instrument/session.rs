//! One session over an open serial line: reads the stream, publishes frames, runs queued
//! commands one at a time, until the line fails or closes.
//!
//! Everything happens in one task, so a command and the stream never race: while a command
//! waits for its answer, the frames that arrive meanwhile are still decoded and published.

use bytes::BytesMut;
use taratura_shared::protocol::{Answer, AnswerError, Command, CommandCode};
use thiserror::Error;
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, ReadHalf, WriteHalf};
use tokio::sync::mpsc;
use tokio::time::Instant;
use tokio_util::codec::{Decoder, Encoder};

use super::codec::{Incoming, LemiCodec};
use super::config::SessionConfig;
use super::error::InstrumentError;
use super::handle::Request;
use super::publish::Published;

/// Read buffer: many frames' worth, so reads rarely need to reserve (and never allocate once
/// the buffer has been drained).
const READ_BUFFER: usize = 8 * 1024;

/// Why a session ended.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SessionEnd {
    /// The other end closed the line.
    #[error("the port was closed (end of file)")]
    Eof,
    /// Reading failed (device unplugged, pty hung up...).
    #[error("reading from the port failed: {0}")]
    ReadFailed(String),
    /// Writing a command failed.
    #[error("writing to the port failed: {0}")]
    WriteFailed(String),
    /// Nobody can send commands or watch any more: the driver is shutting down.
    #[error("every handle to the driver was dropped")]
    HandlesDropped,
}

/// What the stream delivered, once frames have been published.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Event {
    Frame,
    Answer(Answer),
    Rejected(CommandCode, AnswerError),
}

/// The state of a running session.
pub(super) struct Session<'a, T> {
    reader: ReadHalf<T>,
    writer: WriteHalf<T>,
    pub(super) buf: BytesMut,
    pub(super) codec: &'a mut LemiCodec,
    pub(super) published: &'a Published,
    pub(super) config: &'a SessionConfig,
    /// When the last byte arrived (or the session started).
    pub(super) last_byte_at: Instant,
    /// Set when the line failed during a command: the session ends after replying.
    pub(super) failure: Option<SessionEnd>,
    /// A command found acquisition running when it should have been stopped, and stopped
    /// it: the command must start it again afterwards.
    pub(super) stopped_during_command: bool,
}

/// Runs a session over `io` until it fails, closes, or every handle is dropped. The codec is
/// the caller's so that frame statistics run on across reconnections.
pub(crate) async fn run_session<T>(
    io: T,
    codec: &mut LemiCodec,
    published: &Published,
    requests: &mut mpsc::Receiver<Request>,
    config: &SessionConfig,
) -> SessionEnd
where
    T: AsyncRead + AsyncWrite + Unpin + Send,
{
    let (reader, writer) = tokio::io::split(io);
    codec.expect(None);
    let mut session = Session {
        reader,
        writer,
        buf: BytesMut::with_capacity(READ_BUFFER),
        codec,
        published,
        config,
        last_byte_at: Instant::now(),
        failure: None,
        stopped_during_command: false,
    };
    let end = session.serve(requests).await;
    // A frame cut short by the end of the line is counted as skipped.
    session.codec.discard(&mut session.buf);
    session.codec.expect(None);
    published.set_counters(&session.codec.stats());
    end
}

impl<T> Session<'_, T>
where
    T: AsyncRead + AsyncWrite + Unpin + Send,
{
    async fn serve(&mut self, requests: &mut mpsc::Receiver<Request>) -> SessionEnd {
        loop {
            let silence_deadline = self
                .published
                .recording()
                .then(|| self.last_byte_at + self.config.silence_timeout);
            tokio::select! {
                request = requests.recv() => {
                    let Some(request) = request else {
                        return SessionEnd::HandlesDropped;
                    };
                    let result = self.execute(request.command, request.issued_at).await;
                    // The caller may have given up waiting: nothing to do then.
                    let _ = request.reply.send(result);
                    if let Some(end) = self.failure.take() {
                        return end;
                    }
                }
                event = self.next_event(silence_deadline) => match event {
                    Err(end) => return end,
                    Ok(None) => self.published.silent(&format!(
                        "no data from the instrument on {} for {} s while recording \
                         (port still open: cable, power, or acquisition stopped at the instrument?)",
                        self.published.port(),
                        self.config.silence_timeout.as_secs_f64()
                    )),
                    // Frames are published already; a stray answer means nothing here.
                    Ok(Some(_)) => {}
                },
            }
        }
    }

    /// The next frame or answer, reading as needed until `deadline` (`Ok(None)` then).
    /// Frames are published before this returns. Cancel-safe: bytes read stay buffered.
    pub(super) async fn next_event(
        &mut self,
        deadline: Option<Instant>,
    ) -> Result<Option<Event>, SessionEnd> {
        loop {
            let decoded = self
                .codec
                .decode(&mut self.buf)
                .map_err(|error| SessionEnd::ReadFailed(error.to_string()))?;
            if let Some(item) = decoded {
                return Ok(Some(self.handle(item)));
            }
            if self.buf.capacity() - self.buf.len() < READ_BUFFER / 4 {
                self.buf.reserve(READ_BUFFER);
            }
            let read = self.reader.read_buf(&mut self.buf);
            let result = match deadline {
                Some(deadline) => match tokio::time::timeout_at(deadline, read).await {
                    Ok(result) => result,
                    Err(_elapsed) => return Ok(None),
                },
                None => read.await,
            };
            match result {
                Ok(0) => return Err(SessionEnd::Eof),
                Ok(_) => self.last_byte_at = Instant::now(),
                Err(error) => return Err(SessionEnd::ReadFailed(error.to_string())),
            }
        }
    }

    /// [`Self::next_event`] for commands: a failed line becomes [`InstrumentError::LinkLost`]
    /// and is remembered so that the session ends once the command has replied.
    pub(super) async fn event(
        &mut self,
        deadline: Option<Instant>,
    ) -> Result<Option<Event>, InstrumentError> {
        match self.next_event(deadline).await {
            Ok(event) => Ok(event),
            Err(end) => Err(self.fail(end)),
        }
    }

    /// Sends one command.
    pub(super) async fn send(&mut self, command: Command) -> Result<(), InstrumentError> {
        let mut bytes = BytesMut::with_capacity(command.code().request_len());
        self.codec
            .encode(command, &mut bytes)
            .map_err(|error| self.fail(SessionEnd::WriteFailed(error.to_string())))?;
        let written = async {
            self.writer.write_all(&bytes).await?;
            self.writer.flush().await
        }
        .await;
        written.map_err(|error| self.fail(SessionEnd::WriteFailed(error.to_string())))
    }

    fn fail(&mut self, end: SessionEnd) -> InstrumentError {
        self.codec.expect(None);
        let reason = end.to_string();
        self.failure.get_or_insert(end);
        InstrumentError::LinkLost { reason }
    }

    fn handle(&mut self, item: Incoming) -> Event {
        match item {
            Incoming::Frame { raw, frame } => {
                self.published.frame(raw, frame, self.codec.stats());
                Event::Frame
            }
            Incoming::Answer(answer) => Event::Answer(answer),
            Incoming::RejectedAnswer { command, error } => Event::Rejected(command, error),
        }
    }

    /// Frames decoded so far.
    pub(super) fn frames_received(&self) -> u64 {
        self.codec.stats().frames
    }
}
