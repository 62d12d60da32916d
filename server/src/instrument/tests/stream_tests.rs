//! The session on a stream written by the test: frames published with their values and
//! bytes, resynchronisation, end of the line, silence.

use std::time::Duration;

use taratura_shared::api::LinkState;
use taratura_shared::protocol::{DataFrame, FRAME_LEN};
use tokio::io::AsyncWriteExt;
use tokio::sync::mpsc;

use super::support::{next_frame, test_frame, wait_status};
use crate::instrument::codec::LemiCodec;
use crate::instrument::publish::Published;
use crate::instrument::session::run_session;
use crate::instrument::{DriverCommand, InstrumentError, SessionConfig, SessionEnd, spawn_on_io};

const WITHIN: Duration = Duration::from_secs(10);

#[tokio::test(start_paused = true)]
async fn frames_are_broadcast_with_decoded_values_and_raw_bytes() {
    let (mut instrument, driver_end) = tokio::io::duplex(4096);
    let handle = spawn_on_io(driver_end, "duplex", SessionConfig::default());
    let mut frames = handle.frames();
    let sent: Vec<DataFrame> = (0..3)
        .map(|n| test_frame(n, [1200, -340, 25_000]))
        .collect();
    for frame in &sent {
        instrument.write_all(&frame.encode()).await.expect("write");
    }
    for (i, frame) in sent.iter().enumerate() {
        let received = next_frame(&mut frames, WITHIN).await;
        assert_eq!(received.raw, frame.encode());
        assert_eq!(received.frame, *frame);
        assert_eq!(received.stats.frames, i as u64 + 1);
        assert_eq!(received.stats.skipped_bytes, 0);
    }
    let first = test_frame(0, [0; 3]);
    // The values decoded, in physical units, for frame 0.
    assert_eq!(first.variations_nt()[0], [20_500.0, -1_250.0, 43_750.0]);
    let status = handle.status();
    assert!(status.recording);
    assert_eq!(status.dac, Some([1200, -340, 25_000]));
    assert_eq!(status.station, Some(7));
    assert_eq!(status.gps.as_deref(), Some("A"));
    assert_eq!(status.mode, Some(2));
    assert_eq!(status.supply_v, Some(12.4));
    assert_eq!(status.temp_sensor_c, Some(21.52));
    assert_eq!(status.temp_electronics_c, Some(23.75));
    assert_eq!(status.counters.frames, 3);
    assert!(status.last_frame_at.is_some());
    assert!(matches!(status.link, LinkState::Connected { .. }));
}

#[tokio::test(start_paused = true)]
async fn corrupt_bytes_mid_stream_cost_only_the_corrupted_frame() {
    let (mut instrument, driver_end) = tokio::io::duplex(8192);
    let handle = spawn_on_io(driver_end, "duplex", SessionConfig::default());
    let mut frames = handle.frames();
    let f: Vec<[u8; FRAME_LEN]> = (0..6).map(|n| test_frame(n, [0; 3]).encode()).collect();
    let garbage: Vec<u8> = (0..37u8).map(|i| i.wrapping_mul(97) | 0x80).collect();
    let mut stream = Vec::new();
    stream.extend_from_slice(&f[0]);
    stream.extend_from_slice(&f[1]);
    stream.extend_from_slice(&garbage);
    stream.extend_from_slice(&f[2]);
    // Frame 3 hit by a burst of noise: bytes 60..90 overwritten, so its readings are not
    // finite and its mode byte still looks fine — it must be dropped, not frame 4.
    let mut hit = f[3];
    hit[60..90].fill(0xFF);
    stream.extend_from_slice(&hit);
    stream.extend_from_slice(&f[4]);
    stream.extend_from_slice(&f[5]);
    for piece in stream.chunks(100) {
        instrument.write_all(piece).await.expect("write");
    }
    let mut got = Vec::new();
    for _ in 0..5 {
        got.push(next_frame(&mut frames, WITHIN).await);
    }
    let raws: Vec<[u8; FRAME_LEN]> = got.iter().map(|r| r.raw).collect();
    assert_eq!(raws, vec![f[0], f[1], f[2], f[4], f[5]]);
    let stats = got[4].stats;
    assert_eq!(stats.frames, 5);
    assert_eq!(stats.skipped_bytes, 37 + 153);
    assert_eq!(stats.resyncs, 2);
    let status = handle.status();
    assert_eq!(status.counters.frames, 5);
    assert_eq!(status.counters.resyncs, 2);
}

#[tokio::test(start_paused = true)]
async fn end_of_file_ends_the_session_with_its_reason() {
    let (mut instrument, driver_end) = tokio::io::duplex(4096);
    let published = Published::new("duplex");
    let (_sender, mut requests) = mpsc::channel(4);
    let mut codec = LemiCodec::default();
    let config = SessionConfig::default();
    let frame = test_frame(0, [0; 3]).encode();
    instrument.write_all(&frame).await.expect("write");
    // And the first 50 bytes of another frame, cut short by the end of the line.
    instrument.write_all(&frame[..50]).await.expect("write");
    drop(instrument);
    let end = run_session(driver_end, &mut codec, &published, &mut requests, &config).await;
    assert_eq!(end, SessionEnd::Eof);
    assert_eq!(end.to_string(), "the port was closed (end of file)");
    let stats = codec.stats();
    assert_eq!((stats.frames, stats.skipped_bytes), (1, 50));
    assert_eq!(published.status().counters.skipped_bytes, 50);
}

#[tokio::test(start_paused = true)]
async fn after_the_end_commands_fail_fast_naming_the_port() {
    let (instrument, driver_end) = tokio::io::duplex(4096);
    let handle = spawn_on_io(driver_end, "/dev/ttyTEST", SessionConfig::default());
    let mut status = handle.status_changes();
    drop(instrument);
    let seen = wait_status(&mut status, WITHIN, "disconnected", |s| {
        matches!(s.link, LinkState::Disconnected { .. })
    })
    .await;
    let LinkState::Disconnected { reason, .. } = seen.link else {
        unreachable!("waited for it")
    };
    assert_eq!(reason, "/dev/ttyTEST: the port was closed (end of file)");
    let error = handle
        .execute(DriverCommand::ReadConfig)
        .await
        .expect_err("not connected");
    assert_eq!(
        error,
        InstrumentError::NotConnected {
            port: "/dev/ttyTEST".to_string(),
            reason: reason.clone()
        }
    );
    assert!(
        error
            .to_string()
            .starts_with("the instrument on /dev/ttyTEST is not connected")
    );
}

#[tokio::test(start_paused = true)]
async fn the_session_ends_when_every_handle_is_dropped() {
    let (_instrument, driver_end) = tokio::io::duplex(4096);
    let published = Published::new("duplex");
    let (sender, mut requests) = mpsc::channel(4);
    let mut codec = LemiCodec::default();
    drop(sender);
    let end = run_session(
        driver_end,
        &mut codec,
        &published,
        &mut requests,
        &SessionConfig::default(),
    )
    .await;
    assert_eq!(end, SessionEnd::HandlesDropped);
}

#[tokio::test(start_paused = true)]
async fn silence_while_recording_is_reported_and_healed_by_the_next_frame() {
    let (mut instrument, driver_end) = tokio::io::duplex(4096);
    let handle = spawn_on_io(driver_end, "duplex", SessionConfig::default());
    let mut frames = handle.frames();
    let mut status = handle.status_changes();
    instrument
        .write_all(&test_frame(0, [0; 3]).encode())
        .await
        .expect("write");
    let last = next_frame(&mut frames, WITHIN).await;
    let started = tokio::time::Instant::now();
    let silent = wait_status(&mut status, WITHIN, "silence reported", |s| {
        matches!(s.link, LinkState::Disconnected { .. })
    })
    .await;
    // The default silence timeout is 5 s (paused clock: exact).
    assert_eq!(started.elapsed(), Duration::from_secs(5));
    assert!(!silent.recording);
    let LinkState::Disconnected { reason, .. } = &silent.link else {
        unreachable!("waited for it")
    };
    assert!(
        reason.starts_with("no data from the instrument on duplex for 5 s"),
        "{reason}"
    );
    assert_eq!(silent.gaps.len(), 1);
    assert_eq!(silent.gaps[0].from, last.received_at);
    assert_eq!(silent.gaps[0].to, None);

    instrument
        .write_all(&test_frame(9, [0; 3]).encode())
        .await
        .expect("write");
    let resumed = next_frame(&mut frames, WITHIN).await;
    let healed = handle.status();
    assert!(healed.recording);
    assert!(matches!(healed.link, LinkState::Connected { .. }));
    assert_eq!(healed.gaps.len(), 1);
    assert_eq!(healed.gaps[0].to, Some(resumed.received_at));
}

#[tokio::test(start_paused = true)]
async fn a_line_lost_during_a_command_fails_it_and_ends_the_session() {
    use tokio::io::AsyncReadExt;

    use crate::instrument::{Restart, Step};

    let (mut instrument, driver_end) = tokio::io::duplex(4096);
    let handle = spawn_on_io(driver_end, "duplex", SessionConfig::default());
    let mut status = handle.status_changes();
    instrument
        .write_all(&test_frame(0, [0; 3]).encode())
        .await
        .expect("write");
    wait_status(&mut status, WITHIN, "recording", |s| s.recording).await;
    let command = tokio::spawn({
        let handle = handle.clone();
        async move { handle.execute(DriverCommand::ReadCoefficients).await }
    });
    // The instrument receives the stop, then the line goes away.
    let mut stop = [0u8; 2];
    instrument
        .read_exact(&mut stop)
        .await
        .expect("the stop command");
    assert_eq!(stop, [0x3D, 0x38]);
    drop(instrument);
    let error = command
        .await
        .expect("command task")
        .expect_err("the line is gone");
    assert_eq!(
        error,
        InstrumentError::StepFailed {
            operation: "read coefficients",
            step: Step::StopAcquisition,
            source: Box::new(InstrumentError::LinkLost {
                reason: "the port was closed (end of file)".to_string()
            }),
            restart: Restart::LinkLost,
        }
    );
    let ended = wait_status(&mut status, WITHIN, "disconnected", |s| {
        matches!(s.link, LinkState::Disconnected { .. })
    })
    .await;
    assert!(!ended.recording);
    assert_eq!(
        ended.gaps.len(),
        1,
        "the stop never completed, the link loss opens the gap"
    );
}
