//! Pairing two series by time: only instants where both instruments have a value count.

use serde::{Deserialize, Serialize};

/// One value of a series at a time stamp; `None` where the instrument has no value (a gap, an
/// IAGA `99999`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimedValue<T> {
    pub time: T,
    pub value: Option<f64>,
}

/// The values of both series at the time stamps they share, where both are present, in time
/// order: `(reference, candidate)` of equal length.
///
/// Time stamps must match exactly (both files at the same cadence, as the report's minute
/// data). Series out of time order are sorted first; a time stamp repeated within one series
/// pairs only its first occurrence, so no sample counts twice.
pub fn pair_by_time<T: Ord + Copy>(
    reference: &[TimedValue<T>],
    candidate: &[TimedValue<T>],
) -> (Vec<f64>, Vec<f64>) {
    let reference = in_time_order(reference);
    let candidate = in_time_order(candidate);
    let mut paired_reference = Vec::with_capacity(reference.len().min(candidate.len()));
    let mut paired_candidate = Vec::with_capacity(paired_reference.capacity());
    let (mut i, mut j) = (0, 0);
    while i < reference.len() && j < candidate.len() {
        let (r, c) = (reference[i], candidate[j]);
        match r.time.cmp(&c.time) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                if let (Some(x), Some(y)) = (r.value, c.value) {
                    paired_reference.push(x);
                    paired_candidate.push(y);
                }
                let time = r.time;
                while i < reference.len() && reference[i].time == time {
                    i += 1;
                }
                while j < candidate.len() && candidate[j].time == time {
                    j += 1;
                }
            }
        }
    }
    (paired_reference, paired_candidate)
}

fn in_time_order<T: Ord + Copy>(series: &[TimedValue<T>]) -> std::borrow::Cow<'_, [TimedValue<T>]> {
    if series.is_sorted_by_key(|v| v.time) {
        std::borrow::Cow::Borrowed(series)
    } else {
        let mut sorted = series.to_vec();
        // Stable: the first of repeated time stamps stays first.
        sorted.sort_by_key(|v| v.time);
        std::borrow::Cow::Owned(sorted)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn series(values: &[(i64, Option<f64>)]) -> Vec<TimedValue<i64>> {
        values
            .iter()
            .map(|&(time, value)| TimedValue { time, value })
            .collect()
    }

    #[test]
    fn only_common_times_with_both_values_pair() {
        let reference = series(&[
            (0, Some(1.0)),
            (60, Some(2.0)),
            (120, None),
            (180, Some(4.0)),
        ]);
        let candidate = series(&[
            (60, Some(20.0)),
            (120, Some(30.0)),
            (180, Some(40.0)),
            (240, Some(50.0)),
        ]);
        assert_eq!(
            pair_by_time(&reference, &candidate),
            (vec![2.0, 4.0], vec![20.0, 40.0])
        );
    }

    #[test]
    fn unsorted_and_repeated_times_pair_once() {
        let reference = series(&[
            (120, Some(3.0)),
            (0, Some(1.0)),
            (0, Some(9.0)),
            (60, Some(2.0)),
        ]);
        let candidate = series(&[(0, Some(10.0)), (60, Some(20.0)), (120, Some(30.0))]);
        assert_eq!(
            pair_by_time(&reference, &candidate),
            (vec![1.0, 2.0, 3.0], vec![10.0, 20.0, 30.0])
        );
    }

    proptest! {
        #[test]
        fn pairs_are_exactly_the_shared_present_times(
            a in proptest::collection::btree_map(0i64..500, proptest::option::of(-1e5f64..1e5), 0..200),
            b in proptest::collection::btree_map(0i64..500, proptest::option::of(-1e5f64..1e5), 0..200),
        ) {
            let reference: Vec<_> = a.iter().map(|(&time, &value)| TimedValue { time, value }).collect();
            let candidate: Vec<_> = b.iter().map(|(&time, &value)| TimedValue { time, value }).collect();
            let expected: Vec<(f64, f64)> = a
                .iter()
                .filter_map(|(t, x)| Some(((*x)?, b.get(t).copied().flatten()?)))
                .collect();
            let (x, y) = pair_by_time(&reference, &candidate);
            prop_assert_eq!(x, expected.iter().map(|p| p.0).collect::<Vec<_>>());
            prop_assert_eq!(y, expected.iter().map(|p| p.1).collect::<Vec<_>>());
        }
    }
}
