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
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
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
use tokio::io::Interest;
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
    master_reads: AtomicU64,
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
    /// `read` calls made on the pty master: a port nobody writes to stays near the hang-up
    /// poll's 50 a second at most (a spinning read loop shows as thousands).
    #[serde(default)]
    pub master_reads: u64,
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
            master_reads: self.master_reads.load(Ordering::Relaxed),
        }
    }
}

/// The master side of a pty as a serial line seen from the instrument.
#[derive(Debug)]
pub struct PtyPort {
    master: Master,
    device: PathBuf,
    retry: Pin<Box<Sleep>>,
    stats: Arc<PortStats>,
}

/// The pty master, registered with the reactor only while a PC has the slave open.
///
/// A closed slave makes epoll report `EPOLLHUP` on the master, which tokio records as
/// `READ_CLOSED`, a readiness it treats as final: clearing never removes it. Left registered
/// across a PC's close and reopen, the master would then look readable for good while every
/// read says `EAGAIN`: a read loop spinning on a full core. So a hang-up deregisters the
/// master (the hang-up poll reads it on a timer meanwhile) and a new connection registers it
/// afresh; a close and reopen too quick for a read to see `EIO` shows as that stale
/// readiness on a read that would block, and registering afresh drops it too.
#[derive(Debug)]
enum Master {
    /// No PC has the slave open: read every [`HANG_UP_POLL`].
    HungUp(OwnedFd),
    /// A PC has the slave open: reads wait for readiness.
    Connected(AsyncFd<OwnedFd>),
    /// Registering failed and took the descriptor with it.
    Lost,
}

impl Master {
    fn fd(&self) -> io::Result<BorrowedFd<'_>> {
        match self {
            Master::HungUp(fd) => Ok(fd.as_fd()),
            Master::Connected(fd) => Ok(fd.get_ref().as_fd()),
            Master::Lost => Err(io::Error::other("the pty master was lost")),
        }
    }
}

/// Registers `fd` with the reactor for reading.
fn register(fd: OwnedFd) -> io::Result<AsyncFd<OwnedFd>> {
    // Tokio deprecated the safe `AsyncFd::try_with_interest` because an arbitrary `AsRawFd`
    // may close or swap its descriptor while registered; its replacement
    // `register_with_interest` is `unsafe`, which this workspace forbids. An `OwnedFd` owns
    // one descriptor that stays open until the `AsyncFd` drops or returns it: exactly
    // `register_with_interest`'s safety contract. (Writes never wait: no writable interest.)
    #[allow(deprecated)]
    AsyncFd::try_with_interest(fd, Interest::READABLE).map_err(|error| error.into_parts().1)
}

impl PtyPort {
    /// Serves a pty (must be called within a tokio runtime).
    pub fn new(pty: Pty, stats: Arc<PortStats>) -> io::Result<Self> {
        stats.pc_connected.store(false, Ordering::Relaxed);
        Ok(Self {
            // Nobody has opened the slave yet.
            master: Master::HungUp(pty.master),
            device: pty.device,
            retry: Box::pin(tokio::time::sleep(Duration::ZERO)),
            stats,
        })
    }

    fn hung_up(&self) -> bool {
        matches!(self.master, Master::HungUp(_))
    }

    fn mark_hung_up(&mut self) {
        if let Master::Connected(_) = self.master {
            if let Master::Connected(fd) = std::mem::replace(&mut self.master, Master::Lost) {
                self.master = Master::HungUp(fd.into_inner());
            }
            self.stats.pc_connected.store(false, Ordering::Relaxed);
            self.stats.pc_closes.fetch_add(1, Ordering::Relaxed);
            flush_unread(&self.device);
        }
        self.retry.as_mut().reset(Instant::now() + HANG_UP_POLL);
    }

    /// Registers the master afresh: from hung up when a PC opens the slave, and when a
    /// connected master's readiness is a stale hang-up.
    fn register_afresh(&mut self) -> io::Result<()> {
        let fd = match std::mem::replace(&mut self.master, Master::Lost) {
            Master::HungUp(fd) => fd,
            Master::Connected(fd) => fd.into_inner(),
            Master::Lost => return Err(io::Error::other("the pty master was lost")),
        };
        self.master = Master::Connected(register(fd)?);
        self.stats.pc_connected.store(true, Ordering::Relaxed);
        Ok(())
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
            let fd = match &this.master {
                Master::HungUp(fd) => fd,
                Master::Connected(fd) => {
                    let mut guard = ready!(fd.poll_read_ready(cx))?;
                    let stale_hang_up = guard.ready().is_read_closed();
                    let unfilled = buf.initialize_unfilled();
                    this.stats.master_reads.fetch_add(1, Ordering::Relaxed);
                    match guard.try_io(|fd| {
                        nix::unistd::read(fd.get_ref(), unfilled).map_err(io::Error::from)
                    }) {
                        Ok(Ok(n)) => {
                            buf.advance(n);
                            return Poll::Ready(Ok(()));
                        }
                        Ok(Err(error)) if error.raw_os_error() == Some(Errno::EIO as i32) => {
                            this.mark_hung_up();
                        }
                        Ok(Err(error)) => return Poll::Ready(Err(error)),
                        // The PC closed and reopened the port between two reads: the
                        // hang-up readiness is stale and would never clear.
                        Err(_would_block) if stale_hang_up => {
                            this.stats.pc_closes.fetch_add(1, Ordering::Relaxed);
                            this.register_afresh()?;
                        }
                        // Not readable after all: poll the readiness again.
                        Err(_would_block) => {}
                    }
                    continue;
                }
                Master::Lost => {
                    return Poll::Ready(Err(io::Error::other("the pty master was lost")));
                }
            };
            ready!(this.retry.as_mut().poll(cx));
            this.stats.master_reads.fetch_add(1, Ordering::Relaxed);
            match nix::unistd::read(fd, buf.initialize_unfilled()) {
                Ok(n) => {
                    this.register_afresh()?;
                    buf.advance(n);
                    return Poll::Ready(Ok(()));
                }
                Err(Errno::EAGAIN) => this.register_afresh()?,
                Err(Errno::EIO) => this.mark_hung_up(),
                Err(errno) => return Poll::Ready(Err(errno.into())),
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
        while written < buf.len() && !this.hung_up() {
            match nix::unistd::write(this.master.fd()?, &buf[written..]) {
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

    /// `read` calls on the master during `window` while the PC sends nothing.
    async fn idle_reads(stats: &PortStats, window: Duration) -> u64 {
        let before = stats.status().master_reads;
        tokio::time::sleep(window).await;
        stats.status().master_reads - before
    }

    /// Opens the slave as the driver does and checks that a byte reaches the instrument.
    async fn connect(
        device: &Path,
        received: &mut tokio::sync::mpsc::Receiver<u8>,
    ) -> tokio_serial::SerialStream {
        use tokio_serial::SerialPortBuilderExt;
        let mut slave = tokio_serial::new(device.to_string_lossy(), 57600)
            .open_native_async()
            .expect("the slave opens like a serial port");
        slave.write_all(b"x").await.expect("write");
        let byte = tokio::time::timeout(Duration::from_secs(2), received.recv())
            .await
            .expect("the byte arrives in time");
        assert_eq!(byte, Some(b'x'));
        slave
    }

    #[tokio::test]
    async fn an_idle_port_does_not_spin_after_the_pc_closes_and_reopens_it() {
        let pty = Pty::open(BaudRate::B57600).expect("openpty");
        let device = pty.device().to_owned();
        let stats = Arc::new(PortStats::default());
        let mut port = PtyPort::new(pty, stats.clone()).expect("port");
        // The instrument's side: reads whatever comes, as the device loop does.
        let (sender, mut received) = tokio::sync::mpsc::channel(64);
        let reader = tokio::spawn(async move {
            let mut buf = [0u8; 64];
            while let Ok(n @ 1..) = port.read(&mut buf).await {
                for &byte in &buf[..n] {
                    let _ = sender.send(byte).await;
                }
            }
        });
        let window = Duration::from_millis(1000);
        // The hang-up poll reads at most 1 s / 20 ms = 50 times a second; a spinning loop
        // reads tens of thousands of times.
        let bound = 2 * (window.as_millis() / HANG_UP_POLL.as_millis()) as u64;

        // Nobody has the slave open for a while, as after the simulator starts or a hang-up
        // fault opens a new pty: the reactor sees the closed slave's hang-up meanwhile.
        let unopened = idle_reads(&stats, Duration::from_millis(300)).await;
        assert!(
            unopened <= bound,
            "{unopened} reads before anybody opened the port"
        );
        let slave = connect(&device, &mut received).await;
        let first = idle_reads(&stats, window).await;
        assert!(
            first <= bound,
            "{first} reads in {window:?} idle on the first connection"
        );

        // The driver's reconnect: close, a pause, open again.
        drop(slave);
        let closed = idle_reads(&stats, Duration::from_millis(300)).await;
        assert!(!stats.status().pc_connected);
        assert!(
            closed <= bound,
            "{closed} reads while nobody had the port open"
        );
        let slave = connect(&device, &mut received).await;
        assert!(stats.status().pc_connected);
        assert_eq!(stats.status().pc_closes, 1);
        let reopened = idle_reads(&stats, window).await;
        assert!(
            reopened <= bound,
            "{reopened} reads in {window:?} idle after a reopen"
        );
        drop(slave);
        reader.abort();
    }

    #[tokio::test]
    async fn an_idle_port_does_not_spin_after_a_close_and_reopen_between_two_reads() {
        use tokio_serial::SerialPortBuilderExt;
        let open = |device: &Path| {
            tokio_serial::new(device.to_string_lossy(), 57600)
                .open_native_async()
                .expect("the slave opens like a serial port")
        };
        let pty = Pty::open(BaudRate::B57600).expect("openpty");
        let device = pty.device().to_owned();
        let stats = Arc::new(PortStats::default());
        let mut port = PtyPort::new(pty, stats.clone()).expect("port");
        let mut slave = open(&device);
        slave.write_all(b"x").await.expect("write");
        let mut byte = [0u8; 1];
        tokio::time::timeout(Duration::from_secs(2), port.read_exact(&mut byte))
            .await
            .expect("in time")
            .expect("read");
        // The PC closes the port while the instrument is not reading it: the reactor sees
        // the hang-up (this thread parks in the sleep) but no read meets `EIO`.
        drop(slave);
        tokio::time::sleep(Duration::from_millis(200)).await;
        let mut slave = open(&device);
        // Now the instrument reads again, and goes on reading.
        let (sender, mut received) = tokio::sync::mpsc::channel(64);
        let reader = tokio::spawn(async move {
            let mut buf = [0u8; 64];
            while let Ok(n @ 1..) = port.read(&mut buf).await {
                for &byte in &buf[..n] {
                    let _ = sender.send(byte).await;
                }
            }
        });
        let window = Duration::from_millis(1000);
        let bound = 2 * (window.as_millis() / HANG_UP_POLL.as_millis()) as u64;
        let reopened = idle_reads(&stats, window).await;
        assert!(
            reopened <= bound,
            "{reopened} reads in {window:?} idle after a reopen unseen by a read"
        );
        assert!(stats.status().pc_connected);
        assert_eq!(stats.status().pc_closes, 1);
        // Still a working line.
        slave.write_all(b"y").await.expect("write");
        let byte = tokio::time::timeout(Duration::from_secs(2), received.recv())
            .await
            .expect("the byte arrives in time");
        assert_eq!(byte, Some(b'y'));
        reader.abort();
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
