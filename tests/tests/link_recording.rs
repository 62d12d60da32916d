//! The raw stream recorded as LemiBin (MagPy's raw LEMI-025 format) by the running server.

use std::time::Duration;

use serde_json::Value;
use taratura_shared::protocol::{DataFrame, LemiBinHeader, LemiBinReader};
use taratura_tests::server::{TaraturaServer, taratura_bin};

const WAIT: Duration = Duration::from_secs(20);

#[tokio::test]
async fn the_lemibin_file_has_the_exact_header_and_169_byte_records() {
    let mut server = TaraturaServer::simulated(10.0, &["--sensor-id", "LEMI025_22_0003"]).await;
    let admin = server.admin().await;
    admin
        .wait_status(WAIT, "frames", |s: &Value| {
            s["counters"]["frames"].as_u64().unwrap_or(0) >= 20
        })
        .await;
    // The operator can see the recording works: the file, the count, no error.
    let (code, health) = admin.get("/api/recording").await;
    assert_eq!(code, 200, "{health}");
    assert_eq!(health["failing"], false, "{health}");
    assert!(health["recorded"].as_u64().unwrap_or(0) >= 1, "{health}");
    let today = chrono::Utc::now().format("%Y-%m-%d").to_string();
    assert!(
        health["file"]
            .as_str()
            .is_some_and(|f| f.ends_with(&format!("LEMI025_22_0003_{today}.bin"))),
        "{health}"
    );
    // The file grows ten times a second while the server runs: stop it (as a service manager
    // would) so the reads below and `taratura decode` see the same, final bytes. Stopping must
    // also leave no torn record behind.
    let status = server.terminate().await;
    assert!(status.success(), "taratura exited with {status} on SIGTERM");
    let dir = server.data_dir().join("recordings");
    let files: Vec<_> = std::fs::read_dir(&dir)
        .expect("recordings folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let name = files[0]
        .file_name()
        .and_then(|n| n.to_str())
        .expect("name")
        .to_string();
    assert_eq!(name, format!("LEMI025_22_0003_{today}.bin"));

    let bytes = std::fs::read(&files[0]).expect("read recording");
    let header = LemiBinHeader::new("LEMI025_22_0003")
        .expect("header")
        .encode();
    assert_eq!(
        &bytes[..header.len()],
        b"LemiBin LEMI025_22_0003 [x,y,z,t1,t2] [X,Y,Z,T_sensor,T_elec] [nT,nT,nT,deg_C,deg_C] [0.001,0.001,0.001,100,100] <4cb6B8hb30f3BcBcc5hL 169\n"
    );
    assert_eq!(&bytes[..header.len()], header.as_bytes());
    let body = &bytes[header.len()..];
    assert_eq!(body.len() % 169, 0, "whole 169-byte records");
    let records = body.len() / 169;
    assert!(records >= 20, "{records} records");
    let mut previous: Option<chrono::DateTime<chrono::Utc>> = None;
    let mut jumps = 0;
    for (i, record) in body.chunks_exact(169).enumerate() {
        let raw: &[u8; 153] = record[..153].try_into().expect("153 bytes");
        let frame = DataFrame::decode(raw).unwrap_or_else(|e| panic!("record {i}: {e}"));
        assert_eq!(&raw[..4], b"L025");
        let mark = frame.time_mark.to_utc().expect("calendar time");
        if let Some(previous) = previous {
            let step = (mark - previous).num_seconds();
            assert!(step >= 1, "record {i} is not after the previous one");
            // The only holes: acquisition stopped while the server read the serial number and
            // the coefficients at start-up (the instrument's clock runs on).
            jumps += usize::from(step > 1);
        }
        previous = Some(mark);
        let year = i16::from_le_bytes([record[153], record[154]]);
        assert_eq!(
            i32::from(year) + 2000,
            chrono::Utc::now()
                .format("%Y")
                .to_string()
                .parse::<i32>()
                .expect("year")
        );
    }
    assert!(jumps <= 2, "{jumps} holes in the recording");
    let decoded = LemiBinReader::new(&bytes)
        .expect("reader")
        .filter(|r| r.is_ok())
        .count();
    assert_eq!(decoded, records);

    let out = std::process::Command::new(taratura_bin())
        .args(["decode", "--format", "lemibin"])
        .arg(&files[0])
        .output()
        .expect("taratura decode");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last: Value =
        serde_json::from_str(stdout.lines().last().expect("stats line")).expect("json");
    assert_eq!(last["stats"]["frames"].as_u64(), Some(records as u64));
    assert_eq!(stdout.lines().count(), records * 10 + 1);
}
