//! Bounded histories of the live stream for the plots (see the module documentation of
//! [`crate::plot`] for the sizes and why).

use std::collections::VecDeque;

/// How much of the newest data is kept at the full 10 Hz: one hour.
pub const FULL_RATE_SPAN_MS: i64 = 3_600_000;
/// How much is kept at all: 24 hours (older than [`FULL_RATE_SPAN_MS`] as per-second extremes).
pub const HISTORY_SPAN_MS: i64 = 86_400_000;

/// A step back in time larger than this is a new time line (the instrument's clock was set),
/// not a late sample: the history starts again rather than mixing two clocks.
const CLOCK_STEP_BACK_MS: i64 = 2_000;

/// Channels per sample: variation X, Y, Z, then full field X, Y, Z (nT).
pub const CHANNELS: usize = 6;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    t_ms: i64,
    values: [f32; CHANNELS],
}

/// One second folded to its extremes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Second {
    t_ms: i64,
    lo: [f32; CHANNELS],
    hi: [f32; CHANNELS],
}

/// The 10 Hz samples of the last 24 h: full rate for the last hour, per-second extremes
/// before. Values are stored as float32 (0.004 nT resolution at 50 000 nT, well below a
/// pixel); the readings shown as digits come from the frames themselves, not from here.
#[derive(Debug, Clone, Default)]
pub struct SampleHistory {
    full: VecDeque<Sample>,
    seconds: VecDeque<Second>,
    /// Counts the times the history started again, so that cached columns know they are stale.
    generation: u64,
}

impl SampleHistory {
    pub fn new() -> SampleHistory {
        SampleHistory::default()
    }

    /// Adds one sample (time in ms since the Unix epoch). A sample not newer than the last is
    /// a duplicate and ignored, unless the clock stepped back by more than 2 s: then the
    /// history starts again from it.
    pub fn push(&mut self, t_ms: i64, variation_nt: [f64; 3], field_nt: [f64; 3]) {
        if let Some(newest) = self.newest_ms()
            && t_ms <= newest
        {
            if newest - t_ms <= CLOCK_STEP_BACK_MS {
                return;
            }
            self.clear();
        }
        let mut values = [0.0f32; CHANNELS];
        for (slot, v) in values
            .iter_mut()
            .zip(variation_nt.into_iter().chain(field_nt))
        {
            // float32 is the storage format on purpose (see the type's documentation).
            *slot = v as f32;
        }
        self.full.push_back(Sample { t_ms, values });
        self.age(t_ms);
    }

    /// Moves samples older than the full-rate hour into per-second extremes and forgets what
    /// is older than 24 h.
    fn age(&mut self, newest: i64) {
        while let Some(oldest) = self.full.front().copied() {
            if oldest.t_ms >= newest - FULL_RATE_SPAN_MS {
                break;
            }
            self.full.pop_front();
            let second = oldest.t_ms.div_euclid(1000) * 1000;
            match self.seconds.back_mut() {
                Some(last) if last.t_ms == second => {
                    for i in 0..CHANNELS {
                        last.lo[i] = last.lo[i].min(oldest.values[i]);
                        last.hi[i] = last.hi[i].max(oldest.values[i]);
                    }
                }
                _ => self.seconds.push_back(Second {
                    t_ms: second,
                    lo: oldest.values,
                    hi: oldest.values,
                }),
            }
        }
        while self
            .seconds
            .front()
            .is_some_and(|s| s.t_ms < newest - HISTORY_SPAN_MS)
        {
            self.seconds.pop_front();
        }
    }

    pub fn clear(&mut self) {
        self.full.clear();
        self.seconds.clear();
        self.generation += 1;
    }

    /// Changes whenever the history starts again (see [`Self::clear`]).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Time of the newest sample, ms since the epoch.
    pub fn newest_ms(&self) -> Option<i64> {
        self.full.back().map(|s| s.t_ms)
    }

    /// Time of the oldest data held, ms since the epoch.
    pub fn oldest_ms(&self) -> Option<i64> {
        self.seconds
            .front()
            .map(|s| s.t_ms)
            .or_else(|| self.full.front().map(|s| s.t_ms))
    }

    /// Samples at full rate and folded seconds held: the memory bound, for tests and figures.
    pub fn counts(&self) -> (usize, usize) {
        (self.full.len(), self.seconds.len())
    }

    /// The data from `from_ms` on, in time order, as `(time_ms, lo, hi)` of three channels:
    /// the variation (`field == false`) or the full field (`field == true`) — what
    /// [`min_max_columns`](super::min_max_columns) takes.
    pub fn items_since(
        &self,
        from_ms: i64,
        field: bool,
    ) -> impl Iterator<Item = (i64, [f64; 3], [f64; 3])> + '_ {
        let offset = if field { 3 } else { 0 };
        let pick = move |values: &[f32; CHANNELS]| [0, 1, 2].map(|i| f64::from(values[offset + i]));
        // A folded second that began before `from_ms` still has samples inside the span.
        let first_second = self.seconds.partition_point(|s| s.t_ms + 1000 <= from_ms);
        let first_sample = self.full.partition_point(|s| s.t_ms < from_ms);
        self.seconds
            .range(first_second..)
            .map(move |s| (s.t_ms.max(from_ms), pick(&s.lo), pick(&s.hi)))
            .chain(self.full.range(first_sample..).map(move |s| {
                let v = pick(&s.values);
                (s.t_ms, v, v)
            }))
    }
}

/// The reference magnetometer's total field F over the last 24 h (about 1 reading a second:
/// 86 400 readings at most, kept as they are).
#[derive(Debug, Clone, Default)]
pub struct ReferenceHistory {
    readings: VecDeque<(i64, f64)>,
}

impl ReferenceHistory {
    pub fn new() -> ReferenceHistory {
        ReferenceHistory::default()
    }

    /// Adds one reading; the same rules as [`SampleHistory::push`] for time going back.
    pub fn push(&mut self, t_ms: i64, f_nt: f64) {
        if let Some(&(newest, _)) = self.readings.back()
            && t_ms <= newest
        {
            if newest - t_ms <= CLOCK_STEP_BACK_MS {
                return;
            }
            self.readings.clear();
        }
        self.readings.push_back((t_ms, f_nt));
        while self
            .readings
            .front()
            .is_some_and(|&(t, _)| t < t_ms - HISTORY_SPAN_MS)
        {
            self.readings.pop_front();
        }
    }

    pub fn len(&self) -> usize {
        self.readings.len()
    }

    pub fn is_empty(&self) -> bool {
        self.readings.is_empty()
    }

    pub fn newest(&self) -> Option<(i64, f64)> {
        self.readings.back().copied()
    }

    /// The readings from `from_ms` on, for [`min_max_columns`](super::min_max_columns).
    pub fn items_since(
        &self,
        from_ms: i64,
    ) -> impl Iterator<Item = (i64, [f64; 1], [f64; 1])> + '_ {
        let first = self.readings.partition_point(|&(t, _)| t < from_ms);
        self.readings.range(first..).map(|&(t, f)| (t, [f], [f]))
    }
}

#[cfg(test)]
mod tests {
    use super::super::min_max_columns;
    use super::*;

    const T0: i64 = 1_797_000_000_000;

    /// 25 h of 10 Hz, X variation = the sample's index, with a spike at 20 h ago.
    fn a_day_and_more() -> SampleHistory {
        let mut history = SampleHistory::new();
        let n = 25 * 36_000;
        for i in 0..n {
            let t = T0 + i * 100;
            let x = if i == n - 20 * 36_000 { 1.0e4 } else { 0.0 };
            history.push(t, [x, 1.0, 2.0], [x - 5.0, 0.0, 0.0]);
        }
        history
    }

    #[test]
    fn memory_is_bounded_to_an_hour_of_samples_and_23_h_of_seconds() {
        let history = a_day_and_more();
        let (full, seconds) = history.counts();
        assert_eq!(full, 36_001);
        assert!((82_799..=82_801).contains(&seconds), "{seconds}");
        let newest = history.newest_ms().expect("data");
        let oldest = history.oldest_ms().expect("data");
        assert!(newest - oldest <= HISTORY_SPAN_MS);
        assert!(newest - oldest >= HISTORY_SPAN_MS - 1000);
    }

    #[test]
    fn an_old_spike_survives_folding_and_decimation() {
        let history = a_day_and_more();
        let newest = history.newest_ms().expect("data");
        let from = newest - HISTORY_SPAN_MS;
        let columns = min_max_columns(history.items_since(from, false), from, newest, 800);
        let top = columns
            .iter()
            .flatten()
            .map(|[x, _, _]| x.hi)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(top, 1.0e4);
        // The full field is the other three channels.
        let columns = min_max_columns(history.items_since(from, true), from, newest, 800);
        let top = columns
            .iter()
            .flatten()
            .map(|[x, _, _]| x.hi)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(top, 1.0e4 - 5.0);
        assert!(
            columns.iter().all(Option::is_some),
            "no gap in continuous data"
        );
    }

    #[test]
    fn items_since_starts_inside_the_span_and_in_order() {
        let history = a_day_and_more();
        let newest = history.newest_ms().expect("data");
        for span in [60_000, 600_000, 3_600_000, 6 * 3_600_000] {
            let from = newest - span;
            let times: Vec<i64> = history
                .items_since(from, false)
                .map(|(t, _, _)| t)
                .collect();
            assert!(
                times.first().is_some_and(|&t| t >= from && t < from + 1000),
                "{span}"
            );
            assert!(times.windows(2).all(|w| w[0] <= w[1]), "{span}");
            assert_eq!(times.last(), Some(&newest));
        }
        // One minute of full rate: 601 samples (both ends included).
        assert_eq!(history.items_since(newest - 60_000, false).count(), 601);
    }

    #[test]
    fn duplicates_are_ignored_and_a_clock_set_back_starts_again() {
        let mut history = SampleHistory::new();
        history.push(T0, [1.0; 3], [1.0; 3]);
        history.push(T0 + 100, [1.0; 3], [1.0; 3]);
        history.push(T0 + 100, [9.0; 3], [9.0; 3]);
        history.push(T0 - 500, [9.0; 3], [9.0; 3]);
        assert_eq!(history.counts(), (2, 0));
        history.push(T0 - 60_000, [3.0; 3], [3.0; 3]);
        assert_eq!(history.counts(), (1, 0));
        assert_eq!(history.newest_ms(), Some(T0 - 60_000));
    }

    #[test]
    fn the_reference_keeps_24_hours() {
        let mut reference = ReferenceHistory::new();
        for s in 0..90_000 {
            reference.push(T0 + s * 1000, 46_000.0 + s as f64 * 1e-3);
        }
        assert_eq!(reference.len(), 86_401);
        let (newest, f) = reference.newest().expect("data");
        assert_eq!(newest, T0 + 89_999_000);
        assert!((f - 46_089.999).abs() < 1e-6);
        assert_eq!(reference.items_since(newest - 10_000).count(), 11);
        reference.push(newest - 1000, 0.0);
        assert_eq!(reference.len(), 86_401);
    }
}
