//! Min/max decimation: the extremes of the data in each pixel column.

/// The range of one channel's values within one pixel column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope {
    pub lo: f64,
    pub hi: f64,
}

impl Envelope {
    fn widen(&mut self, lo: f64, hi: f64) {
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
    }
}

/// Splits `[from_ms, to_ms]` into `width` equal columns and returns, per column, each
/// channel's envelope of the items that fall in it; `None` for a column without data (a gap,
/// drawn as a gap). An item is `(time_ms, lo, hi)`: a raw sample has `lo == hi`, a folded
/// second carries its own extremes. Items outside the span, and non-finite values, are left
/// out; items need not be sorted.
pub fn min_max_columns<const N: usize>(
    items: impl IntoIterator<Item = (i64, [f64; N], [f64; N])>,
    from_ms: i64,
    to_ms: i64,
    width: usize,
) -> Vec<Option<[Envelope; N]>> {
    let mut columns: Vec<Option<[Envelope; N]>> = vec![None; width];
    if width == 0 || to_ms <= from_ms {
        return columns;
    }
    // A float multiply per item, not an integer division: this loop runs over every sample
    // of the span at each redraw (118 000 items for 24 h), and 64/128-bit division is slow
    // in WebAssembly. Where exactly a column boundary falls is invisible.
    let scale = width as f64 / (to_ms - from_ms) as f64;
    let last = width - 1;
    for (t, lo, hi) in items {
        if t < from_ms || t > to_ms {
            continue;
        }
        if lo.iter().chain(hi.iter()).any(|v| !v.is_finite()) {
            continue;
        }
        let index = (((t - from_ms) as f64 * scale) as usize).min(last);
        match &mut columns[index] {
            Some(envelopes) => {
                for (envelope, (l, h)) in envelopes.iter_mut().zip(lo.into_iter().zip(hi)) {
                    envelope.widen(l, h);
                }
            }
            empty => {
                let mut envelopes = [Envelope { lo: 0.0, hi: 0.0 }; N];
                for (envelope, (l, h)) in envelopes.iter_mut().zip(lo.into_iter().zip(hi)) {
                    *envelope = Envelope { lo: l, hi: h };
                }
                *empty = Some(envelopes);
            }
        }
    }
    columns
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: i64, v: f64) -> (i64, [f64; 1], [f64; 1]) {
        (t, [v], [v])
    }

    #[test]
    fn a_single_spike_survives_in_its_column() {
        // 10 000 samples of 0 with one spike of 50 at t = 4321, into 10 columns.
        let items = (0..10_000).map(|t| sample(t, if t == 4321 { 50.0 } else { 0.0 }));
        let columns = min_max_columns(items, 0, 10_000, 10);
        assert_eq!(columns.len(), 10);
        for (i, column) in columns.iter().enumerate() {
            let [envelope] = column.expect("data in every column");
            assert_eq!(envelope.lo, 0.0);
            assert_eq!(envelope.hi, if i == 4 { 50.0 } else { 0.0 }, "column {i}");
        }
    }

    #[test]
    fn a_gap_leaves_empty_columns_and_the_end_lands_in_the_last() {
        let items = [sample(0, 1.0), sample(999, 2.0), sample(1000, 3.0)];
        let columns = min_max_columns(items, 0, 1000, 4);
        assert_eq!(columns[0].map(|[e]| (e.lo, e.hi)), Some((1.0, 1.0)));
        assert_eq!(columns[1], None);
        assert_eq!(columns[2], None);
        assert_eq!(columns[3].map(|[e]| (e.lo, e.hi)), Some((2.0, 3.0)));
    }

    #[test]
    fn folded_items_bring_their_own_extremes_and_outsiders_are_left_out() {
        let items = [
            (-1, [100.0], [100.0]),
            (10, [-2.0], [5.0]),
            (20, [f64::NAN], [1.0]),
            (30, [0.5], [0.7]),
            (101, [100.0], [100.0]),
        ];
        let columns = min_max_columns(items, 0, 100, 1);
        assert_eq!(columns, vec![Some([Envelope { lo: -2.0, hi: 5.0 }])]);
    }

    #[test]
    fn degenerate_spans_give_empty_columns() {
        assert!(
            min_max_columns([sample(0, 1.0)], 0, 0, 3)
                .iter()
                .all(Option::is_none)
        );
        assert!(min_max_columns([sample(0, 1.0)], 0, 10, 0).is_empty());
    }

    #[test]
    fn channels_are_kept_apart() {
        let items = [(0, [1.0, -1.0], [1.0, -1.0]), (1, [2.0, -3.0], [2.0, -3.0])];
        let columns = min_max_columns(items, 0, 10, 1);
        let [a, b] = columns[0].expect("data");
        assert_eq!((a.lo, a.hi), (1.0, 2.0));
        assert_eq!((b.lo, b.hi), (-3.0, -1.0));
    }
}
