//! Benchmark of the instrument link: latency from a frame written on the pty to the message
//! received by WebSocket clients (p50/p99) with 1 and 100 clients, and the server's resident
//! memory with 100 clients. Prints figures; asserts nothing.
//!
//! The latency is split at the server's decode (the frame's `received_at`, wall clock): pty →
//! decoded is the serial side, decoded → client the fan-out and WebSocket side.
//!
//! The bench plays the instrument itself on a pseudo-terminal, so it knows to the microsecond
//! when each frame was written: `cargo run --release -p taratura-tests --bin link_bench`
//! (uses `$TARATURA_BIN` or `target/release/taratura`).

use std::collections::HashMap;
use std::io::Write;
use std::os::fd::AsFd;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use chrono::{NaiveDateTime, TimeDelta, Utc};
use nix::sys::termios::{self, SetArg};
use taratura_shared::protocol::{AcquisitionMode, DataFrame, GpsStatus, InstrumentTime};
use taratura_tests::client::LiveClient;
use taratura_tests::server::TaraturaServer;

const RATE_HZ: f64 = 10.0;
const MEASURED_FRAMES: usize = 200;

fn frame(mark: NaiveDateTime) -> [u8; 153] {
    let mut readings_ut = [[0.0f32; 3]; 10];
    for (i, r) in readings_ut.iter_mut().enumerate() {
        *r = [0.0001 * i as f32, -0.0002, 0.0003];
    }
    DataFrame {
        station: 1,
        time_mark: InstrumentTime::from_naive(&mark).expect("BCD time"),
        temp_sensor_raw: 2000,
        temp_electronics_raw: 2500,
        dac_codes: [-12_000, 0, 18_000],
        bias_raw: [10_000, 0, -15_000],
        reserved: 0,
        readings_ut,
        mode: AcquisitionMode::Pc,
        free_flash_percent: 90,
        supply_raw: 124,
        gps: GpsStatus::Active,
        checksum: 0,
    }
    .encode()
}

/// When each frame (by GPS mark, in seconds) was written: monotonic and wall clock.
type WriteTimes = Arc<Mutex<HashMap<i64, (Instant, chrono::DateTime<Utc>)>>>;

/// One frame's way: in total (monotonic clock) and split at the server's decode (wall clock).
struct Latency {
    total_ms: f64,
    serial_ms: f64,
    fan_out_ms: f64,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> anyhow::Result<()> {
    let pty = nix::pty::openpty(None, None)?;
    let mut settings = termios::tcgetattr(pty.slave.as_fd())?;
    termios::cfmakeraw(&mut settings);
    termios::tcsetattr(pty.slave.as_fd(), SetArg::TCSANOW, &settings)?;
    let device = nix::unistd::ttyname(pty.slave.as_fd())?;
    let device = device.display().to_string();
    let server = TaraturaServer::start(&["--port", &device, "--no-record"]).await;
    let pid = server.pid().unwrap_or(0);
    let admin = server.admin().await;
    let mut master = std::fs::File::from(pty.master);

    // The instrument: a frame every 100 ms, its write time kept by GPS mark.
    let written: WriteTimes = Arc::default();
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let writer = {
        let written = written.clone();
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut mark = Utc::now().naive_utc() - TimeDelta::days(1);
            let period = Duration::from_secs_f64(1.0 / RATE_HZ);
            let mut next = Instant::now();
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                mark += TimeDelta::seconds(1);
                let bytes = frame(mark);
                let (now, wall) = (Instant::now(), Utc::now());
                if master.write_all(&bytes).is_err() {
                    break;
                }
                if let Ok(mut w) = written.lock() {
                    w.insert(mark.and_utc().timestamp(), (now, wall));
                }
                next += period;
                std::thread::sleep(next.saturating_duration_since(Instant::now()));
            }
        })
    };
    // The server tries to read the coefficients at start; this pty answers nothing, so wait
    // for the driver to give up and stream normally.
    admin
        .wait_status(Duration::from_secs(30), "recording", |s| {
            s["recording"] == true
        })
        .await;
    tokio::time::sleep(Duration::from_secs(8)).await;

    println!("link_bench: frames at {RATE_HZ} Hz on {device}, {MEASURED_FRAMES} frames per run");
    for clients in [1usize, 100] {
        let mut tasks = Vec::new();
        for _ in 0..clients {
            let mut live = LiveClient::connect(&server.base_url, Some(&admin.cookie), None).await?;
            let written = written.clone();
            tasks.push(tokio::spawn(async move {
                let mut latencies = Vec::new();
                while latencies.len() < MEASURED_FRAMES {
                    let Some(frame) = live.next_frame(Duration::from_secs(10)).await else {
                        break;
                    };
                    let (received, received_wall) = (Instant::now(), Utc::now());
                    let key = frame.time_mark.timestamp();
                    let sent = written.lock().ok().and_then(|w| w.get(&key).copied());
                    if let Some((sent, sent_wall)) = sent {
                        let ms = |d: TimeDelta| d.num_microseconds().unwrap_or(0) as f64 / 1000.0;
                        latencies.push(Latency {
                            total_ms: (received - sent).as_secs_f64() * 1000.0,
                            serial_ms: ms(frame.received_at - sent_wall),
                            fan_out_ms: ms(received_wall - frame.received_at),
                        });
                    }
                }
                latencies
            }));
        }
        let rss = if clients == 100 {
            tokio::time::sleep(Duration::from_secs(5)).await;
            rss_kib(pid)
        } else {
            None
        };
        let mut all: Vec<Latency> = Vec::new();
        for t in tasks {
            all.extend(t.await?);
        }
        let figures = |pick: fn(&Latency) -> f64| {
            let mut values: Vec<f64> = all.iter().map(pick).collect();
            values.sort_by(|a, b| a.total_cmp(b));
            (
                percentile(&values, 0.5),
                percentile(&values, 0.99),
                values.last().copied().unwrap_or(f64::NAN),
            )
        };
        let (p50, p99, max) = figures(|l| l.total_ms);
        println!(
            "link_bench: {clients:>3} client(s): latency pty→WebSocket p50 {p50:.2} ms, p99 {p99:.2} ms, max {max:.2} ms ({} samples)",
            all.len()
        );
        // For scripts/bench/run: a frame must reach every client well within the frame period.
        let goal_ms = 1000.0 / RATE_HZ;
        println!(
            "GOAL live fan-out p99, {clients} client(s)|{p99:.1} ms (p50 {p50:.1})|< {goal_ms:.0} ms (a frame)|{}",
            if p99 < goal_ms { "met" } else { "NOT MET" }
        );
        for (part, pick) in [
            (
                "pty→decoded",
                (|l: &Latency| l.serial_ms) as fn(&Latency) -> f64,
            ),
            ("decoded→client", |l: &Latency| l.fan_out_ms),
        ] {
            let (p50, p99, max) = figures(pick);
            println!(
                "link_bench:     {part:<15} p50 {p50:.2} ms, p99 {p99:.2} ms, max {max:.2} ms"
            );
        }
        if let Some(rss) = rss {
            println!(
                "link_bench: server RSS with {clients} clients: {:.1} MiB",
                rss as f64 / 1024.0
            );
        }
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = writer.join();
    Ok(())
}
