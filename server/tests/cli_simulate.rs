//! Black-box tests of `taratura simulate`: the real binary, its printed paths, a serial port
//! opened on them, the control interface, Ctrl-C.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use taratura_shared::protocol::FrameDecoder;
use tokio::io::AsyncReadExt;
use tokio_serial::SerialPortBuilderExt;

struct Running {
    child: Child,
    lemi: PathBuf,
    gsm: PathBuf,
    control: String,
}

/// Starts the simulator and reads its three lines.
fn simulate(link_dir: &std::path::Path) -> Running {
    let mut child = Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args([
            "simulate",
            "--rate",
            "10",
            "--seed",
            "2",
            "--control",
            "127.0.0.1:0",
        ])
        .arg("--link-dir")
        .arg(link_dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary runs");
    let stdout = child.stdout.take().expect("piped stdout");
    let mut lines = BufReader::new(stdout).lines();
    let mut next = |prefix: &str| {
        let line = lines.next().expect("a line").expect("UTF-8");
        line.strip_prefix(prefix)
            .unwrap_or_else(|| panic!("{line:?} does not start with {prefix:?}"))
            .to_owned()
    };
    let lemi = PathBuf::from(next("lemi025 pty: "));
    let gsm = PathBuf::from(next("gsm90 pty: "));
    let control = next("control: http://");
    Running {
        child,
        lemi,
        gsm,
        control,
    }
}

fn http_get(address: &str, path: &str) -> serde_json::Value {
    let mut stream = std::net::TcpStream::connect(address).expect("control listens");
    write!(
        stream,
        "GET {path} HTTP/1.1\r\nHost: {address}\r\nConnection: close\r\n\r\n"
    )
    .expect("request");
    let mut response = String::new();
    std::io::Read::read_to_string(&mut stream, &mut response).expect("response");
    let (head, body) = response.split_once("\r\n\r\n").expect("HTTP response");
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    serde_json::from_str(body).expect("JSON body")
}

#[test]
fn prints_the_ports_serves_frames_and_control_and_stops_on_ctrl_c() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut running = simulate(dir.path());
    assert_eq!(running.lemi, dir.path().join("taratura-sim-lemi025"));
    assert_eq!(running.gsm, dir.path().join("taratura-sim-gsm90"));
    assert!(
        std::fs::read_link(&running.lemi)
            .expect("a symlink")
            .starts_with("/dev/pts")
    );

    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let frames = runtime.block_on(async {
        let mut port = tokio_serial::new(running.lemi.to_string_lossy(), 57600)
            .open_native_async()
            .expect("port opens");
        let mut decoder = FrameDecoder::default();
        let mut frames = Vec::new();
        let mut buf = [0u8; 1024];
        while frames.len() < 3 {
            let n = tokio::time::timeout(Duration::from_secs(10), port.read(&mut buf))
                .await
                .expect("bytes within 10 s")
                .expect("read");
            decoder.push(&buf[..n]);
            frames.extend(decoder.frames());
        }
        frames
    });
    assert_eq!(frames[0].station, 3);

    let state = http_get(&running.control, "/state");
    assert_eq!(state["seed"], serde_json::json!(2));
    assert_eq!(state["rate"], serde_json::json!(10.0));
    assert!(state["firmware"]["frames"].as_u64().expect("count") >= 3);

    kill(Pid::from_raw(running.child.id() as i32), Signal::SIGINT).expect("signal");
    let status = running.child.wait().expect("exits");
    assert!(status.success(), "{status}");
    assert!(
        std::fs::symlink_metadata(&running.lemi).is_err(),
        "links removed"
    );
    assert!(
        std::fs::symlink_metadata(&running.gsm).is_err(),
        "links removed"
    );
}

#[test]
fn bad_arguments_fail_with_one_line_naming_the_problem() {
    let dir = tempfile::tempdir().expect("temp dir");
    let truth = dir.path().join("truth.toml");
    std::fs::write(&truth, "[reference]\nquality = 120\n").expect("write");
    let output = Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(["simulate", "--link-dir"])
        .arg(dir.path())
        .arg("--truth")
        .arg(&truth)
        .output()
        .expect("runs");
    assert!(!output.status.success());
    let stderr = String::from_utf8(output.stderr).expect("UTF-8");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("reference.quality is 120"), "{stderr}");
    assert!(output.stdout.is_empty());

    let output = Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(["simulate", "--rate", "0", "--link-dir"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert!(!output.status.success());
    let stderr = String::from_utf8(output.stderr).expect("UTF-8");
    assert!(stderr.contains("rate is 0"), "{stderr}");
}

#[test]
fn print_truth_writes_a_complete_truth_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let partial = dir.path().join("partial.toml");
    std::fs::write(&partial, "[site]\ninclination_deg = 60.0\n").expect("write");
    let output = Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(["simulate", "--print-truth", "--truth"])
        .arg(&partial)
        .output()
        .expect("runs");
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).expect("UTF-8");
    assert!(text.contains("inclination_deg = 60.0"), "{text}");
    assert!(text.contains("k1_true = ["), "{text}");
    assert!(text.contains("site_difference_nt = 1.5"), "{text}");
}
