//! Sanity bounds for coefficient values: a guard against typing or unit mistakes before
//! anything is written to an instrument.
//!
//! These are **sanity bounds, not truths**. They bracket the seed instrument's values and the
//! vendor manual's orders of magnitude (K1 ≈ ±2.1 nT/code, K2 ≈ ±9.4·10⁻⁵ nT/code) with
//! generous margins; an instrument outside them is suspicious, not necessarily wrong. Bounds
//! are on the magnitude because the sign of K1/K2 is set by the winding.

use serde::{Deserialize, Serialize};

use super::{CoefficientKey, Coefficients};

/// Allowed magnitude of a coefficient: `min_abs ≤ |value| ≤ max_abs`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlausibleRange {
    pub min_abs: f64,
    pub max_abs: f64,
}

impl PlausibleRange {
    /// Whether `value` is finite and its magnitude lies within the range.
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite() && (self.min_abs..=self.max_abs).contains(&value.abs())
    }
}

impl CoefficientKey {
    /// The sanity bound of this coefficient (see the module documentation).
    pub const fn plausible_range(self) -> PlausibleRange {
        let (min_abs, max_abs) = match self {
            // Offsets: 0 on the seed instrument; their unit is not documented, so only
            // absurd values are caught.
            CoefficientKey::Ax1 | CoefficientKey::Ay1 | CoefficientKey::Az1 => (0.0, 1.0e4),
            CoefficientKey::Ax2 | CoefficientKey::Ay2 | CoefficientKey::Az2 => (0.0, 1.0e4),
            // Non-orthogonality in rad: 0.05 rad ≈ 2.9°, far beyond any usable sensor.
            CoefficientKey::Kxy | CoefficientKey::Kyz | CoefficientKey::Kxz => (0.0, 0.05),
            // ±32767 codes × K1 must span roughly the ±70 000 nT compensation band.
            CoefficientKey::K1x | CoefficientKey::K1y | CoefficientKey::K1z => (1.5, 3.0),
            CoefficientKey::K2x | CoefficientKey::K2y | CoefficientKey::K2z => (5.0e-5, 2.0e-4),
            // Thermometer slope in °C/code: the seed has 7.516·10⁻³.
            CoefficientKey::Ktf | CoefficientKey::Kte => (1.0e-3, 5.0e-2),
            // Thermometer offset in °C: the seed has −236 and −237.
            CoefficientKey::Ktf0 | CoefficientKey::Kte0 => (0.0, 1.0e3),
            // Voltmeter scale: the seed has 1.233.
            CoefficientKey::Kvbat => (0.5, 3.0),
        };
        PlausibleRange { min_abs, max_abs }
    }
}

/// A coefficient outside its sanity bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Implausible {
    pub key: CoefficientKey,
    pub value: f64,
    pub range: PlausibleRange,
}

impl Coefficients {
    /// Every coefficient outside its sanity bound (or not finite), in block order; empty when
    /// all are plausible.
    pub fn check_plausible(&self) -> Vec<Implausible> {
        CoefficientKey::ALL
            .into_iter()
            .filter_map(|key| {
                let value = self.get(key);
                let range = key.plausible_range();
                (!range.contains(value)).then_some(Implausible { key, value, range })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Axis;

    #[test]
    fn the_seed_instrument_is_plausible() {
        assert_eq!(Coefficients::seed_example().check_plausible(), vec![]);
    }

    #[test]
    fn all_zero_coefficients_are_not() {
        let keys: Vec<CoefficientKey> = Coefficients::zero()
            .check_plausible()
            .into_iter()
            .map(|i| i.key)
            .collect();
        use CoefficientKey::*;
        assert_eq!(keys, [K1x, K1y, K1z, K2x, K2y, K2z, Ktf, Kte, Kvbat]);
    }

    #[test]
    fn k1_in_the_wrong_unit_is_caught_whatever_its_sign() {
        let mut c = Coefficients::seed_example();
        // K1 entered in µT/code instead of nT/code.
        c.set_k1(Axis::Z, -0.002_149_644_6);
        c.set_k1(Axis::X, 2.9);
        let found = c.check_plausible();
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].key, CoefficientKey::K1z);
        assert_eq!(found[0].value, -0.002_149_644_6);
        assert_eq!(
            found[0].range,
            PlausibleRange {
                min_abs: 1.5,
                max_abs: 3.0
            }
        );
    }

    #[test]
    fn non_finite_values_are_implausible() {
        let mut c = Coefficients::seed_example();
        c.kvbat = f64::NAN;
        c.k2y = f64::NEG_INFINITY;
        let keys: Vec<CoefficientKey> = c.check_plausible().into_iter().map(|i| i.key).collect();
        assert_eq!(keys, [CoefficientKey::K2y, CoefficientKey::Kvbat]);
    }

    #[test]
    fn bounds_are_inclusive() {
        let range = CoefficientKey::Kvbat.plausible_range();
        assert!(range.contains(0.5) && range.contains(3.0) && range.contains(-3.0));
        assert!(!range.contains(3.000_001) && !range.contains(0.499_999));
    }
}
