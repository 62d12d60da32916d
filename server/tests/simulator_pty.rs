//! The simulator on pseudo-terminals, opened with tokio-serial exactly like a real port.

use std::path::Path;
use std::time::Duration;

use taratura_server::simulator::{self, Fault, SimConfig, SimulatorHandle};
use taratura_shared::protocol::{
    Answer, Command, CommandCode, DataFrame, FrameDecoder, decode_answer,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_serial::{SerialPortBuilderExt, SerialStream};

async fn simulator(dir: &Path) -> SimulatorHandle {
    let config = SimConfig {
        rate_hz: 10.0,
        seed: 3,
        link_dir: dir.to_owned(),
        ..SimConfig::default()
    };
    simulator::start(config).await.expect("simulator starts")
}

fn open(path: &Path, baud: u32) -> SerialStream {
    tokio_serial::new(path.to_string_lossy(), baud)
        .open_native_async()
        .expect("the pty opens like a serial port")
}

/// Reads until `count` frames have been decoded (10 s at most).
async fn frames(port: &mut SerialStream, count: usize) -> (Vec<DataFrame>, FrameDecoder) {
    let mut decoder = FrameDecoder::default();
    let mut frames = Vec::new();
    let mut buf = [0u8; 1024];
    while frames.len() < count {
        let n = tokio::time::timeout(Duration::from_secs(10), port.read(&mut buf))
            .await
            .expect("bytes within 10 s")
            .expect("read");
        assert!(n > 0, "end of file on the port");
        decoder.push(&buf[..n]);
        frames.extend(decoder.frames());
    }
    (frames, decoder)
}

fn mark(frame: &DataFrame) -> i64 {
    frame.time_mark.to_utc().expect("calendar time").timestamp()
}

#[tokio::test]
async fn frames_arrive_on_the_pty_and_continue_after_the_port_is_reopened() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sim = simulator(dir.path()).await;
    let link = sim.lemi_pty_path().to_owned();
    assert_eq!(link, dir.path().join("taratura-sim-lemi025"));
    let device = sim.lemi_pty_device().expect("a pty");
    assert_eq!(std::fs::read_link(&link).expect("symlink"), device);

    let mut port = open(&link, 57600);
    let (first, _) = frames(&mut port, 3).await;
    for pair in first.windows(2) {
        assert_eq!(mark(&pair[1]), mark(&pair[0]) + 1);
    }
    assert!(sim.control().state().lemi_port.pc_connected);
    drop(port);
    tokio::time::sleep(Duration::from_millis(400)).await;
    let state = sim.control().state();
    assert!(!state.lemi_port.pc_connected);
    assert_eq!(state.lemi_port.pc_closes, 1);
    // Frames kept coming while nobody listened: lost, as on a serial line.
    assert!(state.lemi_port.bytes_lost > 0, "{:?}", state.lemi_port);

    let mut port = open(&link, 57600);
    let (again, decoder) = frames(&mut port, 3).await;
    // The stale rest of the old stream was flushed: at most a partial frame is skipped.
    assert!(decoder.stats().skipped_bytes < 153, "{:?}", decoder.stats());
    assert!(
        mark(&again[0]) >= mark(&first[2]) + 3,
        "time went on meanwhile"
    );
    for pair in again.windows(2) {
        assert_eq!(mark(&pair[1]), mark(&pair[0]) + 1);
    }
    sim.shutdown().await;
    assert!(std::fs::symlink_metadata(&link).is_err(), "link removed");
}

#[tokio::test]
async fn commands_are_answered_through_the_pty() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sim = simulator(dir.path()).await;
    let mut port = open(sim.lemi_pty_path(), 57600);
    frames(&mut port, 1).await;
    port.write_all(&Command::StopAcquisition.encode())
        .await
        .expect("write");
    // Let the last frame arrive, then expect silence and the answer alone.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mut junk = [0u8; 4096];
    while let Ok(Ok(n)) =
        tokio::time::timeout(Duration::from_millis(100), port.read(&mut junk)).await
    {
        assert!(n > 0);
    }
    port.write_all(&Command::ReadConfig.encode())
        .await
        .expect("write");
    let mut answer = Vec::new();
    let mut buf = [0u8; 64];
    let decoded = loop {
        let n = tokio::time::timeout(Duration::from_secs(5), port.read(&mut buf))
            .await
            .expect("answer within 5 s")
            .expect("read");
        answer.extend_from_slice(&buf[..n]);
        if let Ok((decoded, _)) = decode_answer(CommandCode::ReadConfig, &answer) {
            break decoded;
        }
    };
    assert_eq!(decoded, Answer::Config { serial_number: 22 });
    sim.shutdown().await;
}

#[tokio::test]
async fn hang_up_removes_the_port_and_a_new_pty_appears_behind_the_same_path() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sim = simulator(dir.path()).await;
    let link = sim.lemi_pty_path().to_owned();
    assert!(sim.lemi_pty_device().is_some());
    let mut port = open(&link, 57600);
    frames(&mut port, 2).await;
    sim.control()
        .inject(Fault::HangUp { seconds: 1.0 })
        .expect("valid fault");
    // The open port sees the line die: end of file or an I/O error.
    let mut buf = [0u8; 1024];
    let ended = tokio::time::timeout(Duration::from_secs(5), async {
        loop {
            match port.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(_) => {}
            }
        }
    })
    .await;
    assert!(ended.is_ok(), "the port never hung up");
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "the port disappeared"
    );
    assert_eq!(sim.lemi_pty_device(), None);
    drop(port);
    // It comes back behind the same path.
    let mut waited = Duration::ZERO;
    while std::fs::symlink_metadata(&link).is_err() {
        assert!(waited < Duration::from_secs(5), "the port never came back");
        tokio::time::sleep(Duration::from_millis(50)).await;
        waited += Duration::from_millis(50);
    }
    let new_device = sim.lemi_pty_device().expect("a new pty");
    assert_eq!(std::fs::read_link(&link).expect("symlink"), new_device);
    let mut port = open(&link, 57600);
    let (after, _) = frames(&mut port, 2).await;
    assert_eq!(mark(&after[1]), mark(&after[0]) + 1);
    assert_eq!(sim.control().state().faults.counters.hang_ups, 1);
    sim.shutdown().await;
}

#[tokio::test]
async fn gsm90_lines_parse_and_read_total_field_plus_site_difference() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sim = simulator(dir.path()).await;
    assert_eq!(sim.gsm_pty_path(), dir.path().join("taratura-sim-gsm90"));
    let mut port = open(sim.gsm_pty_path(), 115_200);
    let mut text = String::new();
    let mut buf = [0u8; 512];
    while text.matches("\r\n").count() < 6 {
        let n = tokio::time::timeout(Duration::from_secs(10), port.read(&mut buf))
            .await
            .expect("lines within 10 s")
            .expect("read");
        text.push_str(std::str::from_utf8(&buf[..n]).expect("ASCII"));
    }
    let expected_f = sim.control().state().reference_f_nt;
    // The first line may be cut (the port opened mid-line): use complete lines after it.
    let lines: Vec<&str> = text
        .split("\r\n")
        .skip(1)
        .filter(|l| !l.is_empty())
        .collect();
    let mut previous: Option<f64> = None;
    for line in &lines[..4] {
        let fields: Vec<&str> = line.split(' ').collect();
        assert_eq!(fields.len(), 3, "{line:?}");
        let (time, f, quality) = (fields[0], fields[1], fields[2]);
        assert_eq!(time.len(), 8, "hhmmss.s: {line:?}");
        assert_eq!(&time[6..], ".0");
        let seconds: f64 = time[..2].parse::<f64>().expect("hh") * 3600.0
            + time[2..4].parse::<f64>().expect("mm") * 60.0
            + time[4..].parse::<f64>().expect("ss.s");
        if let Some(previous) = previous {
            assert_eq!((seconds - previous).rem_euclid(86_400.0), 1.0, "{line:?}");
        }
        previous = Some(seconds);
        let f: f64 = f.parse().expect("F");
        // |F| + ΔF, noise 0.02 nT rms, a few seconds of daily variation.
        assert!((f - expected_f).abs() < 0.2, "{f} vs {expected_f}");
        assert_eq!(quality, "99");
    }
    sim.shutdown().await;
}
