//! The reference scalar magnetometer: a GEM GSM-90 Overhauser on the reference pillar, sending
//! one ASCII line per second in its v7 format `hhmmss.s F qq\r\n` (e.g.
//! `052554.0 46512.37 99`) at 115200 baud.
//!
//! It reads `|F at the sensor| + ΔF + noise`, ΔF being the site difference (pillar − sensor)
//! of the truth, at the whole seconds of the same virtual clock as the LEMI-025.

use std::io;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio_util::sync::CancellationToken;

use super::device::DeviceExit;
use super::model::InstrumentModel;
use super::rng::SimRng;
use super::state::SimShared;
use super::truth::ReferenceTruth;

/// PRNG stream of the reference noise.
const REFERENCE_STREAM: u64 = 3;

/// The reference magnetometer's own state: its noise.
#[derive(Debug, Clone)]
pub struct ReferenceMagnetometer {
    truth: ReferenceTruth,
    noise: SimRng,
}

impl ReferenceMagnetometer {
    /// The reference of a truth.
    pub fn new(truth: &ReferenceTruth, seed: u64) -> Self {
        Self {
            truth: truth.clone(),
            noise: SimRng::derived(seed, REFERENCE_STREAM),
        }
    }

    /// What it reads at `t`, without noise: `|F| + ΔF` (nT).
    pub fn noise_free_nt(&self, model: &InstrumentModel, t: f64) -> f64 {
        model.total_field_nt(t) + self.truth.site_difference_nt
    }

    /// One reading at `t` (nT).
    pub fn reading_nt(&mut self, model: &InstrumentModel, t: f64) -> f64 {
        self.noise_free_nt(model, t) + self.noise.normal(self.truth.noise_nt)
    }

    /// Its quality value.
    pub fn quality(&self) -> u8 {
        self.truth.quality
    }
}

/// A v7 line: time of day of Unix seconds `t` to the tenth, F to 0.01 nT, quality.
pub fn format_v7_line(t: f64, f_nt: f64, quality: u8) -> String {
    let tenths = (t.rem_euclid(86_400.0) * 10.0).round() as u64 % 864_000;
    let (seconds, tenth) = (tenths / 10, tenths % 10);
    let (hh, mm, ss) = (seconds / 3600, seconds / 60 % 60, seconds % 60);
    format!("{hh:02}{mm:02}{ss:02}.{tenth} {f_nt:.2} {quality:02}\r\n")
}

/// Sends one line per virtual second on `io` until cancelled or the peer closes; what the PC
/// sends is read and ignored (the real sensor takes commands this simulation does not need).
pub async fn run_gsm90<T: AsyncRead + AsyncWrite>(
    io: T,
    shared: &SimShared,
    cancel: &CancellationToken,
) -> io::Result<DeviceExit> {
    let (mut reader, mut writer) = tokio::io::split(io);
    let mut input = [0u8; 256];
    let mut next_second = shared.clock().now_s().floor() as i64 + 1;
    loop {
        let deadline = shared.clock().wall_instant(next_second as f64);
        tokio::select! {
            _ = cancel.cancelled() => return Ok(DeviceExit::Shutdown),
            read = reader.read(&mut input) => {
                if read? == 0 {
                    return Ok(DeviceExit::PeerClosed);
                }
            }
            _ = tokio::time::sleep_until(deadline) => {
                let now = shared.clock().now_s();
                // Behind by more than 3 s (a stalled machine): skip to the present.
                if now - next_second as f64 > 3.0 {
                    next_second = now.floor() as i64;
                }
                let line = shared.reference_line(next_second);
                next_second += 1;
                writer.write_all(line.as_bytes()).await?;
                writer.flush().await?;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulator::truth::Truth;

    #[test]
    fn v7_line_layout() {
        // 2026-01-01 05:25:54 UT.
        let t = 1_767_245_154.0;
        assert_eq!(
            format_v7_line(t, 46_512.374, 99),
            "052554.0 46512.37 99\r\n"
        );
        assert_eq!(
            format_v7_line(t + 0.5, 46_512.0, 7),
            "052554.5 46512.00 07\r\n"
        );
        assert_eq!(
            format_v7_line(1_767_225_599.96, 1.0, 99),
            "000000.0 1.00 99\r\n"
        );
    }

    #[test]
    fn reads_total_field_plus_site_difference() {
        let truth = Truth::default();
        let t = 1_767_268_800.0;
        let model = InstrumentModel::new(&truth, 1, t);
        let mut reference = ReferenceMagnetometer::new(&truth.reference, 1);
        let n = 1000;
        let mean = (0..n).map(|_| reference.reading_nt(&model, t)).sum::<f64>() / f64::from(n);
        // |F| at noon = 46 520 nT; ΔF = 1.5 nT; noise 0.02/√1000.
        assert!((mean - 46_521.5).abs() < 0.003, "{mean}");
        assert_eq!(reference.noise_free_nt(&model, t), 46_521.5);
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #[test]
            fn v7_lines_parse_back_to_time_field_and_quality(
                tenths in 0u64..(2_000_000_000u64 * 10),
                f in 20_000.0f64..70_000.0,
                quality in 0u8..100,
            ) {
                let t = tenths as f64 / 10.0;
                let line = format_v7_line(t, f, quality);
                prop_assert!(line.ends_with("\r\n"));
                let fields: Vec<&str> = line.trim_end().split(' ').collect();
                prop_assert_eq!(fields.len(), 3);
                let time = fields[0];
                prop_assert_eq!(time.len(), 8);
                prop_assert_eq!(&time[6..7], ".");
                let seconds = time[..2].parse::<u64>().expect("hh") * 3600
                    + time[2..4].parse::<u64>().expect("mm") * 60
                    + time[4..6].parse::<u64>().expect("ss");
                let tenth = time[7..].parse::<u64>().expect("tenth");
                prop_assert_eq!(seconds * 10 + tenth, tenths % 864_000);
                let back: f64 = fields[1].parse().expect("F");
                prop_assert!((back - f).abs() <= 0.005 + 1e-9);
                prop_assert_eq!(fields[2].parse::<u8>().expect("qq"), quality);
                prop_assert_eq!(fields[2].len(), 2);
            }
        }
    }
}
