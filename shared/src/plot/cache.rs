//! Decimation that remembers: pixel columns aligned to absolute time, so that a column once
//! complete never changes, and a redraw only decimates the data that arrived since the last
//! one. Without it a 24 h plot would scan ≈120 000 items per axis on every frame.

use std::collections::VecDeque;

use super::{Envelope, SampleHistory, min_max_columns};

/// The columns of a plot and the time span they cover.
#[derive(Debug, Clone, PartialEq)]
pub struct Decimated {
    /// Start of the first column, ms since the epoch.
    pub from_ms: i64,
    /// End of the last column (just after the newest sample).
    pub to_ms: i64,
    pub columns: Vec<Option<[Envelope; 3]>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Key {
    column_ms: i64,
    width: usize,
    field: bool,
    generation: u64,
}

/// Complete columns of the last decimation, for one plot (one span, width and quantity).
#[derive(Debug, Clone, Default)]
pub struct ColumnCache {
    key: Option<Key>,
    /// (absolute column index = t / column_ms, envelope), contiguous, all complete.
    complete: VecDeque<(i64, Option<[Envelope; 3]>)>,
}

impl ColumnCache {
    pub fn new() -> ColumnCache {
        ColumnCache::default()
    }

    /// `width` columns ending with the one that holds the newest sample, each `span_ms /
    /// width` long (rounded up to whole ms); `None` without data.
    pub fn columns(
        &mut self,
        history: &SampleHistory,
        span_ms: i64,
        width: usize,
        field: bool,
    ) -> Option<Decimated> {
        let newest = history.newest_ms()?;
        if width == 0 {
            return None;
        }
        let column_ms = (span_ms.max(1) + width as i64 - 1) / width as i64;
        let key = Key {
            column_ms,
            width,
            field,
            generation: history.generation(),
        };
        if self.key != Some(key) {
            self.complete.clear();
            self.key = Some(key);
        }
        let last = newest.div_euclid(column_ms);
        let first = last - width as i64 + 1;
        while self.complete.front().is_some_and(|(k, _)| *k < first) {
            self.complete.pop_front();
        }
        while self.complete.back().is_some_and(|(k, _)| *k >= last) {
            self.complete.pop_back();
        }
        let start = self.complete.back().map_or(first, |(k, _)| k + 1);
        let from = start * column_ms;
        let fresh = min_max_columns(
            history.items_since(from, field),
            from,
            (last + 1) * column_ms,
            usize::try_from(last - start + 1).unwrap_or(0),
        );
        let (newest_column, complete) = fresh.split_last()?;
        self.complete
            .extend((start..).zip(complete.iter().copied()));
        let mut columns: Vec<Option<[Envelope; 3]>> =
            self.complete.iter().map(|(_, c)| *c).collect();
        columns.push(*newest_column);
        Some(Decimated {
            from_ms: first * column_ms,
            to_ms: (last + 1) * column_ms,
            columns,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T0: i64 = 1_797_000_000_000;

    fn fresh(history: &SampleHistory, span: i64, width: usize) -> Decimated {
        ColumnCache::new()
            .columns(history, span, width, false)
            .expect("data")
    }

    #[test]
    fn incremental_columns_equal_a_fresh_decimation_as_data_arrive() {
        let mut history = SampleHistory::new();
        let mut cache = ColumnCache::new();
        let mut seed = 1u64;
        for i in 0..20_000i64 {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let v = (seed >> 40) as f64 / 1e4;
            // A gap of 30 s in the middle.
            let t = T0 + i * 100 + if i > 9_000 { 30_000 } else { 0 };
            history.push(t, [v, -v, 2.0 * v], [0.0; 3]);
            if i % 37 == 0 {
                let cached = cache.columns(&history, 600_000, 500, false).expect("data");
                assert_eq!(cached, fresh(&history, 600_000, 500), "after sample {i}");
                assert_eq!(cached.columns.len(), 500);
            }
        }
    }

    #[test]
    fn a_new_span_width_or_quantity_or_a_cleared_history_starts_again() {
        let mut history = SampleHistory::new();
        for i in 0..6_000 {
            history.push(T0 + i * 100, [i as f64; 3], [-(i as f64); 3]);
        }
        let mut cache = ColumnCache::new();
        let a = cache.columns(&history, 60_000, 100, false).expect("data");
        let b = cache.columns(&history, 60_000, 100, true).expect("data");
        assert_ne!(a, b);
        assert_eq!(
            b,
            ColumnCache::new()
                .columns(&history, 60_000, 100, true)
                .expect("data")
        );
        let c = cache.columns(&history, 600_000, 100, true).expect("data");
        assert_eq!(
            c,
            ColumnCache::new()
                .columns(&history, 600_000, 100, true)
                .expect("data")
        );
        // The clock is set back: a new history, the old columns must go.
        history.push(T0 - 3_600_000, [1.0; 3], [1.0; 3]);
        let d = cache.columns(&history, 600_000, 100, true).expect("data");
        assert_eq!(d.columns.iter().flatten().count(), 1);
    }

    #[test]
    fn columns_end_just_after_the_newest_sample() {
        let mut history = SampleHistory::new();
        history.push(T0 + 12_345, [1.0; 3], [1.0; 3]);
        let d = fresh(&history, 60_000, 600);
        assert_eq!(d.columns.len(), 600);
        assert!(d.from_ms <= T0 + 12_345 - 59_900 && d.to_ms > T0 + 12_345);
        assert_eq!(d.to_ms - d.from_ms, 60_000);
        assert!(d.columns[599].is_some());
    }
}
