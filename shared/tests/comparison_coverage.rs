//! The comparison's stated errors used as they must be used: over many random draws on the
//! real files in `tests/fixtures` (a month of Boulder minutes, three hours of Conrad
//! Observatory seconds), a candidate made from the reference with a known scale, an offset,
//! AR(1) noise and a slow drift, rounded to IAGA-2002's two decimals. The true ratio must lie
//! within ±2 stated standard errors 90–98 % of the time, and where there is no drift the
//! errors must stay tight.
//!
//! The drifts are what two real fluxgates show from their temperature coefficients: a linear
//! part of up to 1 nT a month and a wander of up to 0.3 nT over periods of days to weeks.

use taratura_shared::comparison::{Precision, compare_timed};

use crate::iaga_fixture::{Element, element as fixture};
use crate::vector_support::Draws;

const MONTH_S: f64 = 30.0 * 86_400.0;

/// What a draw puts into the candidate besides the scale and the offset.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Disturbance {
    /// Independent noise only.
    White,
    /// AR(1) noise, correlated over several samples.
    Correlated,
    /// AR(1) noise and a slow drift.
    Drifting,
}

/// `candidate = ratio · field + offset + noise + drift`, rounded to 0.01, where the reference
/// file holds the field rounded to 0.01.
fn candidate(element: &Element, kind: Disturbance, ratio: f64, draws: &mut Draws) -> Vec<f64> {
    let offset = draws.uniform(-50.0, 50.0);
    let sigma = [0.003, 0.01, 0.03, 0.1][(draws.next_u64() % 4) as usize];
    let phi = match kind {
        Disturbance::White => 0.0,
        _ => draws.uniform(0.3, 0.98),
    };
    let (slope_per_s, wander) = if kind == Disturbance::Drifting {
        let slope = draws.uniform(-1.0, 1.0) / MONTH_S;
        let waves: Vec<(f64, f64, f64)> = (0..3)
            .map(|_| {
                (
                    draws.uniform(0.0, 0.1),
                    draws.uniform(5.0, 60.0) * 86_400.0,
                    draws.uniform(0.0, std::f64::consts::TAU),
                )
            })
            .collect();
        (slope, waves)
    } else {
        (0.0, Vec::new())
    };
    let innovation = sigma * (1.0 - phi * phi).sqrt();
    let mut noise = sigma * draws.gauss();
    element
        .values
        .iter()
        .zip(&element.times_s)
        .map(|(&x, &t)| {
            noise = phi * noise + innovation * draws.gauss();
            let drift = slope_per_s * t
                + wander
                    .iter()
                    .map(|(a, period, phase)| {
                        a * (std::f64::consts::TAU * t / period + phase).sin()
                    })
                    .sum::<f64>();
            // The file's value is the field rounded to 0.01: the field itself lies anywhere
            // within half a step of it. The candidate rounds the same field independently.
            let field = x + draws.uniform(-0.005, 0.005);
            ((ratio * field + offset + noise + drift) / 0.01).round() * 0.01
        })
        .collect()
}

/// How the stated errors did over a set of draws.
#[derive(Default)]
struct Coverage {
    within: usize,
    trials: usize,
    /// |found − truth| / stated error of each draw.
    z: Vec<f64>,
    /// Stated error / the error stated before the drift and the blocks (the lag-1 model and
    /// the rounding floor, no drift fitted), on the white-noise draws.
    to_before: Vec<f64>,
}

impl Coverage {
    fn add(&mut self, z: f64, to_before: Option<f64>) {
        self.trials += 1;
        self.within += usize::from(z.abs() <= 2.0);
        self.z.push(z.abs());
        self.to_before.extend(to_before);
    }
    fn share(&self) -> f64 {
        self.within as f64 / self.trials as f64
    }
    fn median(values: &[f64]) -> f64 {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN)
    }
}

impl std::fmt::Display for Coverage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:>3} of {:>3} within ±2σ ({:.1} %), median |error|/σ {:.2}",
            self.within,
            self.trials,
            100.0 * self.share(),
            Self::median(&self.z),
        )?;
        if !self.to_before.is_empty() {
            write!(
                f,
                ", median σ/σ_before {:.2}",
                Self::median(&self.to_before)
            )?;
        }
        Ok(())
    }
}

fn coverage_on(elements: &[Element], draws_per_kind: usize, seed: u64) -> [Coverage; 3] {
    let mut draws = Draws(seed);
    let kinds = [
        Disturbance::White,
        Disturbance::Correlated,
        Disturbance::Drifting,
    ];
    let mut out: [Coverage; 3] = Default::default();
    for (k, kind) in kinds.into_iter().enumerate() {
        for i in 0..draws_per_kind {
            let element = &elements[i % elements.len()];
            let ratio = draws.uniform(0.999, 1.001);
            let y = candidate(element, kind, ratio, &mut draws);
            let c = compare_timed(
                element.name,
                Some(&element.times_s),
                &element.values,
                &y,
                &Precision::default(),
            )
            .expect("comparison");
            // The error stated before this one (no drift, the lag-1 model and the floor
            // alone), on white noise where it was right.
            let before = (kind == Disturbance::White).then(|| {
                compare_timed(
                    element.name,
                    Some(&element.times_s),
                    &element.values,
                    &y,
                    &Precision {
                        drift: false,
                        ..Precision::default()
                    },
                )
                .expect("comparison")
                .scale_ratio_std_error_local
            });
            out[k].add(
                (c.scale_ratio - ratio) / c.scale_ratio_std_error,
                before.map(|before| c.scale_ratio_std_error / before),
            );
        }
        eprintln!("{kind:?}: {}", out[k]);
    }
    out
}

/// Each kind covered 90–98 %; on white noise, the errors at most `limit` times those stated
/// before.
fn check(name: &str, coverage: &[Coverage; 3], limit: f64) {
    for (kind, c) in ["white", "AR(1)", "drifting"].iter().zip(coverage) {
        assert!((0.90..=0.98).contains(&c.share()), "{name}, {kind}: {c}");
    }
    let white = &coverage[0];
    assert!(
        Coverage::median(&white.to_before) <= limit,
        "{name}: on white noise the errors must stay within {limit}× those stated before: {white}"
    );
}

#[test]
fn a_month_of_minutes_with_drift_is_covered() {
    let elements = [
        fixture("usgs/BOU201601vmin.min", "H"),
        fixture("usgs/BOU201601vmin.min", "Z"),
    ];
    let coverage = coverage_on(&elements, 150, 0xD81F_7001);
    check("BOU January 2016 minutes", &coverage, 1.5);
}

#[test]
fn three_hours_of_seconds_with_correlated_noise_are_covered() {
    let elements = [
        fixture("magpy/wic20180829_0400-0659vsec.sec", "H"),
        fixture("magpy/wic20180829_0400-0659vsec.sec", "Z"),
        fixture("magpy/wic20180829_0400-0659vsec.sec", "E"),
    ];
    let coverage = coverage_on(&elements, 150, 0xD81F_7002);
    // Three hours in which H falls by 17 nT: the drift's line takes much of the reference's
    // variance, and the scale is measured on what is left — the price of not mistaking a
    // drift of 0.004 nT in three hours (1 nT a month) for a scale error of hundreds of ppm.
    // Without the line the drifting draws were covered 63 % of the time (median |z| 1.51).
    check("WIC 2018-08-29 seconds", &coverage, 2.5);
}
