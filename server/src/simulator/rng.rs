//! A small seeded pseudo-random generator for the simulator's noise and hand errors.
//!
//! SplitMix64 (Steele, Lea & Flood 2014): 64 bits of state, passes BigCrush, and every seed,
//! zero included, gives a full-period stream. Gaussian deviates come from the Box–Muller
//! transform. Our own few lines rather than a crate, so that a seed gives the same noise on
//! every platform and crate version: simulations are reproducible bit for bit.

/// A deterministic stream of pseudo-random numbers.
#[derive(Debug, Clone)]
pub struct SimRng {
    state: u64,
    /// The second deviate of the last Box–Muller pair, not yet handed out.
    spare_gaussian: Option<f64>,
}

impl SimRng {
    /// A stream from a seed.
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed,
            spare_gaussian: None,
        }
    }

    /// An independent stream for one purpose (instrument noise, reference noise, hand errors…):
    /// the same seed with a different `stream` number gives unrelated numbers, and drawing from
    /// one stream never shifts another.
    pub fn derived(seed: u64, stream: u64) -> Self {
        let mut mixer = SimRng::new(seed ^ stream.wrapping_mul(0xA24B_AED4_963E_E407));
        Self::new(mixer.next_u64())
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform deviate in (0, 1]: never 0, so its logarithm is finite.
    pub fn uniform_open0(&mut self) -> f64 {
        // 53 random bits, shifted by one so the result is in 1..=2^53.
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// A standard normal deviate (mean 0, standard deviation 1).
    pub fn gaussian(&mut self) -> f64 {
        if let Some(spare) = self.spare_gaussian.take() {
            return spare;
        }
        let radius = (-2.0 * self.uniform_open0().ln()).sqrt();
        let angle = std::f64::consts::TAU * self.uniform_open0();
        self.spare_gaussian = Some(radius * angle.sin());
        radius * angle.cos()
    }

    /// A normal deviate with standard deviation `sigma` (0 gives exactly 0).
    pub fn normal(&mut self, sigma: f64) -> f64 {
        if sigma == 0.0 {
            0.0
        } else {
            sigma * self.gaussian()
        }
    }

    /// A random byte.
    pub fn byte(&mut self) -> u8 {
        (self.next_u64() >> 56) as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_different_seed_different_stream() {
        let mut a = SimRng::new(42);
        let mut b = SimRng::new(42);
        let mut c = SimRng::new(43);
        let xs: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
        let zs: Vec<u64> = (0..8).map(|_| c.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
    }

    #[test]
    fn derived_streams_differ() {
        let mut a = SimRng::derived(7, 1);
        let mut b = SimRng::derived(7, 2);
        assert_ne!(a.next_u64(), b.next_u64());
    }

    #[test]
    fn gaussian_has_unit_variance_and_zero_mean() {
        let mut rng = SimRng::new(2024);
        let n = 200_000;
        let draws: Vec<f64> = (0..n).map(|_| rng.gaussian()).collect();
        let mean = draws.iter().sum::<f64>() / n as f64;
        let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // Standard error of the mean 1/√n ≈ 0.0022; of the variance √(2/n) ≈ 0.0032.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        // About 4.55 % of draws lie beyond 2σ.
        let beyond = draws.iter().filter(|x| x.abs() > 2.0).count() as f64 / n as f64;
        assert!((beyond - 0.0455).abs() < 0.003, "tail fraction {beyond}");
    }

    #[test]
    fn uniform_never_returns_zero_and_stays_in_range() {
        let mut rng = SimRng::new(0);
        for _ in 0..10_000 {
            let u = rng.uniform_open0();
            assert!(u > 0.0 && u <= 1.0, "{u}");
        }
    }

    #[test]
    fn normal_with_zero_sigma_is_exactly_zero() {
        let mut rng = SimRng::new(5);
        assert_eq!(rng.normal(0.0), 0.0);
        let x = rng.normal(3.0);
        assert!(x != 0.0 && x.is_finite());
    }
}
