//! Standard errors that survive slowly varying residuals: batch means over contiguous blocks.
//!
//! A least-squares coefficient is a sum of per-point scores (for the slope,
//! `x̃_i·e_i / Σx̃²`). Its variance is the variance of that sum, which the textbook formula
//! takes as `n` independent terms and the lag-1 model as an AR(1) series. A drift of two
//! sensors over days correlates the scores over days: neither model sees it, because the
//! white noise hides it from the lag-1 correlation. Cut the series into `B` contiguous
//! blocks, each much longer than that correlation, and the block sums `S_b` are nearly
//! independent whatever happens inside a block: `Var(Σ) ≈ B/(B−1) · Σ_b (S_b − S̄)²`.
//!
//! Twenty blocks: the estimate of a variance from `B` sums has a relative spread of
//! `√(2/(B−1))` (33 % in the variance, 16 % in the error), and an estimate divided by such an
//! error follows Student's t with `B − 1` = 19 degrees of freedom, for which ±2 covers 94 %.
//! Fewer blocks would widen that; more would shorten each block below the correlations the
//! estimate is there for. A block needs at least [`MIN_BLOCK_LEN`] points, and fewer than
//! [`MIN_BLOCKS`] blocks give no estimate (the lag-1 model is then the only one).

/// The number of blocks a long series is cut into.
pub const MAX_BLOCKS: usize = 20;
/// The fewest points a block holds.
pub const MIN_BLOCK_LEN: usize = 30;
/// Fewer blocks than this give no estimate.
pub const MIN_BLOCKS: usize = 5;

/// How many contiguous blocks `n` points are cut into; `None` when too few for an estimate.
pub fn block_count(n: usize) -> Option<usize> {
    let blocks = (n / MIN_BLOCK_LEN).min(MAX_BLOCKS);
    (blocks >= MIN_BLOCKS).then_some(blocks)
}

/// The index range of block `b` of `blocks` over `n` points (sizes differ by at most one).
pub fn block_range(n: usize, blocks: usize, b: usize) -> std::ops::Range<usize> {
    (b * n / blocks)..((b + 1) * n / blocks)
}

/// `Var(Σ_i score(i))` from the block sums, or `None` when `n` is too short.
pub fn block_variance(n: usize, score: impl Fn(usize) -> f64) -> Option<f64> {
    let blocks = block_count(n)?;
    let sums: Vec<f64> = (0..blocks)
        .map(|b| block_range(n, blocks, b).map(&score).sum())
        .collect();
    let mean = sums.iter().sum::<f64>() / blocks as f64;
    let squares: f64 = sums.iter().map(|s| (s - mean).powi(2)).sum();
    Some(squares * blocks as f64 / (blocks as f64 - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_cover_every_point_once() {
        for n in [150, 151, 599, 600, 44_640] {
            let blocks = block_count(n).expect("long enough");
            let mut next = 0;
            for b in 0..blocks {
                let range = block_range(n, blocks, b);
                assert_eq!(range.start, next);
                assert!(range.len() >= MIN_BLOCK_LEN, "{n}: {range:?}");
                next = range.end;
            }
            assert_eq!(next, n);
        }
        assert_eq!(block_count(149), None);
        assert_eq!(block_count(600), Some(20));
        assert_eq!(block_count(10_000), Some(20));
    }

    #[test]
    fn independent_scores_give_the_sum_of_their_variances() {
        // Scores ±1 alternating: every block of even length sums to 0, so the estimate is 0;
        // scores equal to 1 everywhere: all block sums equal, no spread, 0 again. A step
        // between two halves is what a drift looks like: the blocks see it.
        assert_eq!(
            block_variance(600, |i| if i % 2 == 0 { 1.0 } else { -1.0 }),
            Some(0.0)
        );
        let step = block_variance(600, |i| if i < 300 { 1.0 } else { -1.0 }).expect("estimate");
        // Block sums ±30, mean 0: 20/19 · 20 · 900.
        assert!((step - 20.0 / 19.0 * 20.0 * 900.0).abs() < 1e-9, "{step}");
    }
}
