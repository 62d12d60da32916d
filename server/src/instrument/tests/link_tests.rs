//! The link supervisor over real ptys: frames through tokio-serial, a port that appears
//! late, a port that hangs up and comes back (at the same path, through a symlink, since a
//! closed pty cannot be reopened).

use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::OwnedFd;
use std::path::{Path, PathBuf};
use std::time::Duration;

use nix::pty::{OpenptyResult, openpty};
use nix::sys::termios::{SetArg, cfmakeraw, tcgetattr, tcsetattr};
use nix::unistd::ttyname;
use taratura_shared::Axis;
use taratura_shared::api::{InstrumentStatus, LinkState};
use tokio::time::Instant;

use super::support::{next_frame, test_frame, wait_status};
use crate::instrument::{DriverCommand, DriverReply, InstrumentError, SerialConfig, spawn_serial};

const WITHIN: Duration = Duration::from_secs(5);

/// A pty in raw mode (so bytes written to the master before the driver opens the slave are
/// not cooked or echoed). The test plays the instrument on the master.
struct Pty {
    master: File,
    _slave: OwnedFd,
    path: PathBuf,
}

fn open_pty() -> Pty {
    let OpenptyResult { master, slave } = openpty(None, None).expect("openpty");
    let mut termios = tcgetattr(&slave).expect("tcgetattr");
    cfmakeraw(&mut termios);
    tcsetattr(&slave, SetArg::TCSANOW, &termios).expect("raw mode");
    let path = ttyname(&slave).expect("ttyname");
    Pty {
        master: File::from(master),
        _slave: slave,
        path,
    }
}

fn write_frames(pty: &mut Pty, numbers: std::ops::Range<u32>) {
    for n in numbers {
        pty.master
            .write_all(&test_frame(n, [10, 20, 30]).encode())
            .expect("write to the pty master");
    }
}

/// Points `link` at `target`, replacing what it pointed at in one step.
fn point_link(link: &Path, target: &Path) {
    let staging = link.with_extension("new");
    std::os::unix::fs::symlink(target, &staging).expect("symlink");
    std::fs::rename(&staging, link).expect("rename the symlink into place");
}

fn is_connected(s: &InstrumentStatus) -> bool {
    matches!(s.link, LinkState::Connected { .. })
}

fn is_disconnected(s: &InstrumentStatus) -> bool {
    matches!(s.link, LinkState::Disconnected { .. })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn frames_and_commands_go_through_a_pty() {
    let mut pty = open_pty();
    let path = pty.path.to_string_lossy().into_owned();
    let handle = spawn_serial(SerialConfig::new(path.clone()));
    let mut status = handle.status_changes();
    wait_status(&mut status, WITHIN, "connected", is_connected).await;
    let mut frames = handle.frames();
    write_frames(&mut pty, 0..3);
    for n in 0..3 {
        let received = next_frame(&mut frames, WITHIN).await;
        assert_eq!(received.raw, test_frame(n, [10, 20, 30]).encode());
    }
    assert!(handle.status().recording);
    assert_eq!(handle.status().port, path);

    let reply = handle
        .execute(DriverCommand::SetDac {
            axis: Axis::Z,
            code: 0x1234,
        })
        .await;
    assert_eq!(reply, Ok(DriverReply::Done));
    let mut master = pty.master.try_clone().expect("clone the master");
    let sent = tokio::task::spawn_blocking(move || {
        let mut bytes = [0u8; 4];
        master.read_exact(&mut bytes).map(|()| bytes)
    });
    let sent = tokio::time::timeout(WITHIN, sent)
        .await
        .expect("the command in time")
        .expect("reader thread")
        .expect("read from the master");
    assert_eq!(sent, [0x3D, 0x3F, 0x34, 0x12]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_supervisor_waits_for_the_port_and_reconnects_after_a_hang_up() {
    let dir = tempfile::tempdir().expect("temp dir");
    let link = dir.path().join("lemi025");
    let link_name = link.to_string_lossy().into_owned();
    let handle = spawn_serial(SerialConfig::new(link_name.clone()));
    let mut status = handle.status_changes();

    // Every link state seen, in order (consecutive repeats of one kind folded).
    let mut watcher = handle.status_changes();
    let transitions = tokio::spawn(async move {
        let mut seen: Vec<&'static str> = Vec::new();
        loop {
            let kind = match watcher.borrow_and_update().link {
                LinkState::Connecting { .. } => "connecting",
                LinkState::Connected { .. } => "connected",
                LinkState::Disconnected { .. } => "disconnected",
            };
            if seen.last() != Some(&kind) {
                seen.push(kind);
            }
            if watcher.changed().await.is_err() || seen.len() >= 64 {
                return seen;
            }
        }
    });

    // 1. No port yet: the open fails, commands fail fast naming the port.
    let absent = wait_status(&mut status, WITHIN, "open failure", is_disconnected).await;
    let LinkState::Disconnected {
        reason,
        retry_in_ms,
        ..
    } = &absent.link
    else {
        unreachable!("waited for it")
    };
    assert!(
        reason.starts_with(&format!("cannot open {link_name}: ")),
        "{reason}"
    );
    assert!((100..=1000).contains(retry_in_ms), "{retry_in_ms}");
    let error = handle
        .execute(DriverCommand::ReadConfig)
        .await
        .expect_err("no port");
    assert!(matches!(&error, InstrumentError::NotConnected { port, .. } if *port == link_name));
    assert!(error.to_string().contains(&link_name), "{error}");

    // 2. The port appears: connected, frames flow.
    let mut first = open_pty();
    point_link(&link, &first.path);
    wait_status(&mut status, WITHIN, "connected", is_connected).await;
    let mut frames = handle.frames();
    write_frames(&mut first, 0..3);
    let mut last = None;
    for _ in 0..3 {
        last = Some(next_frame(&mut frames, WITHIN).await);
    }
    let last = last.expect("three frames");
    assert!(handle.status().recording);

    // 3. The port hangs up: disconnected, a gap from the last frame.
    let mut second = open_pty();
    let failed_at = Instant::now();
    drop(first);
    let lost = wait_status(&mut status, WITHIN, "hang-up", is_disconnected).await;
    let LinkState::Disconnected { reason, .. } = &lost.link else {
        unreachable!("waited for it")
    };
    assert!(
        reason.starts_with(&format!("{link_name}: reading from the port failed"))
            || *reason == format!("{link_name}: the port was closed (end of file)"),
        "{reason}"
    );
    assert!(!lost.recording);
    assert_eq!(lost.gaps.len(), 1);
    assert_eq!(lost.gaps[0].from, last.received_at);
    assert_eq!(lost.gaps[0].to, None);

    // 4. The port is back at the same path: reconnected within 2 s, frames resume, the gap
    //    is closed by the first of them.
    point_link(&link, &second.path);
    wait_status(&mut status, WITHIN, "reconnected", is_connected).await;
    let reconnect_time = failed_at.elapsed();
    eprintln!("hang-up reported as {reason:?}; reconnected after {reconnect_time:?}");
    assert!(
        reconnect_time < Duration::from_secs(2),
        "reconnected after {reconnect_time:?}"
    );
    write_frames(&mut second, 3..5);
    let resumed = next_frame(&mut frames, WITHIN).await;
    assert_eq!(resumed.raw, test_frame(3, [10, 20, 30]).encode());
    assert_eq!(
        resumed.stats.frames, 4,
        "statistics run on across reconnections"
    );
    let healed = handle.status();
    assert!(healed.recording);
    assert_eq!(healed.gaps.len(), 1);
    assert_eq!(healed.gaps[0].to, Some(resumed.received_at));
    assert!(
        healed.gaps[0].reason.starts_with("link lost: "),
        "{}",
        healed.gaps[0].reason
    );

    drop(handle);
    let seen = tokio::time::timeout(WITHIN, transitions)
        .await
        .expect("the watcher ends with the driver")
        .expect("watcher task");
    let kinds: Vec<&str> = seen
        .iter()
        .copied()
        .filter(|kind| *kind != "connecting")
        .fold(Vec::new(), |mut folded, kind| {
            if folded.last() != Some(&kind) {
                folded.push(kind);
            }
            folded
        });
    assert_eq!(
        kinds,
        vec!["disconnected", "connected", "disconnected", "connected"],
        "all seen: {seen:?}"
    );
}
