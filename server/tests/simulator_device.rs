//! The simulated LEMI-025 over `tokio::io::duplex`: frames, the command table, faults.
//! Time is paused: the runtime jumps to the next frame instead of waiting for it.

use crate::support;

use std::time::Duration;

use support::{Bench, mean_variation, start_time};
use taratura_server::simulator::Fault;
use taratura_server::simulator::device::DeviceExit;
use taratura_shared::Axis;
use taratura_shared::protocol::{
    Answer, ChecksumAlgorithm, Command, CommandCode, FrameDecoder, GpsStatus,
};

#[tokio::test(start_paused = true)]
async fn frames_decode_and_their_time_marks_advance_one_second_per_frame() {
    let mut bench = Bench::new();
    let mut decoder = FrameDecoder::default();
    let mut frames = Vec::new();
    while frames.len() < 20 {
        bench.client.fill().await;
        decoder.push(&bench.client.raw);
        bench.client.raw.clear();
        frames.extend(decoder.frames());
    }
    assert_eq!(decoder.stats().skipped_bytes, 0);
    // Started at 12:00:00.2: the first frame is the 12:00:00 mark (sent at 12:00:00.7).
    for (k, frame) in frames.iter().enumerate() {
        let mark = frame.time_mark.to_utc().expect("calendar time").timestamp();
        assert_eq!(mark, start_time().timestamp() + k as i64);
        assert_eq!(frame.station, 3);
        assert_eq!(frame.gps, GpsStatus::Active);
        assert!(frame.checksum_matches(ChecksumAlgorithm::Sum8));
    }
    assert_eq!(frames[0].time_mark.to_string(), "2026-01-01 12:00:00");
    // After the power-on auto-compensation has settled, X and Z read within ±4 nT, and the
    // full field (variation − bias) is the field along each axis, within the stored K1
    // error (0.05 % of ≈ 39 000 nT) and the bias quantisation.
    let state = bench.control.state();
    let last = frames[19];
    for reading in last.variations_nt() {
        assert!(
            reading[0].abs() <= 4.0 && reading[2].abs() <= 4.0,
            "{reading:?}"
        );
    }
    let bias = last.bias_nt();
    let variation = last.variations_nt()[9];
    for axis in Axis::ALL {
        let a = axis.index();
        let full = variation[a] - bias[a];
        assert!(
            (full - state.sensor_field_nt[a]).abs() < 25.0,
            "axis {axis}: {full} vs {}",
            state.sensor_field_nt[a]
        );
    }
    assert_eq!(last.dac_codes, state.dac_codes);
}

#[tokio::test(start_paused = true)]
async fn dac_commands_apply_while_recording_and_are_ignored_while_stopped() {
    let mut bench = Bench::new();
    let client = &mut bench.client;
    let before = client.next_frame().await.dac_codes;
    client
        .send(Command::SetDac {
            axis: Axis::Y,
            code: 321,
        })
        .await;
    client.drain(Duration::from_millis(150)).await;
    let frame = client.next_frame().await;
    assert_eq!(frame.dac_codes, [before[0], 321, before[2]]);

    client.send(Command::StopAcquisition).await;
    client.drain(Duration::from_millis(200)).await;
    // Stopped: nothing is sent at all.
    assert_eq!(client.collect_for(Duration::from_secs(2)).await, 0);
    client
        .send(Command::SetDac {
            axis: Axis::Y,
            code: -999,
        })
        .await;
    assert_eq!(client.collect_for(Duration::from_millis(300)).await, 0);
    client.send(Command::StartAcquisition).await;
    assert_eq!(
        client.answer(CommandCode::StartAcquisition).await,
        Answer::Started
    );
    let frame = client.next_frame().await;
    assert_eq!(frame.dac_codes[1], 321);
    let state = bench.control.state();
    assert_eq!(state.firmware.dac_applied, 1);
    assert_eq!(state.firmware.dac_ignored, 1);
}

#[tokio::test(start_paused = true)]
async fn coefficients_are_read_only_while_stopped() {
    let mut bench = Bench::new();
    let stored = bench
        .control
        .truth()
        .stored_coefficients()
        .to_protocol_block();
    let client = &mut bench.client;
    client.next_frame().await;
    // While recording the read is ignored: only whole frames follow.
    client.send(Command::ReadCoefficients2).await;
    client.raw.clear();
    client.collect_for(Duration::from_millis(350)).await;
    let mut decoder = FrameDecoder::default();
    decoder.push(&client.raw);
    assert!(decoder.frames().count() >= 2);
    assert_eq!(decoder.stats().skipped_bytes, 0, "no answer bytes");

    client.send(Command::StopAcquisition).await;
    client.drain(Duration::from_millis(300)).await;
    client.send(Command::ReadCoefficients2).await;
    assert_eq!(
        client.answer(CommandCode::ReadCoefficients2).await,
        Answer::Coefficients2(stored)
    );
    assert!(client.raw.is_empty());
}

#[tokio::test(start_paused = true)]
async fn writing_k2_changes_the_displayed_scale() {
    let mut bench = Bench::new();
    let client = &mut bench.client;
    let dac = client.next_frame().await.dac_codes;
    // Offset Y by 800 codes (≈ 1740 nT: inside the range, below the 2000 nT that would
    // make a restart re-compensate it).
    client
        .send(Command::SetDac {
            axis: Axis::Y,
            code: dac[1] + 800,
        })
        .await;
    client.frame_after(20).await;
    let before = mean_variation(client, 10).await;
    assert!((before[1] - 1742.0).abs() < 80.0, "{before:?}");

    client.send(Command::StopAcquisition).await;
    client.drain(Duration::from_millis(300)).await;
    client.send(Command::ReadCoefficients2).await;
    let Answer::Coefficients2(mut block) = client.answer(CommandCode::ReadCoefficients2).await
    else {
        panic!("coefficients expected");
    };
    block[13] *= 1.01; // K2y
    client.send(Command::SetCoefficients2(block)).await;
    assert_eq!(
        client.answer(CommandCode::SetCoefficients2).await,
        Answer::Coefficients2Set
    );
    client.send(Command::ReadCoefficients2).await;
    assert_eq!(
        client.answer(CommandCode::ReadCoefficients2).await,
        Answer::Coefficients2(block)
    );
    client.send(Command::StartAcquisition).await;
    assert_eq!(
        client.answer(CommandCode::StartAcquisition).await,
        Answer::Started
    );
    let after = mean_variation(client, 10).await;
    // 1 % more displayed for the same field; X and Z unchanged (noise 0.015 nT; the daily
    // variation moves ≤ 0.05 nT in these seconds).
    let ratio = after[1] / before[1];
    assert!((ratio - 1.01).abs() < 1e-4, "{ratio}");
    assert!((after[0] - before[0]).abs() < 0.1 && (after[2] - before[2]).abs() < 0.1);
    assert_eq!(bench.control.state().firmware.coefficient_writes, 1);
}

#[tokio::test(start_paused = true)]
async fn corrupted_dropped_and_garbage_bytes_make_the_decoder_resynchronise() {
    let mut bench = Bench::new();
    bench.client.next_frame().await;
    bench.client.raw.clear();
    for fault in [
        Fault::Corrupt { bytes: 10 },
        Fault::Drop { bytes: 20 },
        Fault::Garbage { bytes: 37 },
    ] {
        bench.control.inject(fault).expect("valid fault");
        bench.client.collect_for(Duration::from_millis(250)).await;
    }
    bench.client.collect_for(Duration::from_millis(500)).await;
    let mut decoder = FrameDecoder::default();
    decoder.push(&bench.client.raw);
    let frames: Vec<_> = decoder.frames().collect();
    let stats = decoder.stats();
    assert!(stats.skipped_bytes > 0 && stats.resyncs > 0, "{stats:?}");
    // 10 frames were sent in that second; at most the three damaged ones are lost.
    assert!(frames.len() >= 7, "{}", frames.len());
    let counters = bench.control.state().faults.counters;
    assert_eq!(
        (
            counters.corrupted_bytes,
            counters.dropped_bytes,
            counters.garbage_bytes
        ),
        (10, 20, 37)
    );
}

#[tokio::test(start_paused = true)]
async fn silence_loses_frames_and_disconnection_loses_commands() {
    let mut bench = Bench::new();
    let first = bench.client.next_frame().await;
    bench
        .control
        .inject(Fault::Silent { seconds: 2.0 })
        .expect("valid");
    bench.client.raw.clear();
    // Nothing for the 2 s (20 frames at rate 10)…
    assert_eq!(
        bench.client.collect_for(Duration::from_millis(1900)).await,
        0
    );
    // …then frames again, the marks showing the gap.
    let next = bench.client.next_frame().await;
    let gap = next.time_mark.to_utc().expect("time") - first.time_mark.to_utc().expect("time");
    assert!(gap.num_seconds() >= 20, "{gap}");

    bench
        .control
        .inject(Fault::Disconnect { seconds: 1.0 })
        .expect("valid");
    bench
        .client
        .send(Command::SetDac {
            axis: Axis::X,
            code: 5,
        })
        .await;
    bench.client.drain(Duration::from_millis(1200)).await;
    assert_ne!(bench.client.next_frame().await.dac_codes[0], 5);
    let state = bench.control.state();
    assert_eq!(state.faults.counters.lost_input_bytes, 4);
    assert_eq!(state.firmware.commands, 0);
}

#[tokio::test(start_paused = true)]
async fn hang_up_ends_the_device_loop_and_cancel_shuts_it_down() {
    let mut bench = Bench::new();
    bench.client.next_frame().await;
    bench
        .control
        .inject(Fault::HangUp { seconds: 0.5 })
        .expect("valid");
    let exit = bench.device.await.expect("joined").expect("no I/O error");
    assert_eq!(exit, DeviceExit::HangUp { seconds: 0.5 });

    let bench = Bench::new();
    bench.cancel.cancel();
    let exit = bench.device.await.expect("joined").expect("no I/O error");
    assert_eq!(exit, DeviceExit::Shutdown);
}

#[tokio::test(start_paused = true)]
async fn set_time_moves_the_time_marks() {
    let mut bench = Bench::new();
    bench.client.next_frame().await;
    bench.client.send(Command::StopAcquisition).await;
    bench.client.drain(Duration::from_millis(300)).await;
    let set = taratura_shared::protocol::InstrumentTime::new(25, 12, 31, 23, 0, 0).expect("valid");
    bench.client.send(Command::SetTime(set)).await;
    assert_eq!(
        bench.client.answer(CommandCode::SetTime).await,
        Answer::TimeSet(set)
    );
    bench.client.send(Command::StartAcquisition).await;
    assert_eq!(
        bench.client.answer(CommandCode::StartAcquisition).await,
        Answer::Started
    );
    let frame = bench.client.next_frame().await;
    let mark = frame.time_mark.to_string();
    assert!(mark.starts_with("2025-12-31 23:00:0"), "{mark}");
}
