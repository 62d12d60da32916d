//! The level order of a series: the indices of its values in increasing value, ties in time
//! order. The statistics look along it for errors that move with the level, and in it equal
//! rounded values are neighbours.
//!
//! A day of 1-second data has 86 400 values but, at the format's 0.01 nT, only some
//! thousands of distinct levels: counting them orders the day in linear time, where sorting
//! took most of a comparison's run. Counting is only a shortcut: its result is checked, and
//! values that are not on the grid (or spread over far more steps than there are values) are
//! sorted instead, so the order is the same either way.

/// Indices of `values` in increasing value by [`f64::total_cmp`], ties in index (time) order.
/// `grid` is the resolution the values were rounded to (0 when none is known).
pub fn level_order(values: &[f64], grid: f64) -> Vec<usize> {
    by_counting(values, grid).unwrap_or_else(|| by_sorting(values))
}

/// Counting sort on bins one `grid` step wide, stable, so ties keep their time order; `None`
/// when there is no grid, the bins are too many, or values sharing a bin differ in a way that
/// leaves the result out of order.
fn by_counting(values: &[f64], grid: f64) -> Option<Vec<usize>> {
    if grid.is_nan() || grid <= 0.0 || values.is_empty() || values.len() > u32::MAX as usize {
        return None;
    }
    let (low, high) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), &v| {
            (low.min(v), high.max(v))
        });
    // The bin is monotonic in the value (a subtraction and a product by a positive number
    // are), so values in different bins are already in order; the check below covers values
    // that share one. Rounding to the nearest step keeps a value sitting on the grid in its
    // step's bin whatever the last bit of the product.
    let per_step = 1.0 / grid;
    let bin = |v: f64| ((v - low) * per_step + 0.5) as usize;
    let bins = ((high - low) * per_step + 1.5).floor();
    // Counting pays while the bins are not many more than the values (a bin costs a counter
    // and a visit); beyond that, and for spans too large to count, sorting does.
    let most = values.len() as f64 * 4.0 + 1024.0;
    if !(bins.is_finite() && bins <= most) {
        return None;
    }
    let mut starts = vec![0u32; bins as usize + 1];
    let binned: Vec<u32> = values
        .iter()
        .map(|&v| {
            // In 0..bins for every finite value; a NaN (a caller's mistake) lands in 0 and
            // the check sends the series to the sort.
            let b = bin(v).min(bins as usize - 1);
            starts[b + 1] += 1;
            b as u32
        })
        .collect();
    for b in 1..starts.len() {
        starts[b] += starts[b - 1];
    }
    let mut order = vec![0usize; values.len()];
    for (i, &b) in binned.iter().enumerate() {
        let next = &mut starts[b as usize];
        order[*next as usize] = i;
        *next += 1;
    }
    // In order by value, equal values (always in one bin, kept in time order there) are in
    // time order too: this is exactly the sorted order.
    let in_order = order
        .windows(2)
        .all(|w| values[w[0]].total_cmp(&values[w[1]]).is_le());
    in_order.then_some(order)
}

fn by_sorting(values: &[f64]) -> Vec<usize> {
    // Sorting (key, index) pairs of plain integers, without an indirection per comparison, is
    // several times faster than sorting indices by their values; the index breaks ties, so the
    // order is the stable one. The key orders as `f64::total_cmp` does.
    let mut keyed: Vec<(i64, usize)> = values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let bits = v.to_bits() as i64;
            (bits ^ ((((bits >> 63) as u64) >> 1) as i64), i)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn stable_total_order(values: &[f64]) -> Vec<usize> {
        let mut expected: Vec<usize> = (0..values.len()).collect();
        expected.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
        expected
    }

    #[test]
    fn the_level_order_is_the_stable_total_order() {
        let values = [
            3.0,
            -0.0,
            0.0,
            -2.5,
            3.0,
            f64::NEG_INFINITY,
            1e-300,
            -1e-300,
            3.0,
        ];
        let expected = stable_total_order(&values);
        for grid in [0.0, 0.5, 0.01, 1e-300, f64::NAN] {
            assert_eq!(level_order(&values, grid), expected, "grid {grid}");
        }
    }

    #[test]
    fn counting_serves_values_on_the_grid_and_declines_the_rest() {
        let on_grid = [3.34, 3.33, 3.34, -0.01, 3.33, 0.0];
        assert_eq!(
            by_counting(&on_grid, 0.01),
            Some(stable_total_order(&on_grid))
        );
        // 0.004 and 0.003 share step 0 of a 0.01 grid, in the wrong order for it.
        assert_eq!(by_counting(&[0.004, 0.003], 0.01), None);
        // -0.0 before 0.0 in time but after it in total order: one step, out of order.
        assert_eq!(by_counting(&[0.0, -0.0], 0.01), None);
        // A million steps for two values.
        assert_eq!(by_counting(&[0.0, 10_000.0], 0.01), None);
        assert_eq!(by_counting(&[1.0, f64::INFINITY], 0.01), None);
        assert_eq!(by_counting(&[], 0.01), None);
    }

    proptest! {
        /// Rounded observatory values with many ties, some off the grid, any grid given:
        /// always the stable total order.
        #[test]
        fn the_order_never_depends_on_the_route(
            steps in proptest::collection::vec(-300i64..300, 0..400),
            off_grid in proptest::collection::vec((0usize..400, -0.004f64..0.004), 0..4),
            grid in prop_oneof![Just(0.0), Just(0.01), Just(0.1), Just(1.0), 1e-4f64..1.0],
        ) {
            let mut values: Vec<f64> = steps.iter().map(|&s| 21_000.0 + s as f64 * 0.01).collect();
            for (i, nudge) in off_grid {
                if let Some(v) = values.get_mut(i) {
                    *v += nudge;
                }
            }
            prop_assert_eq!(level_order(&values, grid), stable_total_order(&values));
        }
    }
}
