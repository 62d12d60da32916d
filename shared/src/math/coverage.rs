//! Whether a reference window's samples cover it: a window is as good as its mean only when its
//! samples are spread over all of it. Counting them is not enough — fifty readings from the
//! last minute of a five-minute window (the reference link came back, the server restarted)
//! pass any count, but their mean sits off the window's centre and carries the field's diurnal
//! slope into F.

use chrono::{DateTime, Utc};

use super::window::Sample;

/// How a window's samples cover `[start, end]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coverage {
    /// The longest stretch of the window without a sample (s), counting from the start to the
    /// first sample and from the last to the end; the whole window when none is in it.
    pub longest_gap_s: f64,
    /// Where that stretch begins.
    pub gap_start: DateTime<Utc>,
    /// The longest gap the window may have (s): a tenth of its length, or three of the
    /// samples' usual spacings where the source is sparse (a one-minute file).
    pub allowed_gap_s: f64,
}

impl Coverage {
    /// Whether the samples cover the window.
    pub fn complete(&self) -> bool {
        self.longest_gap_s <= self.allowed_gap_s
    }
}

/// The coverage of `[start, end]` by the samples in it. `spacing_samples` give the source's
/// usual spacing (the median of successive differences): pass the samples of a longer stretch
/// than the window where there are any, so that a window's own hole does not make the spacing.
pub fn coverage(
    samples: &[Sample],
    spacing_samples: &[Sample],
    start: DateTime<Utc>,
    end: DateTime<Utc>,
) -> Coverage {
    let mut times: Vec<DateTime<Utc>> = samples
        .iter()
        .map(|s| s.time)
        .filter(|t| *t >= start && *t <= end)
        .collect();
    times.sort();
    let mut gap_start = start;
    let mut longest = 0.0_f64;
    let mut previous = start;
    for time in times.iter().copied().chain(std::iter::once(end)) {
        let gap = (time - previous).as_seconds_f64();
        if gap > longest {
            longest = gap;
            gap_start = previous;
        }
        previous = time;
    }
    let length = (end - start).as_seconds_f64().max(0.0);
    let allowed = (0.1 * length).max(3.0 * median_spacing_s(spacing_samples).unwrap_or(0.0));
    Coverage {
        longest_gap_s: longest,
        gap_start,
        allowed_gap_s: allowed,
    }
}

/// The median of the successive differences of the samples' times (s), if there are two.
pub fn median_spacing_s(samples: &[Sample]) -> Option<f64> {
    let mut times: Vec<DateTime<Utc>> = samples.iter().map(|s| s.time).collect();
    times.sort();
    let mut steps: Vec<f64> = times
        .windows(2)
        .map(|pair| (pair[1] - pair[0]).as_seconds_f64())
        .filter(|step| *step > 0.0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_by(f64::total_cmp);
    Some(steps[steps.len() / 2])
}

#[cfg(test)]
mod tests {
    use chrono::TimeDelta;
    use proptest::prelude::*;

    use super::*;

    fn at(s: i64) -> DateTime<Utc> {
        DateTime::from_timestamp(1_800_000_000 + s, 0).expect("time")
    }

    fn every(from: i64, to: i64, step: i64) -> Vec<Sample> {
        (from..=to)
            .step_by(step as usize)
            .map(|s| Sample::new(at(s), 46_000.0))
            .collect()
    }

    #[test]
    fn a_full_one_hertz_window_is_complete() {
        let samples = every(0, 300, 1);
        let c = coverage(&samples, &samples, at(0), at(300));
        assert_eq!(c.longest_gap_s, 1.0);
        assert_eq!(c.allowed_gap_s, 30.0);
        assert!(c.complete());
    }

    #[test]
    fn the_last_minute_of_a_window_after_a_restart_is_not() {
        // The crash case of issue 20: the 50 s after the restart, in a 300 s window.
        let samples = every(250, 300, 1);
        let c = coverage(&samples, &samples, at(0), at(300));
        assert_eq!(c.longest_gap_s, 250.0);
        assert_eq!(c.gap_start, at(0));
        assert!(!c.complete());
        // A hole in the middle of the window (a link down for 40 s) too.
        let mut holed = every(0, 100, 1);
        holed.extend(every(140, 300, 1));
        let c = coverage(&holed, &holed, at(0), at(300));
        assert_eq!(c.longest_gap_s, 40.0);
        assert_eq!(c.gap_start, at(100));
        assert!(!c.complete());
    }

    #[test]
    fn a_one_minute_source_covers_a_five_minute_window() {
        let samples = every(-600, 900, 60);
        let c = coverage(&samples, &samples, at(30), at(330));
        assert_eq!(c.allowed_gap_s, 180.0);
        assert!(c.complete(), "{c:?}");
    }

    #[test]
    fn no_sample_is_a_gap_of_the_whole_window() {
        let c = coverage(&[], &[], at(0), at(300));
        assert_eq!(c.longest_gap_s, 300.0);
        assert!(!c.complete());
        assert_eq!(median_spacing_s(&[]), None);
    }

    proptest! {
        /// The longest gap is never shorter than any gap between two successive samples of the
        /// window, never longer than the window, and the samples' order does not matter.
        #[test]
        fn the_longest_gap_bounds_every_gap(mut offsets in prop::collection::vec(0i64..3000, 0..60)) {
            let samples: Vec<Sample> = offsets
                .iter()
                .map(|s| Sample::new(at(0) + TimeDelta::milliseconds(*s * 100), 1.0))
                .collect();
            let c = coverage(&samples, &samples, at(0), at(300));
            prop_assert!(c.longest_gap_s <= 300.0);
            offsets.sort();
            let mut previous = 0i64;
            for s in offsets.iter().chain(std::iter::once(&3000)) {
                prop_assert!(c.longest_gap_s + 1e-9 >= (s - previous) as f64 / 10.0);
                previous = *s;
            }
            let mut reversed = samples.clone();
            reversed.reverse();
            prop_assert_eq!(coverage(&reversed, &reversed, at(0), at(300)), c);
        }
    }
}
