//! The clock offset found from the data, on real one-second data (three hours of the Conrad
//! Observatory, `tests/fixtures/magpy`): a candidate made from the reference moved by a known
//! shift, with a scale, an offset, noise and IAGA-2002's rounding. The shift must be recovered
//! within its stated error — over many draws, within ±2 errors 90–98 % of the time — and a
//! quiet record must say that it cannot resolve one.

use taratura_shared::comparison::{
    ComponentComparison, Precision, compare_timed, estimate_time_shift,
};

use crate::vector_support::Draws;

/// The values of `element` of a fixture that has no gaps, one a second.
fn column(relative: &str, element: &'static str) -> Vec<f64> {
    let e = crate::iaga_fixture::element(relative, element);
    assert!(
        e.times_s.windows(2).all(|w| w[1] - w[0] == 1.0),
        "{relative}: a gap in {element}"
    );
    e.values
}

/// The comparison of the pairs at their times.
fn compare(
    times: &[f64],
    reference: &[f64],
    candidate: &[f64],
    align_time: bool,
) -> ComponentComparison {
    let precision = Precision {
        align_time,
        ..Precision::default()
    };
    compare_timed("H", Some(times), reference, candidate, &precision).expect("comparison")
}

/// The field between the samples by Lanczos interpolation over 64 samples either side: close to
/// the band-limited ideal, and a different rule from the estimator's own (a Hann-windowed sinc
/// over 4), so that the test does not grade the estimator by its own rule. (A shorter Lanczos,
/// a = 3, is itself off by a percent of the shift at these frequencies.)
fn lanczos(series: &[f64], u: f64) -> Option<f64> {
    let a: i64 = 64;
    let i = u.floor() as i64;
    let sinc = |x: f64| {
        if x == 0.0 {
            1.0
        } else {
            let p = std::f64::consts::PI * x;
            p.sin() / p
        }
    };
    let (mut sum, mut weights) = (0.0, 0.0);
    for j in (i - a + 1)..=(i + a) {
        let value = *series.get(usize::try_from(j).ok()?)?;
        let x = u - j as f64;
        let w = sinc(x) * sinc(x / a as f64);
        sum += w * value;
        weights += w;
    }
    Some(sum / weights)
}

/// A candidate that writes at `t` the field of `t − shift_s`, scaled, offset, with white noise
/// `sigma`, rounded to 0.01; the times and the reference are those it has a value for.
fn shifted(
    field: &[f64],
    shift_s: f64,
    sigma: f64,
    draws: &mut Draws,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (mut times, mut reference, mut candidate) = (Vec::new(), Vec::new(), Vec::new());
    let ratio = draws.uniform(0.999, 1.001);
    let offset = draws.uniform(-30.0, 30.0);
    for (k, &x) in field.iter().enumerate() {
        if let Some(value) = lanczos(field, k as f64 - shift_s) {
            let y = ratio * value + offset + sigma * draws.gauss();
            times.push(k as f64);
            reference.push(x);
            candidate.push((y / 0.01).round() * 0.01);
        }
    }
    (times, reference, candidate)
}

#[test]
fn known_shifts_are_recovered_within_their_errors() {
    let h = column("magpy/wic20180829_0400-0659vsec.sec", "H");
    let mut draws = Draws(0x5_1F7);
    for shift in [0.3, 2.3, -2.3] {
        let (times, reference, candidate) = shifted(&h, shift, 0.01, &mut draws);
        let found = estimate_time_shift(&times, &reference, &candidate, true).expect("a shift");
        eprintln!(
            "WIC H shifted by {shift} s: found {:.3} s ± {:.3} s",
            found.shift_s, found.std_error_s
        );
        assert!(found.resolvable, "{found:?}");
        assert!(
            (found.shift_s - shift).abs() <= 3.0 * found.std_error_s,
            "{shift}: {found:?}"
        );
        assert!(found.std_error_s < 0.05, "{found:?}");
    }
}

#[test]
fn the_shift_error_is_calibrated_over_many_draws() {
    let elements = [
        column("magpy/wic20180829_0400-0659vsec.sec", "H"),
        column("magpy/wic20180829_0400-0659vsec.sec", "Z"),
        column("magpy/wic20180829_0400-0659vsec.sec", "E"),
    ];
    let mut draws = Draws(0x5_1F8);
    let trials = 120;
    let mut within = 0;
    let mut z = Vec::new();
    for i in 0..trials {
        let shift = draws.uniform(-3.0, 3.0);
        let sigma = [0.003, 0.01, 0.03][(draws.next_u64() % 3) as usize];
        let (times, reference, candidate) = shifted(&elements[i % 3], shift, sigma, &mut draws);
        let found = estimate_time_shift(&times, &reference, &candidate, true).expect("a shift");
        let score = (found.shift_s - shift) / found.std_error_s;
        within += usize::from(score.abs() <= 2.0);
        z.push(score.abs());
    }
    z.sort_by(f64::total_cmp);
    let share = within as f64 / trials as f64;
    eprintln!(
        "time shift: {within} of {trials} within ±2σ ({:.1} %), median |error|/σ {:.2}",
        100.0 * share,
        z[trials / 2]
    );
    assert!((0.90..=0.98).contains(&share), "{within} of {trials}");
}

#[test]
fn a_shift_aligns_the_series_when_asked() {
    let h = column("magpy/wic20180829_0400-0659vsec.sec", "H");
    let mut draws = Draws(0x5_1F9);
    let (times, reference, candidate) = shifted(&h, 2.3, 0.01, &mut draws);
    let plain = compare(&times, &reference, &candidate, false);
    let aligned = compare(&times, &reference, &candidate, true);
    assert!(aligned.time_aligned && !plain.time_aligned);
    assert_eq!(aligned.time_shift_s, plain.time_shift_s);
    // Moved back, the candidate overlays the reference: the residuals shrink to the noise and
    // rounding, and the scale's error with them.
    assert!(
        aligned.fit_rms < 0.5 * plain.fit_rms,
        "{} vs {}",
        aligned.fit_rms,
        plain.fit_rms
    );
    assert!(aligned.scale_ratio_std_error < plain.scale_ratio_std_error);
    assert!(
        aligned.verdict.contains("was moved by it before the fit"),
        "{}",
        aligned.verdict
    );
    assert!(
        plain.verdict.contains("later than the reference"),
        "{}",
        plain.verdict
    );
}

#[test]
fn a_quiet_quarter_hour_cannot_resolve_a_shift() {
    // Boulder, 2020-01-01 00:00–00:15: H spans 0.64 nT in 15 minutes, and a candidate with
    // 0.03 nT of noise (a one-second LEMI-025 is quieter; a noisier site is not).
    let h = column("usgs/BOU20200101vsec.sec", "H");
    let mut draws = Draws(0x5_1FA);
    let (times, reference, candidate) = shifted(&h, 2.3, 0.03, &mut draws);
    let c = compare(&times, &reference, &candidate, false);
    eprintln!("quiet: {}", c.verdict);
    assert!(!c.time_shift_resolvable, "{c:?}");
    assert!(c.time_shift_std_error_s.is_some_and(|e| e > 0.1), "{c:?}");
    assert!(
        c.verdict
            .contains("a time shift is not resolvable from these data")
            || c.verdict.contains("no time shift could be estimated"),
        "{}",
        c.verdict
    );
}
