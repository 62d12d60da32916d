//! Frames with known values, and waiting on the driver's outputs in tests.

use std::sync::Arc;
use std::time::Duration;

use taratura_shared::api::InstrumentStatus;
use taratura_shared::protocol::{AcquisitionMode, DataFrame, GpsStatus, InstrumentTime};
use tokio::sync::{broadcast, watch};

use crate::instrument::ReceivedFrame;

/// Frame number `n` of a made-up stream: time mark 2025-01-01 00:00:00 + n s, readings that
/// depend on `n` and the reading index, the given DAC codes.
pub fn test_frame(n: u32, dac: [i16; 3]) -> DataFrame {
    let time = InstrumentTime::new(
        25,
        1,
        1 + (n / 86_400) as u8,
        ((n / 3600) % 24) as u8,
        ((n / 60) % 60) as u8,
        (n % 60) as u8,
    )
    .expect("fields below 100");
    let mut readings_ut = [[0f32; 3]; 10];
    for (i, reading) in readings_ut.iter_mut().enumerate() {
        *reading = [
            20.5 + n as f32 * 0.001 + i as f32 * 0.0001,
            -1.25 - n as f32 * 0.002,
            43.75 + i as f32 * 0.01,
        ];
    }
    DataFrame {
        station: 7,
        time_mark: time,
        temp_sensor_raw: 2150 + n as i16,
        temp_electronics_raw: 2375,
        dac_codes: dac,
        bias_raw: [-8400, 400, 17_600],
        reserved: 0,
        readings_ut,
        mode: AcquisitionMode::Pc,
        free_flash_percent: 93,
        supply_raw: 124,
        gps: GpsStatus::Active,
        checksum: 0x5A,
    }
}

/// The next frame, failing the test after `within`.
pub async fn next_frame(
    frames: &mut broadcast::Receiver<Arc<ReceivedFrame>>,
    within: Duration,
) -> Arc<ReceivedFrame> {
    tokio::time::timeout(within, frames.recv())
        .await
        .expect("a frame in time")
        .expect("the frame channel is open and not lagging")
}

/// Waits until the status satisfies `ready`, failing the test after `within`.
pub async fn wait_status(
    status: &mut watch::Receiver<InstrumentStatus>,
    within: Duration,
    what: &str,
    ready: impl FnMut(&InstrumentStatus) -> bool,
) -> InstrumentStatus {
    let waited = tokio::time::timeout(within, status.wait_for(ready))
        .await
        .map(|seen| seen.map(|seen| seen.clone()));
    match waited {
        Ok(seen) => seen.expect("the driver is running"),
        Err(_) => panic!("timed out waiting for {what}: {:?}", *status.borrow()),
    }
}
