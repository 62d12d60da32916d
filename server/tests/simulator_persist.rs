//! `taratura simulate --state-file`: the simulated instrument survives a `kill -9` of the
//! process that simulates it, as a real one survives a crash of the server: the coefficients
//! written to its flash, its DAC codes, its acquisition mode, the sensor's orientation come
//! back, and simulated time does not go backwards.

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::time::Duration;

use chrono::{DateTime, Utc};
use serde_json::{Value, json};
use taratura_server::simulator::Truth;
use taratura_shared::Axis;
use taratura_shared::protocol::{
    AcquisitionMode, Answer, Command, CommandCode, FrameDecoder, decode_answer,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_serial::{SerialPortBuilderExt, SerialStream};

/// A running `taratura simulate`.
struct Simulator {
    child: Child,
    lemi: PathBuf,
    control: SocketAddr,
}

impl Simulator {
    /// Starts it at 20 frames per wall second (the simulation runs ahead of the wall clock)
    /// and reads its banner.
    fn start(dir: &Path) -> Self {
        let mut child = Process::new(env!("CARGO_BIN_EXE_taratura"))
            .args(["simulate", "--rate", "20", "--seed", "3", "--link-dir"])
            .arg(dir)
            .arg("--state-file")
            .arg(dir.join("state.json"))
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start taratura simulate");
        let stdout = child.stdout.take().expect("piped stdout");
        let mut lines = BufReader::new(stdout).lines();
        let mut next = |prefix: &str| {
            let line = lines.next().expect("a banner line").expect("read stdout");
            line.strip_prefix(prefix)
                .unwrap_or_else(|| panic!("{prefix:?} expected, got {line:?}"))
                .to_owned()
        };
        let lemi = PathBuf::from(next("lemi025 pty: "));
        next("gsm90 pty: ");
        let control = next("control: http://").parse().expect("an address");
        Self {
            child,
            lemi,
            control,
        }
    }

    /// `kill -9`: no chance to save anything on the way out.
    fn kill(mut self) {
        self.child.kill().expect("SIGKILL");
        self.child.wait().expect("reaped");
    }

    /// One HTTP request to the control interface; the status and the JSON answer.
    fn call(&self, method: &str, path: &str, body: Option<Value>) -> (u16, Value) {
        http::call(self.control, method, path, body)
    }

    fn state(&self) -> Value {
        let (status, state) = self.call("GET", "/state", None);
        assert_eq!(status, 200, "{state}");
        state
    }
}

/// Just enough HTTP/1.1 for the control interface (in its own module: `std::io::Write` and
/// tokio's `AsyncWriteExt` both name `write_all`).
mod http {
    use std::io::{Read, Write};
    use std::net::{SocketAddr, TcpStream};
    use std::time::Duration;

    use serde_json::Value;

    pub fn call(
        address: SocketAddr,
        method: &str,
        path: &str,
        body: Option<Value>,
    ) -> (u16, Value) {
        let body = body.map(|b| b.to_string()).unwrap_or_default();
        let mut stream = TcpStream::connect(address).expect("connect");
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .expect("timeout");
        write!(
            stream,
            "{method} {path} HTTP/1.1\r\nHost: sim\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        )
        .expect("send");
        let mut response = String::new();
        stream.read_to_string(&mut response).expect("answer");
        let (head, json) = response.split_once("\r\n\r\n").expect("head and body");
        let status = head
            .split(' ')
            .nth(1)
            .and_then(|code| code.parse().ok())
            .expect("a status");
        (status, serde_json::from_str(json).expect("a JSON body"))
    }
}

fn open(path: &Path) -> SerialStream {
    tokio_serial::new(path.to_string_lossy(), 57600)
        .open_native_async()
        .expect("the pty opens like a serial port")
}

/// The time marks of the next `count` frames.
async fn frame_marks(port: &mut SerialStream, count: usize) -> Vec<i64> {
    let mut decoder = FrameDecoder::default();
    let mut marks = Vec::new();
    let mut buf = [0u8; 1024];
    while marks.len() < count {
        let n = tokio::time::timeout(Duration::from_secs(10), port.read(&mut buf))
            .await
            .expect("frames within 10 s")
            .expect("read");
        decoder.push(&buf[..n]);
        marks.extend(
            decoder
                .frames()
                .map(|frame| frame.time_mark.to_utc().expect("calendar time").timestamp()),
        );
    }
    marks
}

/// Sends a command and returns its answer (acquisition stopped: nothing else on the line).
async fn ask(port: &mut SerialStream, command: Command, code: CommandCode) -> Answer {
    port.write_all(&command.encode()).await.expect("write");
    let mut received = Vec::new();
    let mut buf = [0u8; 256];
    loop {
        let n = tokio::time::timeout(Duration::from_secs(5), port.read(&mut buf))
            .await
            .expect("an answer within 5 s")
            .expect("read");
        received.extend_from_slice(&buf[..n]);
        if let Ok((answer, _)) = decode_answer(code, &received) {
            return answer;
        }
    }
}

/// Stops acquisition and waits until the last frames have arrived.
async fn stop(port: &mut SerialStream) {
    port.write_all(&Command::StopAcquisition.encode())
        .await
        .expect("write");
    let mut junk = [0u8; 4096];
    while let Ok(Ok(n)) =
        tokio::time::timeout(Duration::from_millis(300), port.read(&mut junk)).await
    {
        assert!(n > 0, "end of file on the port");
    }
}

fn time(value: &Value) -> DateTime<Utc> {
    value
        .as_str()
        .and_then(|text| DateTime::parse_from_rfc3339(text).ok())
        .map(|time| time.with_timezone(&Utc))
        .unwrap_or_else(|| panic!("a time, got {value}"))
}

#[tokio::test]
async fn the_instrument_comes_back_as_it_was_after_kill_9() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sim = Simulator::start(dir.path());
    let mut port = open(&sim.lemi);
    frame_marks(&mut port, 2).await;

    // A calibration writes coefficients and sets a DAC; the operator mounts the sensor.
    stop(&mut port).await;
    let mut block = Truth::default().stored_coefficients().to_protocol_block();
    block[11] *= 1.0123; // K1z
    let written = ask(
        &mut port,
        Command::SetCoefficients2(block),
        CommandCode::SetCoefficients2,
    )
    .await;
    assert_eq!(written, Answer::Coefficients2Set);
    let mode = ask(
        &mut port,
        Command::SetAcquisitionMode(AcquisitionMode::Pc),
        CommandCode::SetCoefficients1,
    )
    .await;
    assert_eq!(mode, Answer::AcquisitionModeSet(AcquisitionMode::Pc));
    port.write_all(&Command::StartAcquisition.encode())
        .await
        .expect("write");
    frame_marks(&mut port, 1).await;
    port.write_all(
        &Command::SetDac {
            axis: Axis::Z,
            code: 4321,
        }
        .encode(),
    )
    .await
    .expect("write");
    // Off any preset: a turn and a brass-screw tilt.
    let (status, _) = sim.call(
        "POST",
        "/rotate",
        Some(json!({"axis": "z", "degrees": 17.5})),
    );
    assert_eq!(status, 200);
    let (status, mounted) = sim.call("POST", "/tilt", Some(json!({"about": "x", "arcmin": 3.25})));
    assert_eq!(status, 200, "{mounted}");
    // Two more wall seconds at rate 20: the simulation is well ahead of the wall clock.
    let seen = frame_marks(&mut port, 40).await;
    let before = sim.state();
    assert_eq!(before["dac_codes"][2], json!(4321), "{before}");
    assert_eq!(before["acquisition_mode"], json!(2));
    assert!(time(&before["virtual_time"]) > Utc::now() + chrono::Duration::seconds(30));
    let last_mark = *seen.iter().max().expect("frames");

    drop(port);
    sim.kill();
    assert!(
        dir.path().join("state.json").exists(),
        "saved while running"
    );

    let sim = Simulator::start(dir.path());
    let after = sim.state();
    for key in [
        "dac_codes",
        "stored_coefficients",
        "recording",
        "acquisition_mode",
    ] {
        assert_eq!(after[key], before[key], "{key}");
    }
    assert_eq!(
        after["orientation"]["matrix"],
        mounted["orientation"]["matrix"]
    );
    assert_eq!(after["orientation"]["preset"], Value::Null);
    // Not reset to the wall clock (30 s and more behind), nor back before the last frames.
    assert!(
        time(&after["virtual_time"]) >= time(&before["virtual_time"]),
        "{} then {}",
        before["virtual_time"],
        after["virtual_time"]
    );
    let mut port = open(&sim.lemi);
    let marks = frame_marks(&mut port, 2).await;
    assert!(
        marks.iter().all(|&mark| mark > last_mark),
        "{marks:?} after {last_mark}"
    );
    drop(port);
    sim.kill();
}
