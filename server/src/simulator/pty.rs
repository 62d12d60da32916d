//! Pseudo-terminals that behave like a serial port with an instrument at the far end.
//!
//! - [`Pty::open`]: `openpty`, the slave put in raw mode (`cfmakeraw`) at the port's speed so
//!   that no byte is cooked or echoed, our slave descriptor closed again (the PC opens the
//!   slave by name, [`Pty::device`]), the master made non-blocking.
//! - [`PtyPort`]: the master as `AsyncRead + AsyncWrite` for the device loops, with a real
//!   line's behaviour: while no PC has the slave open (a read on the master returns `EIO`)
//!   everything sent is lost, and so are bytes the PC does not read fast enough (a full
//!   buffer); sending never blocks the instrument. When the PC closes the port, what it left
//!   unread is flushed, so a reopened port starts with fresh data as a serial line would.
//! - [`StableLink`]: a symlink (e.g. `/tmp/taratura-sim-lemi025`) pointing at the current
//!   `/dev/pts/N`; the hang-up fault closes the pty, removes the link, then opens a new pty
//!   and points the link at it, so the driver reopens the same path.

use std::fs::OpenOptions;
use std::io;
use std::os::fd::{AsFd, OwnedFd};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::task::{Context, Poll, ready};

use nix::errno::Errno;
use nix::fcntl::{FcntlArg, OFlag, fcntl};
use nix::sys::termios::{self, BaudRate, FlushArg, SetArg};
use serde::{Deserialize, Serialize};
use tokio::io::unix::AsyncFd;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::time::{Duration, Instant, Sleep};

/// How often a port nobody has open is checked for a PC opening it.
const HANG_UP_POLL: Duration = Duration::from_millis(20);

/// A freshly opened pseudo-terminal.
#[derive(Debug)]
pub struct Pty {
    master: OwnedFd,
    device: PathBuf,
}

impl Pty {
    /// Opens a pty whose slave is raw at `speed`.
    pub fn open(speed: BaudRate) -> io::Result<Pty> {
        let pty = nix::pty::openpty(None, None)?;
        let mut settings = termios::tcgetattr(&pty.slave)?;
        termios::cfmakeraw(&mut settings);
        termios::cfsetspeed(&mut settings, speed)?;
        termios::tcsetattr(&pty.slave, SetArg::TCSANOW, &settings)?;
        let device = nix::unistd::ttyname(&pty.slave)?;
        let flags = OFlag::from_bits_truncate(fcntl(&pty.master, FcntlArg::F_GETFL)?);
        fcntl(&pty.master, FcntlArg::F_SETFL(flags | OFlag::O_NONBLOCK))?;
        // Closing our slave descriptor: from now on the slave is open only when a PC opens it.
        drop(pty.slave);
        Ok(Pty {
            master: pty.master,
            device,
        })
    }

    /// The slave's path, e.g. `/dev/pts/7`.
    pub fn device(&self) -> &Path {
        &self.device
    }
}

/// What happened on a port, shared with the control interface.
#[derive(Debug, Default)]
pub struct PortStats {
    pc_connected: AtomicBool,
    bytes_lost: AtomicU64,
    pc_closes: AtomicU64,
    bytes_sent: AtomicU64,
    paths: Mutex<(Option<PathBuf>, Option<PathBuf>)>,
}

/// A port's state as reported by the control interface.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PortStatus {
    /// The stable path to open (the symlink), if the port is on a pty.
    pub link: Option<PathBuf>,
    /// The pty slave now behind it (none during a hang-up).
    pub device: Option<PathBuf>,
    /// Whether a PC has the port open.
    pub pc_connected: bool,
    /// Bytes delivered to the PC's side.
    pub bytes_sent: u64,
    /// Bytes lost: nobody listening, or the PC not reading.
    pub bytes_lost: u64,
    /// How many times the PC closed the port.
    pub pc_closes: u64,
}

impl PortStats {
    /// Records the stable link and the current device.
    pub fn set_paths(&self, link: Option<PathBuf>, device: Option<PathBuf>) {
        *self.paths.lock().unwrap_or_else(PoisonError::into_inner) = (link, device);
    }

    /// A snapshot.
    pub fn status(&self) -> PortStatus {
        let (link, device) = self
            .paths
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone();
        PortStatus {
            link,
            device,
            pc_connected: self.pc_connected.load(Ordering::Relaxed),
            bytes_sent: self.bytes_sent.load(Ordering::Relaxed),
            bytes_lost: self.bytes_lost.load(Ordering::Relaxed),
            pc_closes: self.pc_closes.load(Ordering::Relaxed),
        }
    }
}

/// The master side of a pty as a serial line seen from the instrument.
#[derive(Debug)]
pub struct PtyPort {
    fd: AsyncFd<OwnedFd>,
    device: PathBuf,
    /// No PC has the slave open.
    hung_up: bool,
    retry: Pin<Box<Sleep>>,
    stats: Arc<PortStats>,
}

impl PtyPort {
    /// Serves a pty (must be called within a tokio runtime).
    pub fn new(pty: Pty, stats: Arc<PortStats>) -> io::Result<Self> {
        stats.pc_connected.store(false, Ordering::Relaxed);
        // Tokio deprecated the safe `AsyncFd::new` because an arbitrary `AsRawFd` may close or
        // swap its descriptor while registered; its replacement `register` is `unsafe`, which
        // this workspace forbids. An `OwnedFd` owns one descriptor that stays open until the
        // `AsyncFd` drops it: exactly `register`'s safety contract.
        #[allow(deprecated)]
        let fd = AsyncFd::new(pty.master)?;
        Ok(Self {
            fd,
            device: pty.device,
            // Nobody has opened the slave yet.
            hung_up: true,
            retry: Box::pin(tokio::time::sleep(Duration::ZERO)),
            stats,
        })
    }

    fn mark_hung_up(&mut self) {
        if !self.hung_up {
            self.hung_up = true;
            self.stats.pc_connected.store(false, Ordering::Relaxed);
            self.stats.pc_closes.fetch_add(1, Ordering::Relaxed);
            flush_unread(&self.device);
        }
        self.retry.as_mut().reset(Instant::now() + HANG_UP_POLL);
    }

    fn mark_connected(&mut self) {
        self.hung_up = false;
        self.stats.pc_connected.store(true, Ordering::Relaxed);
    }
}

/// Throws away what the PC left unread in the slave's input queue, by opening the slave for a
/// moment (best effort: if it fails the PC reads a few stale bytes first, which a decoder that
/// resynchronises survives).
fn flush_unread(device: &Path) {
    let opened = OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags((OFlag::O_NOCTTY | OFlag::O_NONBLOCK).bits())
        .open(device);
    if let Ok(slave) = opened {
        let _ = termios::tcflush(slave.as_fd(), FlushArg::TCIFLUSH);
    }
}

impl AsyncRead for PtyPort {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        loop {
            if this.hung_up {
                ready!(this.retry.as_mut().poll(cx));
                match nix::unistd::read(this.fd.get_ref(), buf.initialize_unfilled()) {
                    Ok(n) => {
                        this.mark_connected();
                        buf.advance(n);
                        return Poll::Ready(Ok(()));
                    }
                    Err(Errno::EAGAIN) => this.mark_connected(),
                    Err(Errno::EIO) => this.mark_hung_up(),
                    Err(errno) => return Poll::Ready(Err(errno.into())),
                }
                continue;
            }
            let mut guard = ready!(this.fd.poll_read_ready(cx))?;
            let unfilled = buf.initialize_unfilled();
            match guard
                .try_io(|fd| nix::unistd::read(fd.get_ref(), unfilled).map_err(io::Error::from))
            {
                Ok(Ok(n)) => {
                    buf.advance(n);
                    return Poll::Ready(Ok(()));
                }
                Ok(Err(error)) if error.raw_os_error() == Some(Errno::EIO as i32) => {
                    this.mark_hung_up();
                }
                Ok(Err(error)) => return Poll::Ready(Err(error)),
                // Not readable after all: poll the readiness again.
                Err(_would_block) => {}
            }
        }
    }
}

impl AsyncWrite for PtyPort {
    /// Never blocks: what cannot be delivered now is lost, as on a serial line.
    fn poll_write(
        self: Pin<&mut Self>,
        _cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        let mut written = 0;
        while written < buf.len() && !this.hung_up {
            match nix::unistd::write(this.fd.get_ref(), &buf[written..]) {
                Ok(n) => written += n,
                Err(Errno::EAGAIN) => break,
                Err(Errno::EIO) => this.mark_hung_up(),
                Err(Errno::EINTR) => {}
                Err(errno) => return Poll::Ready(Err(errno.into())),
            }
        }
        this.stats
            .bytes_sent
            .fetch_add(written as u64, Ordering::Relaxed);
        this.stats
            .bytes_lost
            .fetch_add((buf.len() - written) as u64, Ordering::Relaxed);
        Poll::Ready(Ok(buf.len()))
    }

    fn poll_flush(self: Pin<&mut Self>, _cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Poll::Ready(Ok(()))
    }

    fn poll_shutdown(self: Pin<&mut Self>, _cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Poll::Ready(Ok(()))
    }
}

/// A symlink at a stable path pointing at the current pty slave.
#[derive(Debug, Clone)]
pub struct StableLink {
    path: PathBuf,
}

impl StableLink {
    /// A link at `path` (created by [`Self::point_to`]).
    pub fn new(path: PathBuf) -> Self {
        Self { path }
    }

    /// The link's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Points the link at `target`, replacing an existing link atomically.
    pub fn point_to(&self, target: &Path) -> io::Result<()> {
        let mut temporary = self.path.clone().into_os_string();
        temporary.push(format!(".new-{}", std::process::id()));
        let temporary = PathBuf::from(temporary);
        let _ = std::fs::remove_file(&temporary);
        std::os::unix::fs::symlink(target, &temporary)?;
        std::fs::rename(&temporary, &self.path)
    }

    /// Removes the link (the port disappears).
    pub fn remove(&self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};

    #[tokio::test]
    async fn bytes_pass_raw_both_ways_and_are_lost_while_nobody_listens() {
        let pty = Pty::open(BaudRate::B57600).expect("openpty");
        let device = pty.device().to_owned();
        assert!(device.starts_with("/dev/pts"), "{device:?}");
        let stats = Arc::new(PortStats::default());
        let mut port = PtyPort::new(pty, stats.clone()).expect("port");
        // Nobody listens: lost.
        port.write_all(b"lost").await.expect("write");
        assert_eq!(stats.status().bytes_lost, 4);

        let mut slave = tokio::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(OFlag::O_NOCTTY.bits())
            .open(&device)
            .await
            .expect("open slave");
        // All 256 byte values, including CR, LF, ^C and ^D, go through unchanged.
        let all: Vec<u8> = (0..=255).collect();
        slave
            .write_all(&all)
            .await
            .expect("write to the instrument");
        let mut got = vec![0u8; 256];
        tokio::time::timeout(Duration::from_secs(2), port.read_exact(&mut got))
            .await
            .expect("in time")
            .expect("read");
        assert_eq!(got, all);
        assert!(stats.status().pc_connected);
        port.write_all(&all).await.expect("write");
        let mut back = vec![0u8; 256];
        tokio::time::timeout(Duration::from_secs(2), slave.read_exact(&mut back))
            .await
            .expect("in time")
            .expect("read");
        assert_eq!(back, all);
        assert_eq!(stats.status().bytes_sent, 256);
    }

    #[test]
    fn stable_link_is_replaced_and_removed() {
        let dir = tempfile::tempdir().expect("temp dir");
        let link = StableLink::new(dir.path().join("port"));
        link.point_to(Path::new("/dev/null")).expect("link");
        link.point_to(Path::new("/dev/zero")).expect("relink");
        assert_eq!(
            std::fs::read_link(link.path()).expect("is a link"),
            Path::new("/dev/zero")
        );
        link.remove();
        assert!(std::fs::symlink_metadata(link.path()).is_err());
    }
}
