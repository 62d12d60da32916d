//! The `.def` fields a scalar calibration would change, and why only as a proposal.
//!
//! The nine parameters map onto nine of the instrument's twenty coefficients, but only the
//! scale factors' mapping is certain: a scale factor is the error of the stored K1
//! (`s = K1stored/K1true`, docs/vector-calibration.md), so K1 would become `K1/s`. For the
//! offsets and the non-orthogonality the user manual names `Ax1‥Az1` (DAC offsets) and
//! `Kxy, Kyz, Kxz` (non-orthogonality corrections, rad), but neither it nor the protocol sheet
//! says how the firmware or the PC software applies them (the protocol even gives positions
//! 4–9 other names), so the values here rest on stated assumptions and are **not written**
//! until their meaning is confirmed on a real LEMI-025 ([`NOT_WRITTEN`]).

use serde::{Deserialize, Serialize};

use super::model::ARCMIN_PER_RAD;
use super::result::VectorFit;
use crate::Axis;
use crate::coefficients::{CoefficientKey, Coefficients};

/// Why a scalar calibration is shown and exported but never written to the instrument.
pub const NOT_WRITTEN: &str = "Not written to the instrument: not written until the meaning of \
     the .def's offset and non-orthogonality fields is confirmed on a real LEMI-025 (the \
     protocol document marks them \"to be confirmed\").";

/// One `.def` field and the value the fit would give it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DefField {
    /// The field, as the `.def` names it (`Ax1`, `Kxy`, `K1x`, …).
    pub key: CoefficientKey,
    /// Its value in the instrument now, when the session knows it.
    pub current: Option<f64>,
    /// What the fit adds to it, in the field's unit.
    pub change: f64,
    /// `current + change`, when `current` is known.
    pub proposed: Option<f64>,
    /// Standard uncertainty of the change (the fit's, same unit).
    pub std_uncertainty: f64,
    /// The field's unit as assumed (`nT/code`, `nT`, `rad`).
    pub unit: String,
    /// Whether the field's meaning is known (K1: yes; offsets and non-orthogonality: not yet).
    pub meaning_confirmed: bool,
    /// How the value follows from the fit, and what is assumed, in English.
    pub basis: String,
}

/// The offset fields the fit's offsets would go to (DAC offsets, the names both the `.def`
/// and the protocol give positions 1–3).
const OFFSET_KEYS: [CoefficientKey; 3] = [
    CoefficientKey::Ax1,
    CoefficientKey::Ay1,
    CoefficientKey::Az1,
];

/// The `.def` fields the fit would change, in `.def` order: `Ax1, Ay1, Az1` (offsets, nT
/// assumed), `Kxy, Kyz, Kxz` (angles, rad assumed) and `K1x, K1y, K1z` (`K1/s`). `k1` is the
/// K1 in force while the positions were measured (what `s` is relative to); `coefficients`
/// the instrument's set, for the current values of the others.
pub fn def_fields(
    fit: &VectorFit,
    k1: [f64; 3],
    coefficients: Option<&Coefficients>,
) -> Vec<DefField> {
    let errors = fit.std_errors();
    let current = |key: CoefficientKey| coefficients.map(|c| c.get(key));
    let mut fields = Vec::with_capacity(9);
    for axis in Axis::ALL {
        let a = axis.index();
        let key = OFFSET_KEYS[a];
        fields.push(additive(
            key,
            current(key),
            fit.offset_nt[a],
            errors[3 + a],
            "nT",
            format!(
                "the fit's {axis} offset (what {axis} reads in zero field, nT); assumed: {} is \
                 a DAC offset in nT applied along {axis}, so the offset adds to it — to be \
                 confirmed on a real LEMI-025",
                key.def_name()
            ),
        ));
    }
    // [xy, xz, yz] of the fit, in the .def's order Kxy, Kyz, Kxz.
    for (key, index, words) in [
        (CoefficientKey::Kxy, 0, "xy (Y leaning towards +X)"),
        (CoefficientKey::Kyz, 2, "yz (Z leaning towards +Y)"),
        (CoefficientKey::Kxz, 1, "xz (Z leaning towards +X)"),
    ] {
        fields.push(additive(
            key,
            current(key),
            fit.non_orthogonality_arcmin[index] / ARCMIN_PER_RAD,
            errors[6 + index] / ARCMIN_PER_RAD,
            "rad",
            format!(
                "the fit's angle {words}, in radians; assumed: {} is that angle with the same \
                 sign (X the reference axis, Y in the XY plane), applied by the instrument or \
                 its software so the angle found adds to it — to be confirmed on a real \
                 LEMI-025",
                key.def_name()
            ),
        ));
    }
    for axis in Axis::ALL {
        let a = axis.index();
        let s = fit.scale[a];
        let proposed = k1[a] / s;
        // d(K1/s)/ds = −K1/s²: the relative uncertainty of s.
        let u = (proposed * fit.scale_std_error[a] / s).abs();
        fields.push(DefField {
            key: CoefficientKey::k1(axis),
            current: Some(k1[a]),
            change: proposed - k1[a],
            proposed: Some(proposed),
            std_uncertainty: u,
            unit: "nT/code".into(),
            meaning_confirmed: true,
            basis: format!(
                "K1{} / s_{}: the scale factor is the error of the K1 in force (s = \
                 K1stored/K1true); it carries the site difference's common uncertainty, so \
                 part 1's K1 stays the one written",
                axis.name().to_lowercase(),
                axis.name().to_lowercase()
            ),
        });
    }
    fields
}

fn additive(
    key: CoefficientKey,
    current: Option<f64>,
    change: f64,
    std_uncertainty: f64,
    unit: &str,
    basis: String,
) -> DefField {
    DefField {
        key,
        current,
        change,
        proposed: current.map(|c| c + change),
        std_uncertainty,
        unit: unit.into(),
        meaning_confirmed: false,
        basis,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vector::{VectorModel, VectorPair, fit, level_positions};
    use nalgebra::Vector3;

    #[test]
    fn the_nine_fields_take_the_fits_values_in_their_units() {
        let truth = VectorModel {
            scale: [1.0 + 2e-6, 1.0 - 1e-6, 1.0 + 0.5e-6],
            offset_nt: [2.0, -1.5, 1.0],
            non_orthogonality_arcmin: [1.2, -0.8, 0.5],
        };
        let f = 46_500.0;
        let pairs: Vec<VectorPair> = level_positions(4)
            .iter()
            .map(|p| {
                let d = Vector3::from(p.field_direction(57.0));
                VectorPair::new(truth.distort([d.x * f, d.y * f, d.z * f]), f)
            })
            .collect();
        let fitted = fit(&pairs).expect("a fit");
        let k1 = [2.1, 2.2, -2.15];
        let mut coefficients = Coefficients::seed_example();
        coefficients.kxy = 1e-4;
        let fields = def_fields(&fitted, k1, Some(&coefficients));
        let names: Vec<&str> = fields.iter().map(|f| f.key.def_name()).collect();
        assert_eq!(
            names,
            [
                "Ax1", "Ay1", "Az1", "Kxy", "Kyz", "Kxz", "K1x", "K1y", "K1z"
            ]
        );
        assert!((fields[0].change - 2.0).abs() < 1e-6, "{:?}", fields[0]);
        assert_eq!(fields[0].proposed, Some(fields[0].change));
        let kxy = &fields[3];
        assert!((kxy.change - 1.2 / ARCMIN_PER_RAD).abs() < 1e-9);
        assert!((kxy.proposed.expect("known") - (1e-4 + kxy.change)).abs() < 1e-15);
        assert!(
            (fields[4].change - 0.5 / ARCMIN_PER_RAD).abs() < 1e-9,
            "Kyz is yz"
        );
        assert!(
            (fields[5].change + 0.8 / ARCMIN_PER_RAD).abs() < 1e-9,
            "Kxz is xz"
        );
        let k1z = &fields[8];
        assert!((k1z.proposed.expect("K1") - k1[2] / (1.0 + 0.5e-6)).abs() < 1e-12);
        assert!(k1z.meaning_confirmed && !kxy.meaning_confirmed);
        assert!(fields.iter().all(|f| f.std_uncertainty.is_finite()));
        // Without the instrument's set only K1 has a current value.
        let unknown = def_fields(&fitted, k1, None);
        assert!(unknown[..6].iter().all(|f| f.proposed.is_none()));
    }
}
