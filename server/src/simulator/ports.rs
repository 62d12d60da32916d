//! Serving the simulated instruments on pseudo-terminals behind stable symlinks, surviving
//! PC closes and performing hang-up faults.

use std::path::PathBuf;
use std::sync::Arc;

use nix::sys::termios::BaudRate;
use tokio::time::Duration;
use tokio_util::sync::CancellationToken;

use super::device::{DeviceExit, run_device};
use super::gsm90::run_gsm90;
use super::pty::{PortStats, Pty, PtyPort, StableLink};
use super::state::SimShared;

/// Wait before retrying after an I/O error on a pty.
const RETRY_AFTER_ERROR: Duration = Duration::from_secs(1);

/// Which instrument a port serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortRole {
    /// The LEMI-025, 57600 baud.
    Lemi025,
    /// The GSM-90, 115200 baud.
    Gsm90,
}

impl PortRole {
    /// The port's speed.
    pub const fn speed(self) -> BaudRate {
        match self {
            PortRole::Lemi025 => BaudRate::B57600,
            PortRole::Gsm90 => BaudRate::B115200,
        }
    }

    /// The file name of its stable link.
    pub const fn link_name(self) -> &'static str {
        match self {
            PortRole::Lemi025 => "taratura-sim-lemi025",
            PortRole::Gsm90 => "taratura-sim-gsm90",
        }
    }
}

/// One served port: its first pty is opened and linked before the task starts, so the path
/// can be printed at once.
#[derive(Debug)]
pub struct ServedPort {
    pub role: PortRole,
    pub link: StableLink,
    pub stats: Arc<PortStats>,
    first: Pty,
}

impl ServedPort {
    /// Opens the first pty of `role` and points `<link_dir>/<link name>` at it.
    pub fn open(role: PortRole, link_dir: &std::path::Path) -> std::io::Result<Self> {
        let link = StableLink::new(link_dir.join(role.link_name()));
        let first = Pty::open(role.speed())?;
        link.point_to(first.device())?;
        let stats = Arc::new(PortStats::default());
        stats.set_paths(
            Some(link.path().to_owned()),
            Some(first.device().to_owned()),
        );
        Ok(Self {
            role,
            link,
            stats,
            first,
        })
    }

    /// The stable path.
    pub fn link_path(&self) -> PathBuf {
        self.link.path().to_owned()
    }

    /// Serves until cancelled; removes the link at the end.
    pub async fn serve(self, shared: Arc<SimShared>, cancel: CancellationToken) {
        let ServedPort {
            role,
            link,
            stats,
            first,
        } = self;
        let mut pty = Some(first);
        loop {
            let current = match pty.take() {
                Some(pty) => pty,
                None => match Pty::open(role.speed()) {
                    Ok(pty) => pty,
                    Err(error) => {
                        tracing::warn!(?role, %error, "cannot open a pty; retrying");
                        if pause(&cancel, RETRY_AFTER_ERROR).await {
                            break;
                        }
                        continue;
                    }
                },
            };
            let device = current.device().to_owned();
            if let Err(error) = link.point_to(&device) {
                tracing::warn!(?role, %error, link = %link.path().display(), "cannot point the link");
            }
            stats.set_paths(Some(link.path().to_owned()), Some(device.clone()));
            tracing::info!(?role, device = %device.display(), link = %link.path().display(), "serving");
            let exit = match PtyPort::new(current, stats.clone()) {
                Ok(port) => match role {
                    PortRole::Lemi025 => run_device(port, &shared, &cancel).await,
                    PortRole::Gsm90 => run_gsm90(port, &shared, &cancel).await,
                },
                Err(error) => Err(error),
            };
            // The port (and its master) is dropped by now: the pty is gone.
            let wait = match exit {
                Ok(DeviceExit::Shutdown) => break,
                Ok(DeviceExit::HangUp { seconds }) => {
                    tracing::info!(?role, seconds, "hang-up fault");
                    Duration::from_secs_f64(seconds)
                }
                // A pty master does not see end of file; treat like an error.
                Ok(DeviceExit::PeerClosed) => RETRY_AFTER_ERROR,
                Err(error) => {
                    tracing::warn!(?role, %error, "pty failed; opening a new one");
                    RETRY_AFTER_ERROR
                }
            };
            link.remove();
            stats.set_paths(Some(link.path().to_owned()), None);
            if pause(&cancel, wait).await {
                break;
            }
        }
        link.remove();
        stats.set_paths(Some(link.path().to_owned()), None);
    }
}

/// Sleeps; true if cancelled meanwhile.
async fn pause(cancel: &CancellationToken, wait: Duration) -> bool {
    tokio::select! {
        _ = cancel.cancelled() => true,
        _ = tokio::time::sleep(wait) => false,
    }
}
