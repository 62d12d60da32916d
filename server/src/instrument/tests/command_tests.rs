//! Commands against the fake instrument: the firmware's rules, the exact bytes, stop →
//! command → start, retries and what is reported when a step fails.

use std::time::Duration;

use chrono::{TimeZone, Utc};
use taratura_shared::Axis;
use taratura_shared::coefficients::Coefficients;
use taratura_shared::protocol::{AcquisitionMode, Command, CommandCode, InstrumentTime};
use tokio::sync::mpsc;

use super::fake::{FakeConfig, Received, connect, spawn_fake};
use super::support::{next_frame, wait_status};
use crate::instrument::{
    DriverCommand, DriverReply, InstrumentError, Restart, SessionConfig, Step, spawn_on_io,
};

const WITHIN: Duration = Duration::from_secs(30);

/// Everything the fake received so far.
fn drain(received: &mut mpsc::UnboundedReceiver<Received>) -> Vec<Received> {
    std::iter::from_fn(|| received.try_recv().ok()).collect()
}

fn commands(received: &[Received]) -> Vec<Command> {
    received.iter().map(|r| r.command).collect()
}

#[tokio::test(start_paused = true)]
async fn dac_while_stopped_is_refused_and_nothing_is_sent() {
    let (handle, mut received) = connect(FakeConfig {
        recording: false,
        ..FakeConfig::default()
    })
    .await;
    let error = handle
        .execute(DriverCommand::SetDac {
            axis: Axis::Y,
            code: 100,
        })
        .await
        .expect_err("needs recording");
    assert_eq!(
        error,
        InstrumentError::NeedsRecording(
            "set DAC Y is only accepted while the instrument is recording: start acquisition first"
        )
    );
    // A command that is sent shows that the refused one never reached the line.
    let reply = handle.execute(DriverCommand::ReadConfig).await;
    assert_eq!(reply, Ok(DriverReply::Config { serial_number: 42 }));
    assert_eq!(commands(&drain(&mut received)), vec![Command::ReadConfig]);
}

#[tokio::test(start_paused = true)]
async fn dac_while_recording_sends_the_exact_bytes_and_shows_in_the_frames() {
    let (handle, mut received) = connect(FakeConfig::default()).await;
    let mut frames = handle.frames();
    let reply = handle
        .execute(DriverCommand::SetDac {
            axis: Axis::X,
            code: -1234,
        })
        .await;
    assert_eq!(reply, Ok(DriverReply::Done));
    let got = drain(&mut received);
    assert_eq!(got.len(), 1);
    // -1234 = 0xFB2E, little-endian.
    assert_eq!(got[0].bytes, vec![0x3D, 0x3D, 0x2E, 0xFB]);
    assert!(got[0].while_recording);
    let frame = next_frame(&mut frames, WITHIN).await;
    assert_eq!(frame.frame.dac_codes, [-1234, -340, 25_000]);
    assert_eq!(handle.status().dac, Some([-1234, -340, 25_000]));
}

#[tokio::test(start_paused = true)]
async fn read_coefficients_while_recording_stops_reads_and_starts() {
    let block = Coefficients::seed_example().to_protocol_block();
    let (handle, mut received) = connect(FakeConfig {
        coefficients: block,
        ..FakeConfig::default()
    })
    .await;
    let mut frames = handle.frames();
    let reply = handle.execute(DriverCommand::ReadCoefficients).await;
    assert_eq!(reply, Ok(DriverReply::Coefficients(block)));
    let got = drain(&mut received);
    assert_eq!(
        commands(&got),
        vec![
            Command::StopAcquisition,
            Command::ReadCoefficients2,
            Command::StartAcquisition
        ]
    );
    assert!(
        !got[1].while_recording,
        "0x36 must reach a stopped instrument"
    );
    let status = handle.status();
    assert!(status.recording);
    assert_eq!(
        status.coefficients,
        Some(Coefficients::from_protocol_block(block))
    );
    assert_eq!(
        status.coefficients.map(|c| c.k1x),
        Some(f64::from(2.116_684_f32))
    );
    // The stop is a gap in the data, closed by the first frame after the start.
    let resumed = next_frame(&mut frames, WITHIN).await;
    assert_eq!(status.gaps.len(), 1);
    assert_eq!(
        status.gaps[0].reason,
        "acquisition stopped to read coefficients"
    );
    let closed = handle.status().gaps[0].to;
    assert!(closed.is_some());
    assert!(closed <= Some(resumed.received_at));
}

#[tokio::test(start_paused = true)]
async fn read_coefficients_while_stopped_leaves_it_stopped() {
    let (handle, mut received) = connect(FakeConfig {
        recording: false,
        ..FakeConfig::default()
    })
    .await;
    let reply = handle.execute(DriverCommand::ReadCoefficients).await;
    assert_eq!(
        reply,
        Ok(DriverReply::Coefficients(
            FakeConfig::default().coefficients
        ))
    );
    assert_eq!(
        commands(&drain(&mut received)),
        vec![Command::ReadCoefficients2]
    );
    assert!(!handle.status().recording);
}

#[tokio::test(start_paused = true)]
async fn write_coefficients_writes_reads_back_and_returns_the_read_back() {
    let mut new_block = Coefficients::seed_example().to_protocol_block();
    new_block[9] = 2.125;
    // The fake stores K1y a little differently from what was sent: the reply must be what
    // the instrument holds, not what was written.
    let (handle, mut received) = connect(FakeConfig {
        alter_written: Some((10, 2.25)),
        ..FakeConfig::default()
    })
    .await;
    let reply = handle
        .execute(DriverCommand::WriteCoefficients(new_block))
        .await;
    let mut stored = new_block;
    stored[10] = 2.25;
    assert_eq!(reply, Ok(DriverReply::Coefficients(stored)));
    let got = drain(&mut received);
    assert_eq!(
        commands(&got),
        vec![
            Command::StopAcquisition,
            Command::SetCoefficients2(new_block),
            Command::ReadCoefficients2,
            Command::StartAcquisition
        ]
    );
    let write = &got[1].bytes;
    assert_eq!(write.len(), 84);
    assert_eq!(&write[..4], &[0x3D, 0x35, 0x00, 0x00]);
    assert_eq!(&write[4 + 9 * 4..4 + 10 * 4], &2.125f32.to_le_bytes());
    assert_eq!(
        handle.status().coefficients,
        Some(Coefficients::from_protocol_block(stored))
    );
}

#[tokio::test(start_paused = true)]
async fn replace_checks_the_held_set_and_writes_in_one_stop() {
    let held = FakeConfig::default().coefficients;
    let mut new_block = held;
    new_block[11] *= 1.0003;
    let (handle, mut received) = connect(FakeConfig::default()).await;
    let reply = handle
        .execute(DriverCommand::ReplaceCoefficients {
            expected: held,
            new: new_block,
        })
        .await;
    assert_eq!(reply, Ok(DriverReply::Coefficients(new_block)));
    assert_eq!(
        commands(&drain(&mut received)),
        vec![
            Command::StopAcquisition,
            Command::ReadCoefficients2,
            Command::SetCoefficients2(new_block),
            Command::ReadCoefficients2,
            Command::StartAcquisition
        ]
    );
    assert_eq!(
        handle.status().coefficients,
        Some(Coefficients::from_protocol_block(new_block))
    );
    assert!(handle.status().recording);
}

#[tokio::test(start_paused = true)]
async fn replace_writes_nothing_when_the_instrument_holds_another_set() {
    let held = FakeConfig::default().coefficients;
    let mut believed = held;
    believed[3] = 7.75;
    let (handle, mut received) = connect(FakeConfig::default()).await;
    let error = handle
        .execute(DriverCommand::ReplaceCoefficients {
            expected: believed,
            new: [0.5; 20],
        })
        .await
        .expect_err("the held set differs");
    let InstrumentError::StepFailed { step, restart, .. } = &error else {
        panic!("expected a failed step: {error}");
    };
    assert_eq!(
        (*step, restart),
        (Step::ReadBeforeWrite, &Restart::Restarted)
    );
    assert_eq!(
        error.root(),
        &InstrumentError::CoefficientsChanged {
            detail: "Ax2 expected 7.75 holds 4.5".to_string(),
        }
    );
    assert!(error.to_string().contains("nothing was written"), "{error}");
    assert!(error.wrote_nothing());
    // Read, not written; acquisition running again; the driver now knows the held set.
    assert_eq!(
        commands(&drain(&mut received)),
        vec![
            Command::StopAcquisition,
            Command::ReadCoefficients2,
            Command::StartAcquisition
        ]
    );
    assert_eq!(
        handle.status().coefficients,
        Some(Coefficients::from_protocol_block(held))
    );
}

#[tokio::test(start_paused = true)]
async fn after_a_write_without_read_back_the_old_set_is_no_longer_shown() {
    let held = FakeConfig::default().coefficients;
    let (handle, _received) = connect(FakeConfig {
        mute_after_write: vec![CommandCode::ReadCoefficients2],
        ..FakeConfig::default()
    })
    .await;
    let mut new_block = held;
    new_block[12] *= 1.0004;
    let error = handle
        .execute(DriverCommand::ReplaceCoefficients {
            expected: held,
            new: new_block,
        })
        .await
        .expect_err("the read-back is never answered");
    let InstrumentError::StepFailed { step, .. } = &error else {
        panic!("expected a failed step: {error}");
    };
    assert_eq!(*step, Step::ReadBack);
    // The write went out: the instrument may hold the new set, so the old one (read just
    // before) is not shown as its set any more, and the caller must keep its backup.
    assert!(!error.wrote_nothing());
    assert_eq!(handle.status().coefficients, None);
}

#[tokio::test(start_paused = true)]
async fn an_unanswered_read_is_retried_then_times_out_and_acquisition_restarts() {
    let (handle, mut received) = connect(FakeConfig {
        mute: vec![CommandCode::ReadCoefficients2],
        ..FakeConfig::default()
    })
    .await;
    let started = tokio::time::Instant::now();
    let error = handle
        .execute(DriverCommand::ReadCoefficients)
        .await
        .expect_err("never answered");
    assert_eq!(
        error,
        InstrumentError::StepFailed {
            operation: "read coefficients",
            step: Step::Command(CommandCode::ReadCoefficients2),
            source: Box::new(InstrumentError::Timeout {
                command: CommandCode::ReadCoefficients2,
                attempts: 3
            }),
            restart: Restart::Restarted,
        }
    );
    assert_eq!(
        error.to_string(),
        "read coefficients: read coefficients 2 (0x36) failed: no answer to read coefficients 2 \
         (0x36) after 3 attempts; acquisition was restarted"
    );
    assert_eq!(
        commands(&drain(&mut received)),
        vec![
            Command::StopAcquisition,
            Command::ReadCoefficients2,
            Command::ReadCoefficients2,
            Command::ReadCoefficients2,
            Command::StartAcquisition
        ]
    );
    // Three answer timeouts of 1.5 s at least.
    assert!(started.elapsed() >= Duration::from_millis(4500));
    assert!(handle.status().recording);
}

#[tokio::test(start_paused = true)]
async fn a_failed_read_back_is_reported_as_that_step() {
    let (handle, mut received) = connect(FakeConfig {
        mute: vec![CommandCode::ReadCoefficients2],
        ..FakeConfig::default()
    })
    .await;
    let error = handle
        .execute(DriverCommand::WriteCoefficients([0.5; 20]))
        .await
        .expect_err("read-back never answered");
    let InstrumentError::StepFailed { step, restart, .. } = &error else {
        panic!("expected a failed step: {error}");
    };
    assert_eq!((*step, restart), (Step::ReadBack, &Restart::Restarted));
    assert!(!error.wrote_nothing());
    assert_eq!(
        error.root(),
        &InstrumentError::Timeout {
            command: CommandCode::ReadCoefficients2,
            attempts: 3
        }
    );
    let got = commands(&drain(&mut received));
    assert_eq!(got[1], Command::SetCoefficients2([0.5; 20]));
    assert_eq!(got.last(), Some(&Command::StartAcquisition));
}

#[tokio::test(start_paused = true)]
async fn a_failed_restart_still_returns_what_the_command_did() {
    let (handle, _received) = connect(FakeConfig {
        mute: vec![CommandCode::StartAcquisition],
        ..FakeConfig::default()
    })
    .await;
    let error = handle
        .execute(DriverCommand::ReadConfig)
        .await
        .expect_err("restart never answered");
    assert_eq!(
        error,
        InstrumentError::RestartFailed {
            operation: "read config",
            reply: DriverReply::Config { serial_number: 42 },
            source: Box::new(InstrumentError::Timeout {
                command: CommandCode::StartAcquisition,
                attempts: 3
            }),
        }
    );
}

#[tokio::test(start_paused = true)]
async fn stop_is_confirmed_by_the_frames_ceasing_and_start_brings_them_back() {
    let (handle, mut received) = connect(FakeConfig::default()).await;
    let mut frames = handle.frames();
    assert_eq!(
        handle.execute(DriverCommand::Stop).await,
        Ok(DriverReply::Done)
    );
    let stopped = handle.status();
    assert!(!stopped.recording);
    assert_eq!(stopped.gaps.len(), 1);
    assert_eq!(stopped.gaps[0].to, None);
    // No frame for ten seconds.
    let silent = tokio::time::timeout(Duration::from_secs(10), frames.recv()).await;
    assert!(silent.is_err(), "a frame arrived after the stop");
    // Still stopped, and no silence alarm: the stop was deliberate.
    assert!(!handle.status().recording);
    assert!(matches!(
        handle.status().link,
        taratura_shared::api::LinkState::Connected { .. }
    ));

    assert_eq!(
        handle.execute(DriverCommand::Start).await,
        Ok(DriverReply::Done)
    );
    let status = handle.status();
    assert!(status.recording);
    assert!(status.gaps[0].to.is_some());
    assert_eq!(
        commands(&drain(&mut received)),
        vec![Command::StopAcquisition, Command::StartAcquisition]
    );
}

#[tokio::test(start_paused = true)]
async fn set_time_sends_the_given_time_and_checks_the_echo() {
    let (handle, mut received) = connect(FakeConfig {
        recording: false,
        ..FakeConfig::default()
    })
    .await;
    let time = Utc
        .with_ymd_and_hms(2025, 6, 30, 23, 59, 58)
        .single()
        .expect("valid");
    let expected = InstrumentTime::new(25, 6, 30, 23, 59, 58).expect("valid");
    let reply = handle.execute(DriverCommand::SetTime(time)).await;
    assert_eq!(reply, Ok(DriverReply::TimeSet(expected)));
    let got = drain(&mut received);
    assert_eq!(commands(&got), vec![Command::SetTime(expected)]);
    // The sheet's order: YY DD MM hh mm ss, BCD.
    assert_eq!(
        got[0].bytes,
        vec![0x3D, 0x32, 0x25, 0x30, 0x06, 0x23, 0x59, 0x58]
    );
}

#[tokio::test(start_paused = true)]
async fn set_time_while_recording_adds_the_time_spent_stopping() {
    let (handle, mut received) = connect(FakeConfig::default()).await;
    let time = Utc
        .with_ymd_and_hms(2025, 6, 30, 12, 0, 0)
        .single()
        .expect("valid");
    let reply = handle.execute(DriverCommand::SetTime(time)).await;
    let got = drain(&mut received);
    let Command::SetTime(sent) = got[1].command else {
        panic!("second command should set the time: {:?}", got[1].command);
    };
    assert_eq!(reply, Ok(DriverReply::TimeSet(sent)));
    // Stopping took the quiet period after the frame in flight plus the 1.2 s confirmation:
    // between 1 and 3 s with the default timings.
    let second = sent.second();
    assert!((1..=3).contains(&second), "sent {sent}");
    assert_eq!((sent.hour(), sent.minute()), (12, 0));
}

#[tokio::test(start_paused = true)]
async fn read_recorder_status_is_answered_amid_the_frames() {
    let (handle, mut received) = connect(FakeConfig::default()).await;
    let mut frames = handle.frames();
    let reply = handle.execute(DriverCommand::ReadRecorderStatus).await;
    assert_eq!(
        reply,
        Ok(DriverReply::RecorderStatus {
            mode: AcquisitionMode::Pc,
            supply_v: 12.4,
            recording: true
        })
    );
    assert_eq!(
        commands(&drain(&mut received)),
        vec![Command::ReadCoefficients1]
    );
    // The stream was never stopped.
    next_frame(&mut frames, Duration::from_millis(1100)).await;
    assert!(handle.status().gaps.is_empty());
}

#[tokio::test(start_paused = true)]
async fn read_recorder_status_needs_recording() {
    let (handle, mut received) = connect(FakeConfig {
        recording: false,
        ..FakeConfig::default()
    })
    .await;
    let error = handle
        .execute(DriverCommand::ReadRecorderStatus)
        .await
        .expect_err("needs recording");
    assert!(
        matches!(error, InstrumentError::NeedsRecording(message) if message.contains("start acquisition"))
    );
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert!(drain(&mut received).is_empty());
}

#[tokio::test(start_paused = true)]
async fn commands_queue_and_run_in_order() {
    let (handle, mut received) = connect(FakeConfig::default()).await;
    let a = handle.clone();
    let b = handle.clone();
    let (first, second) = tokio::join!(
        a.execute(DriverCommand::SetDac {
            axis: Axis::Z,
            code: 7
        }),
        b.execute(DriverCommand::ReadConfig)
    );
    assert_eq!(first, Ok(DriverReply::Done));
    assert_eq!(second, Ok(DriverReply::Config { serial_number: 42 }));
    assert_eq!(
        commands(&drain(&mut received)),
        vec![
            Command::SetDac {
                axis: Axis::Z,
                code: 7
            },
            Command::StopAcquisition,
            Command::ReadConfig,
            Command::StartAcquisition
        ]
    );
}

#[tokio::test(start_paused = true)]
async fn the_controller_is_shown_in_the_status() {
    let (handle, _received) = connect(FakeConfig::default()).await;
    let mut status = handle.status_changes();
    handle.set_controller(Some("maria".to_string()));
    let seen = wait_status(&mut status, WITHIN, "controller", |s| {
        s.controller.is_some()
    })
    .await;
    assert_eq!(seen.controller.as_deref(), Some("maria"));
    handle.set_controller(None);
    assert_eq!(handle.status().controller, None);
}

#[tokio::test(start_paused = true)]
async fn frames_during_a_stopped_command_mean_it_must_stop_and_restart_acquisition() {
    // The driver has seen no frame yet, so it believes the instrument stopped; the first
    // frame only comes after 2 s, while the (ignored) read is being retried.
    let (fake_end, driver_end) = tokio::io::duplex(8192);
    let mut received = spawn_fake(
        fake_end,
        FakeConfig {
            first_frame_after: Duration::from_secs(2),
            ..FakeConfig::default()
        },
    );
    let handle = spawn_on_io(driver_end, "fake", SessionConfig::default());
    let reply = handle.execute(DriverCommand::ReadCoefficients).await;
    assert_eq!(
        reply,
        Ok(DriverReply::Coefficients(
            FakeConfig::default().coefficients
        ))
    );
    let got = drain(&mut received);
    assert_eq!(
        commands(&got),
        vec![
            Command::ReadCoefficients2,
            Command::ReadCoefficients2,
            Command::StopAcquisition,
            Command::ReadCoefficients2,
            Command::StartAcquisition
        ]
    );
    assert!(got[0].while_recording && !got[3].while_recording);
    assert!(
        handle.status().recording,
        "it was recording, so it is started again"
    );
}
