//! Decimation filters: 10 Hz → 1 s and 1 s → 1 min, as observatories make their 1-second and
//! 1-minute data (pure functions, no I/O).
//!
//! Both are symmetric (zero-phase) Gaussian FIR filters, normalised to a gain of 1 at zero
//! frequency, evaluated on the output grid and centred on the output time stamp:
//!
//! - **1 s → 1 min** ([`second_to_minute`]): the INTERMAGNET-recommended Gaussian filter — 91
//!   taps at 1 s, from −45 s to +45 s about the minute (the `filtered 1-minute (00:15-01:45)`
//!   of INTERMAGNET file headers), `w(t) ∝ exp(−t² / 2σ²)` with σ = 15.8734 s (INTERMAGNET
//!   Technical Reference Manual, one-minute data, "Data sampling and filtering"; the same taps
//!   as USGS geomag-algorithms, `FilterAlgorithm`, step "Intermagnet One Minute":
//!   `scipy.signal.get_window(("gaussian", 15.8734), 91)`). Its response, nearly
//!   `exp(−2π²σ²f²)` (the taps stop at 2.8 σ), is 0.714 at 1/120 Hz (the 1-minute Nyquist
//!   frequency; −3 dB at a 118 s period), 0.250 at a 60 s period, 0.948 at 5 min, 0.987 at
//!   10 min.
//! - **10 Hz → 1 s** ([`ten_hz_to_second`]): INTERMAGNET does not prescribe a filter for
//!   1-second data (Technical Reference Manual, one-second data, "Data sampling and filtering":
//!   any filter meeting the 1-second specification; examples in its appendix). This is the
//!   Gaussian MagPy applies by default to data faster than 2 Hz (`DataStream.filter()`: a
//!   window of 3.33 s, 33 taps at 0.1 s from −1.6 s to +1.6 s, σ = √(ln 2)·33/(2π) samples
//!   = 0.437267 s): −3 dB at 0.303 Hz, 0.389 at 0.5 Hz (the 1-second Nyquist frequency),
//!   0.023 at 1 Hz, 7·10⁻⁵ at 5 Hz (the 10 Hz Nyquist frequency).
//!
//! Gaps: a missing input never becomes a value by filling. An output is computed from the
//! inputs present in its window, with the weights renormalised over them, only when they carry
//! at least 90 % of the filter's weight (the INTERMAGNET rule for missing values: "mean or
//! filtered values may be calculated when 90% or more of the values required for calculation
//! are available … 90% of the weight of the filter"); otherwise the output is missing.

/// The least share of a window's weight that must be present for an output value.
pub const MIN_WEIGHT: f64 = 0.9;

/// A symmetric FIR filter that decimates a regular series.
#[derive(Debug, Clone, PartialEq)]
pub struct DecimationFilter {
    /// What it is, for file headers: `INTERMAGNET Gaussian 1 s → 1 min`.
    pub name: &'static str,
    /// The taps from −half to +half input samples, summing to 1.
    pub taps: Vec<f64>,
    /// Input sample period in milliseconds.
    pub input_period_ms: i64,
    /// Output sample period in milliseconds (a multiple of the input period).
    pub output_period_ms: i64,
}

impl DecimationFilter {
    /// Input samples either side of the centre.
    pub fn half_width(&self) -> usize {
        self.taps.len() / 2
    }

    /// The amplitude response at `frequency_hz`: `Σ wⱼ·cos(2π f j Δt)` (real: the filter is
    /// symmetric, so it shifts no phase).
    pub fn response(&self, frequency_hz: f64) -> f64 {
        let dt = self.input_period_ms as f64 / 1000.0;
        let half = self.half_width() as f64;
        self.taps
            .iter()
            .enumerate()
            .map(|(i, w)| w * (std::f64::consts::TAU * frequency_hz * (i as f64 - half) * dt).cos())
            .sum()
    }
}

/// `n` (odd) Gaussian taps with standard deviation `sigma` in samples, normalised to sum 1.
pub fn gaussian_taps(n: usize, sigma: f64) -> Vec<f64> {
    let half = (n / 2) as f64;
    let raw: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 - half;
            (-t * t / (2.0 * sigma * sigma)).exp()
        })
        .collect();
    let sum: f64 = raw.iter().sum();
    raw.into_iter().map(|w| w / sum).collect()
}

/// σ of the INTERMAGNET 1-minute Gaussian, in seconds (1-second samples).
pub const MINUTE_SIGMA_S: f64 = 15.8734;
/// Taps of the INTERMAGNET 1-minute Gaussian.
pub const MINUTE_TAPS: usize = 91;
/// Taps of the 10 Hz → 1 s Gaussian (MagPy's default window of 3.33 s at 0.1 s).
pub const SECOND_TAPS: usize = 33;

/// σ of the 10 Hz → 1 s Gaussian in 0.1 s samples: MagPy's `0.83255461 · N / 2π`
/// (0.83255461 = √(ln 2)).
pub fn second_sigma_samples() -> f64 {
    std::f64::consts::LN_2.sqrt() * SECOND_TAPS as f64 / std::f64::consts::TAU
}

/// The INTERMAGNET Gaussian for 1-minute values from 1-second values.
pub fn second_to_minute() -> DecimationFilter {
    DecimationFilter {
        name: "INTERMAGNET Gaussian, 91 taps at 1 s (-45 s..+45 s), sigma 15.8734 s",
        taps: gaussian_taps(MINUTE_TAPS, MINUTE_SIGMA_S),
        input_period_ms: 1000,
        output_period_ms: 60_000,
    }
}

/// The Gaussian for 1-second values from 10 Hz values.
pub fn ten_hz_to_second() -> DecimationFilter {
    DecimationFilter {
        name: "Gaussian, 33 taps at 0.1 s (-1.6 s..+1.6 s), sigma 0.4373 s",
        taps: gaussian_taps(SECOND_TAPS, second_sigma_samples()),
        input_period_ms: 100,
        output_period_ms: 1000,
    }
}

/// Values at `start_ms + i·period_ms` (milliseconds on any fixed epoch, e.g. Unix time);
/// `None` where there is no value.
#[derive(Debug, Clone, PartialEq)]
pub struct RegularSeries {
    pub start_ms: i64,
    pub period_ms: i64,
    pub values: Vec<Option<f64>>,
}

impl RegularSeries {
    /// The value at `time_ms`, `None` off the series or off its grid.
    pub fn at(&self, time_ms: i64) -> Option<f64> {
        let offset = time_ms - self.start_ms;
        if offset < 0 || offset % self.period_ms != 0 {
            return None;
        }
        let index = usize::try_from(offset / self.period_ms).ok()?;
        self.values.get(index).copied().flatten()
    }
}

/// Filters `input` and samples the result at `output_start_ms + k·output_period` for
/// `k < count`, each value centred on its time (see the module documentation for gaps).
///
/// The input's period must be the filter's; output times off the input grid have no input
/// at their centre and come out missing.
pub fn decimate(
    filter: &DecimationFilter,
    input: &RegularSeries,
    output_start_ms: i64,
    count: usize,
) -> RegularSeries {
    let half = filter.half_width() as i64;
    let step = filter.input_period_ms;
    let mut values = Vec::with_capacity(count);
    for k in 0..count as i64 {
        let centre = output_start_ms + k * filter.output_period_ms;
        let offset = centre - input.start_ms;
        let value = if input.period_ms != step || offset % step != 0 {
            None
        } else {
            let centre_index = offset / step;
            let (mut sum, mut weight) = (0.0, 0.0);
            for (j, w) in filter.taps.iter().enumerate() {
                let index = centre_index + j as i64 - half;
                if let Some(Some(v)) = usize::try_from(index)
                    .ok()
                    .and_then(|i| input.values.get(i))
                {
                    sum += w * v;
                    weight += w;
                }
            }
            // The taps sum to 1, so `weight` is the present share.
            (weight >= MIN_WEIGHT - 1e-12).then(|| sum / weight)
        };
        values.push(value);
    }
    RegularSeries {
        start_ms: output_start_ms,
        period_ms: filter.output_period_ms,
        values,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn series(period_ms: i64, n: usize, f: impl Fn(f64) -> f64) -> RegularSeries {
        RegularSeries {
            start_ms: 0,
            period_ms,
            values: (0..n)
                .map(|i| Some(f(i as f64 * period_ms as f64 / 1000.0)))
                .collect(),
        }
    }

    #[test]
    fn taps_are_the_documented_gaussians() {
        for filter in [second_to_minute(), ten_hz_to_second()] {
            assert!((filter.taps.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            let n = filter.taps.len();
            assert_eq!(n % 2, 1);
            for i in 0..n / 2 {
                assert_eq!(filter.taps[i], filter.taps[n - 1 - i], "symmetric");
            }
        }
        let minute = second_to_minute();
        assert_eq!(minute.taps.len(), 91);
        // exp(−45² / (2 · 15.8734²)) of the centre tap at the edges.
        let edge = minute.taps[0] / minute.taps[45];
        assert!((edge - (-(45.0f64 * 45.0) / (2.0 * 15.8734 * 15.8734)).exp()).abs() < 1e-15);
        assert!(
            (minute.taps[45] - 0.025_237).abs() < 1e-6,
            "{}",
            minute.taps[45]
        );
        let second = ten_hz_to_second();
        assert_eq!(second.taps.len(), 33);
        assert!((second_sigma_samples() - 4.372_671).abs() < 1e-6);
    }

    #[test]
    fn documented_responses() {
        let minute = second_to_minute();
        // The 1-minute Nyquist frequency, −3 dB, a 60 s, 5 min and 10 min period.
        assert!((minute.response(1.0 / 120.0) - 0.714).abs() < 1e-3);
        assert!((minute.response(1.0 / 118.2) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-3);
        assert!((minute.response(1.0 / 60.0) - 0.250).abs() < 1e-3);
        assert!((minute.response(1.0 / 300.0) - 0.948).abs() < 1e-3);
        assert!((minute.response(1.0 / 600.0) - 0.987).abs() < 1e-3);
        assert!((minute.response(0.0) - 1.0).abs() < 1e-15);
        let second = ten_hz_to_second();
        assert!((second.response(0.303) - 0.707).abs() < 2e-3);
        assert!((second.response(0.5) - 0.389).abs() < 2e-3);
        assert!((second.response(1.0) - 0.023).abs() < 1e-3);
        assert!((second.response(5.0) - 6.8e-5).abs() < 1e-6);
    }

    /// A sine of known period comes out with the documented amplitude and no phase shift.
    #[test]
    fn a_sine_comes_out_scaled_by_the_response() {
        for (filter, period_s, n) in [
            (second_to_minute(), 120.0, 7200),
            (second_to_minute(), 300.0, 7200),
            (ten_hz_to_second(), 2.0, 3000),
            (ten_hz_to_second(), 10.0, 3000),
        ] {
            let omega = std::f64::consts::TAU / period_s;
            let input = series(filter.input_period_ms, n, |t| {
                5.0 + 3.0 * (omega * t + 0.4).sin()
            });
            let out_step = filter.output_period_ms;
            let start = 2 * out_step;
            let count = (n as i64 * filter.input_period_ms / out_step - 4) as usize;
            let output = decimate(&filter, &input, start, count);
            let gain = filter.response(1.0 / period_s);
            for (k, value) in output.values.iter().enumerate() {
                let t = (start + k as i64 * out_step) as f64 / 1000.0;
                let expected = 5.0 + 3.0 * gain * (omega * t + 0.4).sin();
                let value = value.expect("a full window");
                assert!(
                    (value - expected).abs() < 1e-9,
                    "{period_s} s at {t}: {value}"
                );
            }
        }
    }

    /// A step comes out as the running sum of the taps, centred: half-way (plus half the
    /// centre tap) at the step, and 10 %–90 % over 2.563 σ.
    #[test]
    fn a_step_comes_out_as_the_running_sum_of_the_taps() {
        let filter = second_to_minute();
        // 1-second input stepping from 0 to 1 at t = 600 s; outputs every minute and, to see
        // the shape, the 1-second grid through a filter with a 1 s output period.
        let input = series(1000, 1200, |t| if t >= 600.0 { 1.0 } else { 0.0 });
        let mut dense = filter.clone();
        dense.output_period_ms = 1000;
        let out = decimate(&dense, &input, 500_000, 201);
        for (k, value) in out.values.iter().enumerate() {
            let t = 500 + k as i64;
            // Taps at input times ≥ 600 s count: those with index j ≥ 600 − t + 45.
            let first = (600 - t + 45).clamp(0, 91) as usize;
            let expected: f64 = filter.taps[first..].iter().sum();
            assert!(
                (value.expect("full window") - expected).abs() < 1e-12,
                "{t}"
            );
        }
        let at = |t: i64| out.values[(t - 500) as usize].expect("value");
        assert!((at(600) - (0.5 + filter.taps[45] / 2.0)).abs() < 1e-12);
        assert!(
            at(554) < 1e-9 && at(646) > 1.0 - 1e-9,
            "outside ±45 s: exact"
        );
        // Rise time: 10 % to 90 % in ≈ 2.563 σ = 40.7 s.
        let ten = (500..700).find(|&t| at(t) >= 0.1).expect("rises");
        let ninety = (500..700).find(|&t| at(t) >= 0.9).expect("rises");
        assert!(((ninety - ten) as f64 - 2.563 * MINUTE_SIGMA_S).abs() <= 1.5);
        // The minute outputs sample the same curve.
        let minutes = decimate(&filter, &input, 540_000, 3);
        assert_eq!(minutes.values[1], Some(at(600)));
        assert_eq!(minutes.values[0], Some(0.0));
        assert_eq!(minutes.values[2], Some(1.0));
    }

    #[test]
    fn gaps_are_never_filled_beyond_the_allowance() {
        let filter = second_to_minute();
        let mut input = series(1000, 600, |t| 20_000.0 + t * 0.01);
        // One missing second inside a minute's window: still a value (weight ≥ 90 %), and the
        // same linear ramp (the renormalised weights stay symmetric about the centre only
        // approximately, so within a hundredth of a step).
        input.values[300] = None;
        let out = decimate(&filter, &input, 60_000, 9);
        for value in &out.values {
            assert!(value.is_some());
        }
        let expected = 20_000.0 + 300.0 * 0.01;
        assert!((out.values[4].expect("value") - expected).abs() < 1e-3);
        // Ten missing seconds at the centre of the 5-minute window remove ≈ 25 % of its
        // weight: missing, and only the windows that reach the gap are affected.
        for i in 295..305 {
            input.values[i] = None;
        }
        let out = decimate(&filter, &input, 60_000, 9);
        assert_eq!(out.values[4], None, "the gap's own minute");
        assert!(out.values[3].is_some() && out.values[5].is_some());
        // Outside the recording: missing, not extrapolated.
        let edge = decimate(&filter, &input, 0, 1);
        assert!(edge.values[0].is_none(), "half the window before the start");
        let late = decimate(&filter, &input, 660_000, 1);
        assert_eq!(late.values[0], None);
        // Off the input grid (an output time between two inputs): missing.
        let off = decimate(&filter, &input, 60_500, 1);
        assert_eq!(off.values[0], None);
    }

    proptest! {
        /// A constant stays that constant wherever enough of the window is present, whatever
        /// is missing; and an output is missing exactly when less than 90 % of its weight is.
        #[test]
        fn constant_in_constant_out(
            level in -60_000.0f64..60_000.0,
            missing in proptest::collection::vec(any::<bool>(), 400),
        ) {
            let filter = second_to_minute();
            let input = RegularSeries {
                start_ms: 0,
                period_ms: 1000,
                values: missing.iter().map(|&m| (!m).then_some(level)).collect(),
            };
            let out = decimate(&filter, &input, 60_000, 5);
            for (k, value) in out.values.iter().enumerate() {
                let centre = 60 + 60 * k as i64;
                let present: f64 = filter.taps.iter().enumerate()
                    .filter(|(j, _)| {
                        let i = centre + *j as i64 - 45;
                        i >= 0 && (i as usize) < missing.len() && !missing[i as usize]
                    })
                    .map(|(_, w)| w)
                    .sum();
                match value {
                    Some(v) => {
                        prop_assert!(present >= MIN_WEIGHT - 1e-12);
                        prop_assert!((v - level).abs() <= 1e-9 * (1.0 + level.abs()));
                    }
                    None => prop_assert!(present < MIN_WEIGHT),
                }
            }
        }
    }
}
