//! What changes between two coefficient sets: the check before writing to an instrument
//! (e.g. refuse a K1 change above 1 %).

use serde::{Deserialize, Serialize};

use super::{CoefficientKey, Coefficients};

/// One coefficient that differs between two sets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoefficientChange {
    pub key: CoefficientKey,
    pub old: f64,
    pub new: f64,
    /// `(new − old) / |old|`; `None` when `old` is zero (or not finite), where a relative
    /// change has no meaning.
    pub relative_change: Option<f64>,
}

impl CoefficientChange {
    /// Whether the change is larger than `limit` as a fraction (0.01 = 1 %) in either
    /// direction. A change from zero, or to/from a non-finite value, always exceeds it.
    pub fn exceeds(&self, limit: f64) -> bool {
        match self.relative_change {
            Some(relative) if relative.is_finite() => relative.abs() > limit,
            _ => true,
        }
    }
}

impl Coefficients {
    /// Every coefficient whose value differs from `self` in `other`, in block order, with its
    /// relative change. Equal values (including `0.0` against `-0.0`) are left out; NaN is
    /// always reported.
    pub fn diff(&self, other: &Coefficients) -> Vec<CoefficientChange> {
        CoefficientKey::ALL
            .into_iter()
            .filter_map(|key| {
                let (old, new) = (self.get(key), other.get(key));
                if old == new {
                    return None;
                }
                let relative_change =
                    (old != 0.0 && old.is_finite()).then(|| (new - old) / old.abs());
                Some(CoefficientChange {
                    key,
                    old,
                    new,
                    relative_change,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Axis;

    #[test]
    fn identical_sets_have_no_changes() {
        let seed = Coefficients::seed_example();
        assert!(seed.diff(&seed).is_empty());
        let mut signed_zero = seed;
        signed_zero.ax1 = -0.0;
        assert!(seed.diff(&signed_zero).is_empty());
    }

    #[test]
    fn reports_each_changed_key_with_its_relative_change() {
        let old = Coefficients::seed_example();
        let mut new = old;
        new.set_k1(Axis::X, old.k1x * 1.02);
        new.set_k1(Axis::Z, old.k1z * 1.005);
        new.kvbat = 1.0;
        let changes = old.diff(&new);
        let keys: Vec<CoefficientKey> = changes.iter().map(|c| c.key).collect();
        assert_eq!(
            keys,
            [
                CoefficientKey::K1x,
                CoefficientKey::K1z,
                CoefficientKey::Kvbat
            ]
        );
        let k1x = changes[0];
        assert_eq!((k1x.old, k1x.new), (old.k1x, new.k1x));
        assert!((k1x.relative_change.expect("nonzero old") - 0.02).abs() < 1e-12);
        assert!(k1x.exceeds(0.01));
        // K1z is negative: ×1.005 makes it more negative, a change of −0.5 % relative to |old|.
        let k1z = changes[1];
        assert!((k1z.relative_change.expect("nonzero old") + 0.005).abs() < 1e-12);
        assert!(!k1z.exceeds(0.01));
        let kvbat = changes[2];
        let expected = (1.0 - old.kvbat) / old.kvbat;
        assert_eq!(kvbat.relative_change, Some(expected));
    }

    #[test]
    fn change_from_zero_has_no_relative_value_and_always_exceeds() {
        let old = Coefficients::seed_example();
        let mut new = old;
        new.kxy = 1e-4;
        let changes = old.diff(&new);
        assert_eq!(changes.len(), 1);
        assert_eq!(changes[0].key, CoefficientKey::Kxy);
        assert_eq!(changes[0].relative_change, None);
        assert!(changes[0].exceeds(0.5));
    }

    #[test]
    fn nan_is_always_a_change() {
        let mut old = Coefficients::seed_example();
        old.k2x = f64::NAN;
        let changes = old.diff(&old);
        assert_eq!(changes.len(), 1);
        assert!(changes[0].exceeds(1.0));
    }
}
