//! The serial reader: lines to readings, bad lines counted, reconnection, and a real pty.

use std::io::Write;
use std::os::fd::OwnedFd;
use std::sync::Arc;
use std::time::Duration;

use chrono::{DateTime, NaiveDate, Timelike, Utc};
use taratura_shared::api::{ReferenceReading, ReferenceSource};
use taratura_shared::reference::{
    ReferenceInstrument, ReferenceLine, ReferenceLineError, ReferenceTime,
};
use tokio::io::AsyncWriteExt;
use tokio::sync::broadcast;

use super::*;

fn utc(y: i32, mo: u32, d: u32, h: u32, mi: u32, s: u32, milli: u32) -> DateTime<Utc> {
    NaiveDate::from_ymd_opt(y, mo, d)
        .and_then(|date| date.and_hms_milli_opt(h, mi, s, milli))
        .expect("valid")
        .and_utc()
}

/// A few milliseconds-long waits between reconnections, so tests do not sleep.
fn fast_config(path: &str) -> ReferenceSerialConfig {
    ReferenceSerialConfig {
        reconnect_min: Duration::from_millis(5),
        reconnect_max: Duration::from_millis(20),
        ..ReferenceSerialConfig::new(path)
    }
}

async fn next_reading(live: &mut broadcast::Receiver<ReferenceReading>) -> ReferenceReading {
    tokio::time::timeout(Duration::from_secs(10), live.recv())
        .await
        .expect("a reading within 10 s")
        .expect("the store is alive")
}

async fn wait_for_stats(
    handle: &ReferenceSerialHandle,
    done: impl FnMut(&ReferenceSerialStats) -> bool,
) -> ReferenceSerialStats {
    let mut changes = handle.stats_changes();
    tokio::time::timeout(Duration::from_secs(10), changes.wait_for(done))
        .await
        .expect("stats within 10 s")
        .expect("task alive")
        .clone()
}

#[test]
fn a_line_becomes_a_reading_on_the_receiving_day() {
    let received = utc(2027, 1, 1, 0, 0, 0, 300);
    let reading = reading_from_line("235959.9 47513.27 99", None, received).expect("valid");
    assert_eq!(
        reading,
        ReferenceReading {
            time: utc(2026, 12, 31, 23, 59, 59, 900),
            f_nt: 47_513.27,
            quality: Some(99),
            source: ReferenceSource::Gsm90,
        }
    );
    // The configured instrument is the source, whatever the shape suggests.
    let reading = reading_from_line(
        "235959.9 47513.27 99",
        Some(ReferenceInstrument::Gsm19),
        received,
    )
    .expect("valid");
    assert_eq!(reading.source, ReferenceSource::Gsm19);
    let reading = reading_from_line("120000.0 47513.27 -0.10", None, received).expect("valid");
    assert_eq!(
        (reading.source, reading.quality),
        (ReferenceSource::Gsm19, None)
    );
    assert_eq!(
        reading_from_line(
            "120000.0 47513.27 -0.10",
            Some(ReferenceInstrument::Gsm90),
            received
        ),
        Err(ReferenceLineError::NotFromInstrument {
            instrument: ReferenceInstrument::Gsm90,
            what: "a gradient"
        })
    );
}

#[tokio::test]
async fn bad_lines_are_counted_and_the_port_reopened_after_it_ends() {
    let store = Arc::new(ReferenceStore::default());
    let mut live = store.subscribe();
    let (pipes_tx, mut pipes_rx) = tokio::sync::mpsc::unbounded_channel();
    // Each opening of the "port" hands out the next pipe; none left: cannot open.
    let open = move || {
        let pipe = pipes_rx
            .try_recv()
            .map_err(|_| io::Error::new(io::ErrorKind::NotFound, "no such port"));
        async move { pipe }
    };
    let (mut first, first_port) = tokio::io::duplex(1024);
    let (mut second, second_port) = tokio::io::duplex(1024);
    pipes_tx.send(first_port).expect("queued");
    let handle = spawn_with_opener(fast_config("/dev/test"), store.clone(), open);

    first
        .write_all(b"05-21-2026 143015  47513.27 99\r\ngarbage\r\n")
        .await
        .expect("write");
    assert_eq!(
        next_reading(&mut live).await,
        ReferenceReading {
            time: utc(2026, 5, 21, 14, 30, 15, 0),
            f_nt: 47_513.27,
            quality: Some(99),
            source: ReferenceSource::Gsm90,
        }
    );
    let stats = wait_for_stats(&handle, |s| s.bad_lines == 1).await;
    assert_eq!((stats.lines, stats.readings, stats.opens), (2, 1, 1));
    // The port ends: the reader keeps trying to open it, and fails while there is none.
    drop(first);
    let stats = wait_for_stats(&handle, |s| {
        s.last_error
            .as_deref()
            .is_some_and(|e| e.contains("no such port"))
    })
    .await;
    assert!(!stats.connected);
    assert_eq!(
        stats.last_error.as_deref(),
        Some("cannot open /dev/test: no such port")
    );
    // It comes back.
    pipes_tx.send(second_port).expect("queued");
    second
        .write_all(b"05-21-2026 143016  47513.30 98\n")
        .await
        .expect("write");
    let reading = next_reading(&mut live).await;
    assert_eq!(reading.time, utc(2026, 5, 21, 14, 30, 16, 0));
    assert_eq!(reading.f_nt, 47_513.30);
    let stats = wait_for_stats(&handle, |s| s.readings == 2).await;
    assert!(stats.connected);
    assert_eq!(stats.opens, 2);
    assert_eq!(store.len(), 2);
    handle.stop();
}

#[tokio::test]
async fn a_port_that_does_not_exist_is_retried_not_fatal() {
    let store = Arc::new(ReferenceStore::default());
    let handle = spawn_reference_serial(fast_config("/dev/taratura-no-such-tty"), store);
    let stats = wait_for_stats(&handle, |s| s.last_error.is_some()).await;
    assert!(!stats.connected);
    assert_eq!(stats.opens, 0);
    let error = stats.last_error.expect("an error");
    assert!(
        error.starts_with("cannot open /dev/taratura-no-such-tty"),
        "{error}"
    );
    // Still running, still trying.
    tokio::time::sleep(Duration::from_millis(50)).await;
    assert!(!handle.task.is_finished());
    handle.stop();
}

/// A pty in raw mode: the master is the magnetometer's end, the slave path the serial port.
fn raw_pty() -> (std::fs::File, OwnedFd, String) {
    use nix::sys::termios::{SetArg, cfmakeraw, tcgetattr, tcsetattr};
    let pty = nix::pty::openpty(None, None).expect("a pty");
    let mut termios = tcgetattr(&pty.slave).expect("termios");
    cfmakeraw(&mut termios);
    tcsetattr(&pty.slave, SetArg::TCSANOW, &termios).expect("raw mode");
    let path = nix::unistd::ttyname(&pty.slave).expect("slave path");
    let path = path.to_str().expect("UTF-8 path").to_owned();
    (std::fs::File::from(pty.master), pty.slave, path)
}

#[tokio::test]
async fn gsm90_lines_over_a_pty_at_115200() {
    let (mut gsm90, _slave, path) = raw_pty();
    let store = Arc::new(ReferenceStore::default());
    let mut live = store.subscribe();
    let config = ReferenceSerialConfig {
        instrument: Some(ReferenceInstrument::Gsm90),
        ..fast_config(&path)
    };
    assert_eq!(config.baud_rate, 115_200);
    let handle = spawn_reference_serial(config, store.clone());
    wait_for_stats(&handle, |s| s.connected).await;

    // Older firmware with its date, a broken line, then v7 with the time of day only.
    let now = Utc::now();
    let dated_time = (now - chrono::TimeDelta::seconds(10))
        .with_nanosecond(0)
        .expect("whole second");
    let dated = format!("{}  48123.45 99\r\n", dated_time.format("%m-%d-%Y %H%M%S"));
    let v7_time = now
        .time()
        .with_nanosecond(now.nanosecond() / 100_000_000 * 100_000_000);
    let v7_time = v7_time.expect("tenths");
    let v7 = ReferenceLine {
        time: ReferenceTime::TimeOfDay(v7_time),
        f_nt: 48_123.50,
        quality: Some(97),
        gradient: None,
    };
    let lines = format!("{dated}\x00\x01 48xyz 99\r\n{v7}\r\n");
    gsm90.write_all(lines.as_bytes()).expect("write to the pty");
    gsm90.flush().expect("flush");

    assert_eq!(
        next_reading(&mut live).await,
        ReferenceReading {
            time: dated_time,
            f_nt: 48_123.45,
            quality: Some(99),
            source: ReferenceSource::Gsm90,
        }
    );
    let reading = next_reading(&mut live).await;
    assert_eq!(reading.time.time(), v7_time);
    assert!((reading.time - now).abs() < chrono::TimeDelta::seconds(2));
    assert_eq!(
        (reading.f_nt, reading.quality, reading.source),
        (48_123.50, Some(97), ReferenceSource::Gsm90)
    );
    let stats = wait_for_stats(&handle, |s| s.bad_lines == 1).await;
    assert_eq!((stats.lines, stats.readings, stats.opens), (3, 2, 1));
    assert_eq!(store.recent(10).len(), 2);
    handle.stop();
}
