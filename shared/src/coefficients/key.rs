//! The names of the 20 instrument coefficients, in the vendor `.def` file and in the protocol.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::Axis;

/// One of the 20 coefficients stored in the LEMI-025 (command 0x35/0x36, "coefficients 2").
///
/// The variants are named after the vendor `.def` file and listed in the order of the
/// protocol's 20-float block, which is also the order of [`CoefficientKey::ALL`].
///
/// At positions 4–9 the protocol sheet uses other names (Beta, Gamma, Xi, Exy, Eyz, Exz) than
/// the `.def` file (Ax2, Ay2, Az2, Kxy, Kyz, Kxz). No source says whether they are the same
/// quantities: the mapping here is one to one by position, **to be confirmed on an
/// instrument**. Both names stay visible through [`def_name`](Self::def_name) and
/// [`protocol_name`](Self::protocol_name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum CoefficientKey {
    Ax1,
    Ay1,
    Az1,
    Ax2,
    Ay2,
    Az2,
    Kxy,
    Kyz,
    Kxz,
    K1x,
    K1y,
    K1z,
    K2x,
    K2y,
    K2z,
    Ktf,
    Kte,
    Ktf0,
    Kte0,
    Kvbat,
}

impl CoefficientKey {
    /// All 20 keys in the order of the protocol's float block (and of a canonical `.def`).
    pub const ALL: [CoefficientKey; 20] = [
        CoefficientKey::Ax1,
        CoefficientKey::Ay1,
        CoefficientKey::Az1,
        CoefficientKey::Ax2,
        CoefficientKey::Ay2,
        CoefficientKey::Az2,
        CoefficientKey::Kxy,
        CoefficientKey::Kyz,
        CoefficientKey::Kxz,
        CoefficientKey::K1x,
        CoefficientKey::K1y,
        CoefficientKey::K1z,
        CoefficientKey::K2x,
        CoefficientKey::K2y,
        CoefficientKey::K2z,
        CoefficientKey::Ktf,
        CoefficientKey::Kte,
        CoefficientKey::Ktf0,
        CoefficientKey::Kte0,
        CoefficientKey::Kvbat,
    ];

    /// Position of this coefficient in the protocol's 20-float block (0-based).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The name written in the vendor `.def` file, e.g. `K1x`, `KTF0`, `KVBAT`.
    pub const fn def_name(self) -> &'static str {
        match self {
            CoefficientKey::Ax1 => "Ax1",
            CoefficientKey::Ay1 => "Ay1",
            CoefficientKey::Az1 => "Az1",
            CoefficientKey::Ax2 => "Ax2",
            CoefficientKey::Ay2 => "Ay2",
            CoefficientKey::Az2 => "Az2",
            CoefficientKey::Kxy => "Kxy",
            CoefficientKey::Kyz => "Kyz",
            CoefficientKey::Kxz => "Kxz",
            CoefficientKey::K1x => "K1x",
            CoefficientKey::K1y => "K1y",
            CoefficientKey::K1z => "K1z",
            CoefficientKey::K2x => "K2x",
            CoefficientKey::K2y => "K2y",
            CoefficientKey::K2z => "K2z",
            CoefficientKey::Ktf => "KTF",
            CoefficientKey::Kte => "KTE",
            CoefficientKey::Ktf0 => "KTF0",
            CoefficientKey::Kte0 => "KTE0",
            CoefficientKey::Kvbat => "KVBAT",
        }
    }

    /// The name in the protocol sheet's list of the 20-float block. It differs from
    /// [`def_name`](Self::def_name) only at positions 4–9 (Beta, Gamma, Xi, Exy, Eyz, Exz);
    /// that those are the `.def` file's Ax2..Az2 and Kxy..Kxz is an assumption by position,
    /// to be confirmed on an instrument.
    pub const fn protocol_name(self) -> &'static str {
        match self {
            CoefficientKey::Ax2 => "Beta",
            CoefficientKey::Ay2 => "Gamma",
            CoefficientKey::Az2 => "Xi",
            CoefficientKey::Kxy => "Exy",
            CoefficientKey::Kyz => "Eyz",
            CoefficientKey::Kxz => "Exz",
            other => other.def_name(),
        }
    }

    /// Whether the protocol name differs from the `.def` name, i.e. whether the meaning at
    /// this position still has to be confirmed on an instrument.
    pub const fn name_mapping_unconfirmed(self) -> bool {
        matches!(
            self,
            CoefficientKey::Ax2
                | CoefficientKey::Ay2
                | CoefficientKey::Az2
                | CoefficientKey::Kxy
                | CoefficientKey::Kyz
                | CoefficientKey::Kxz
        )
    }

    /// What the coefficient is, after the vendor's user manual.
    pub const fn description(self) -> &'static str {
        match self {
            CoefficientKey::Ax1 | CoefficientKey::Ay1 | CoefficientKey::Az1 => "DAC offset",
            CoefficientKey::Ax2 | CoefficientKey::Ay2 | CoefficientKey::Az2 => "ADC offset",
            CoefficientKey::Kxy | CoefficientKey::Kyz | CoefficientKey::Kxz => {
                "non-orthogonality correction, rad"
            }
            CoefficientKey::K1x | CoefficientKey::K1y | CoefficientKey::K1z => {
                "DAC slope (compensation field per DAC code), nT/code"
            }
            CoefficientKey::K2x | CoefficientKey::K2y | CoefficientKey::K2z => "ADC slope, nT/code",
            CoefficientKey::Ktf => "sensor thermometer slope, °C/code",
            CoefficientKey::Kte => "electronics thermometer slope, °C/code",
            CoefficientKey::Ktf0 => "sensor thermometer offset, °C",
            CoefficientKey::Kte0 => "electronics thermometer offset, °C",
            CoefficientKey::Kvbat => "supply voltmeter scale",
        }
    }

    /// The K1 (DAC slope) key of an axis.
    pub const fn k1(axis: Axis) -> CoefficientKey {
        match axis {
            Axis::X => CoefficientKey::K1x,
            Axis::Y => CoefficientKey::K1y,
            Axis::Z => CoefficientKey::K1z,
        }
    }

    /// The K2 (ADC slope) key of an axis.
    pub const fn k2(axis: Axis) -> CoefficientKey {
        match axis {
            Axis::X => CoefficientKey::K2x,
            Axis::Y => CoefficientKey::K2y,
            Axis::Z => CoefficientKey::K2z,
        }
    }

    /// The key whose `.def` name is exactly `name` (case-sensitive), as a `.def` file spells it.
    pub fn from_def_name(name: &str) -> Option<CoefficientKey> {
        Self::ALL.into_iter().find(|key| key.def_name() == name)
    }
}

impl fmt::Display for CoefficientKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.def_name())
    }
}

/// A name that is neither a `.def` name nor a protocol name of a coefficient.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown coefficient {0:?}: expected one of Ax1 Ay1 Az1 Ax2 Ay2 Az2 Kxy Kyz Kxz K1x K1y K1z K2x K2y K2z KTF KTE KTF0 KTE0 KVBAT (or a protocol name Beta Gamma Xi Exy Eyz Exz)"
)]
pub struct UnknownCoefficient(pub String);

impl FromStr for CoefficientKey {
    type Err = UnknownCoefficient;

    /// Accepts the `.def` name or the protocol name, in any letter case (`k1x`, `KVBAT`,
    /// `beta`). No two names collide when case is ignored.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim();
        Self::ALL
            .into_iter()
            .find(|key| {
                key.def_name().eq_ignore_ascii_case(name)
                    || key.protocol_name().eq_ignore_ascii_case(name)
            })
            .ok_or_else(|| UnknownCoefficient(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_order_matches_the_protocol_sheet() {
        let protocol: Vec<&str> = CoefficientKey::ALL
            .iter()
            .map(|k| k.protocol_name())
            .collect();
        assert_eq!(
            protocol.join(" "),
            "Ax1 Ay1 Az1 Beta Gamma Xi Exy Eyz Exz K1x K1y K1z K2x K2y K2z KTF KTE KTF0 KTE0 KVBAT"
        );
        let def: Vec<&str> = CoefficientKey::ALL.iter().map(|k| k.def_name()).collect();
        assert_eq!(
            def.join(" "),
            "Ax1 Ay1 Az1 Ax2 Ay2 Az2 Kxy Kyz Kxz K1x K1y K1z K2x K2y K2z KTF KTE KTF0 KTE0 KVBAT"
        );
    }

    #[test]
    fn index_is_the_position_in_all() {
        for (i, key) in CoefficientKey::ALL.into_iter().enumerate() {
            assert_eq!(key.index(), i);
        }
    }

    #[test]
    fn only_positions_4_to_9_have_an_unconfirmed_name() {
        for key in CoefficientKey::ALL {
            let differs = key.def_name() != key.protocol_name();
            assert_eq!(differs, key.name_mapping_unconfirmed(), "{key}");
            assert_eq!(differs, (3..9).contains(&key.index()), "{key}");
        }
    }

    #[test]
    fn parses_def_and_protocol_names_in_any_case() {
        for key in CoefficientKey::ALL {
            assert_eq!(key.def_name().parse::<CoefficientKey>(), Ok(key));
            assert_eq!(key.protocol_name().parse::<CoefficientKey>(), Ok(key));
            assert_eq!(
                key.def_name().to_lowercase().parse::<CoefficientKey>(),
                Ok(key)
            );
            assert_eq!(
                key.protocol_name().to_uppercase().parse::<CoefficientKey>(),
                Ok(key)
            );
        }
        assert_eq!("beta".parse::<CoefficientKey>(), Ok(CoefficientKey::Ax2));
        let err = "K3x"
            .parse::<CoefficientKey>()
            .expect_err("not a coefficient");
        assert!(err.to_string().contains("\"K3x\""), "{err}");
    }

    #[test]
    fn def_name_lookup_is_exact() {
        assert_eq!(
            CoefficientKey::from_def_name("KTF0"),
            Some(CoefficientKey::Ktf0)
        );
        assert_eq!(CoefficientKey::from_def_name("ktf0"), None);
        assert_eq!(CoefficientKey::from_def_name("Beta"), None);
    }

    #[test]
    fn per_axis_keys() {
        assert_eq!(CoefficientKey::k1(Axis::Y), CoefficientKey::K1y);
        assert_eq!(CoefficientKey::k2(Axis::Z), CoefficientKey::K2z);
        assert_eq!(
            CoefficientKey::k1(Axis::X).index() + 3,
            CoefficientKey::k2(Axis::X).index()
        );
    }
}
