//! The simulation's virtual clock: UTC that starts at a chosen time (default now) and runs
//! `rate` times faster than the wall clock (`--rate 10`: ten frames per wall second, each
//! still one second of instrument time).
//!
//! Built on `tokio::time::Instant`, so tests with a paused runtime control it.

use chrono::{DateTime, Utc};
use tokio::time::{Duration, Instant};

/// Wall-clock instant ↔ virtual Unix seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualClock {
    wall_origin: Instant,
    virtual_origin_s: f64,
    rate: f64,
}

impl VirtualClock {
    /// A clock reading `start` now and running at `rate` (> 0, checked by the caller).
    pub fn new(start: DateTime<Utc>, rate: f64) -> Self {
        Self {
            wall_origin: Instant::now(),
            virtual_origin_s: unix_seconds(start),
            rate,
        }
    }

    /// Virtual Unix seconds now.
    pub fn now_s(&self) -> f64 {
        self.at(Instant::now())
    }

    /// Virtual Unix seconds at a wall instant.
    pub fn at(&self, wall: Instant) -> f64 {
        let elapsed = wall
            .saturating_duration_since(self.wall_origin)
            .as_secs_f64();
        self.virtual_origin_s + elapsed * self.rate
    }

    /// The wall instant at which the clock reads `virtual_s` (the start, if it is earlier).
    pub fn wall_instant(&self, virtual_s: f64) -> Instant {
        let wall_s = ((virtual_s - self.virtual_origin_s) / self.rate).max(0.0);
        // Durations beyond ~10^10 s are not meaningful here; saturate instead of panicking.
        self.wall_origin + Duration::try_from_secs_f64(wall_s).unwrap_or(Duration::MAX / 4)
    }

    /// Virtual seconds per wall second.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// The virtual time the clock started at (Unix seconds).
    pub fn origin_s(&self) -> f64 {
        self.virtual_origin_s
    }
}

/// Unix seconds of a UTC time, with its fraction.
pub fn unix_seconds(time: DateTime<Utc>) -> f64 {
    time.timestamp() as f64 + f64::from(time.timestamp_subsec_nanos()) * 1e-9
}

/// The UTC time of Unix seconds (the Unix epoch for values chrono cannot represent).
pub fn utc_of(seconds: f64) -> DateTime<Utc> {
    let whole = seconds.floor();
    let nanos = ((seconds - whole) * 1e9).round().min(999_999_999.0) as u32;
    DateTime::from_timestamp(whole as i64, nanos).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(start_paused = true)]
    async fn runs_rate_times_faster_than_the_wall() {
        let start = DateTime::from_timestamp(1_767_268_800, 250_000_000).expect("valid");
        let clock = VirtualClock::new(start, 10.0);
        assert_eq!(clock.now_s(), 1_767_268_800.25);
        tokio::time::sleep(Duration::from_millis(500)).await;
        assert!((clock.now_s() - 1_767_268_805.25).abs() < 1e-6);
        let wall = clock.wall_instant(1_767_268_810.25);
        assert_eq!(wall - clock.wall_origin, Duration::from_secs(1));
        assert_eq!(clock.wall_instant(0.0), clock.wall_origin);
    }

    #[test]
    fn utc_round_trip() {
        let t = utc_of(1_767_268_800.5);
        assert_eq!(t.to_rfc3339(), "2026-01-01T12:00:00.500+00:00");
        assert_eq!(unix_seconds(t), 1_767_268_800.5);
    }
}
