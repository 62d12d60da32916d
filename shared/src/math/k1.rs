//! K1, the slope of an axis' compensation DAC in nT per code, from the parallel/antiparallel
//! measurement of part 1 of the procedure.
//!
//! # Model
//! The instrument shows, per axis, the residual `R = B + K1·DAC` (nT), `B` being the ambient
//! field along the axis. With the axis parallel to the total field, `B = +B1`; rotated 180°
//! (antiparallel), `B = −B2`, where `B1`, `B2` are the field magnitudes along the axis in the
//! two positions. So
//!
//! ```text
//! R1 =  B1 + K1·DAC1
//! R2 = −B2 + K1·DAC2
//! R1 − R2 = B1 + B2 + K1·(DAC1 − DAC2)
//! K1 = −(B1 + B2 − R1 + R2) / (DAC1 − DAC2)
//! ```
//!
//! The report takes `B1 = Ft1`, `B2 = Ft2` (the reference magnetometer's total field) and
//! `R1 = R2 = 0` (nulled within ±1 nT): [`k1_report`]. The refinements, each applied only when
//! its input is given and listed in [`K1Result::corrections`], are:
//! - **null residual**: the measured `R1`, `R2` instead of 0;
//! - **site difference** `ΔF = F(reference pillar) − F(sensor)`: the field at the sensor is
//!   `Ft − ΔF` in both positions, so the numerator changes by `2·ΔF`;
//! - **misalignment**: with transverse readings `(a, b)` in a position (the two other axes have
//!   DAC 0, so they read the transverse field), the field along the axis is
//!   `√(F² − a² − b²)` rather than `F`.
//!
//! # Uncertainty
//! [`K1Uncertainty`] propagates, to first order, standard uncertainties of the inputs into
//! K1, per source, then combines them as a root sum of squares (sources independent):
//! - reference F: the standard error `s/√n` of each position's reference window mean;
//! - null residual: with measured residuals, the standard error of each reading window mean
//!   combined with the display resolution (`res/√12`); without them, the residual is only known
//!   to lie within ±`null_max` (rectangular: `null_max/√3` per position);
//! - site difference: `u(ΔF)`, fully correlated between the positions (it enters as `2·ΔF`);
//! - misalignment: with transverse readings, the display resolution of those readings; without
//!   them, the projection loss `(a² + b²)/(2F)` is only known to lie in `[0, t_max²/F]`
//!   (rectangular, per position) — that bias (≈ 1 ppm for ±100 nT) is not corrected, only
//!   accounted for.
//!
//! DAC quantisation is not a separate source: the code is an exact integer the instrument
//! applies, and the half-code it cannot resolve is exactly the null residual (measured, or
//! bounded by ±`null_max`). Counting it again would count it twice.

use serde::{Deserialize, Serialize};

use super::window::MeanSpread;
use super::{MathError, finite, non_negative};
use crate::lean_de::tagged_enum;
use crate::settings::Tolerances;

/// The seed report's formula `K1 = −(Ft1 + Ft2) / (DAC1 − DAC2)`.
///
/// `f1_nt`, `f2_nt`: mean total field from the reference magnetometer over the minutes of the
/// parallel and antiparallel measurement; `dac1`, `dac2`: the DAC codes that nulled the axis in
/// those two positions.
pub fn k1_report(f1_nt: f64, f2_nt: f64, dac1: i32, dac2: i32) -> Result<f64, MathError> {
    let f1 = finite("Ft1", f1_nt)?;
    let f2 = finite("Ft2", f2_nt)?;
    if dac1 == dac2 {
        return Err(MathError::EqualDacCodes(dac1));
    }
    Ok(-(f1 + f2) / (f64::from(dac1) - f64::from(dac2)))
}

/// What the uncertainty budget needs besides the measurement itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K1UncertaintyInputs {
    /// Spread of the reference F window in the parallel and antiparallel position.
    pub reference_f: Option<[MeanSpread; 2]>,
    /// Spread of the axis reading window in the two positions (used with measured residuals).
    pub reading: Option<[MeanSpread; 2]>,
    /// Standard uncertainty of the site difference ΔF (nT), whether or not ΔF is given (an
    /// unmeasured site difference is 0 ± this).
    pub site_difference_u_nt: Option<f64>,
    /// Null tolerance (nT): an unmeasured residual lies within ±this.
    pub null_max_nt: f64,
    /// Transverse tolerance (nT): unmeasured transverse readings lie within ±this.
    pub transverse_max_nt: f64,
    /// Display resolution of the readings (nT).
    pub reading_resolution_nt: f64,
}

impl K1UncertaintyInputs {
    /// No measured spreads; the tolerances from `tolerances`.
    pub fn from_tolerances(tolerances: &Tolerances) -> Self {
        K1UncertaintyInputs {
            reference_f: None,
            reading: None,
            site_difference_u_nt: None,
            null_max_nt: tolerances.null_max_nt,
            transverse_max_nt: tolerances.transverse_max_nt,
            reading_resolution_nt: tolerances.reading_resolution_nt,
        }
    }
}

impl Default for K1UncertaintyInputs {
    fn default() -> Self {
        K1UncertaintyInputs::from_tolerances(&Tolerances::default())
    }
}

/// Everything measured in part 1 for one axis. Index 0 is the parallel position, 1 the
/// antiparallel one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K1Measurement {
    /// Reference total field Ft1, Ft2 (nT).
    pub f_nt: [f64; 2],
    /// Nulling DAC codes DAC1, DAC2.
    pub dac: [i32; 2],
    /// Axis readings R1, R2 at those codes (nT), if measured.
    pub residual_nt: Option<[f64; 2]>,
    /// Site difference ΔF = F(reference pillar) − F(sensor) (nT), if known.
    pub site_difference_nt: Option<f64>,
    /// Transverse readings in each position, `[position][transverse axis]` (nT), if measured.
    pub transverse_nt: Option<[[f64; 2]; 2]>,
    /// Inputs of the uncertainty budget.
    pub uncertainty: K1UncertaintyInputs,
}

impl K1Measurement {
    /// The report's measurement: fields and codes only, default tolerances.
    pub fn plain(f1_nt: f64, f2_nt: f64, dac1: i32, dac2: i32) -> Self {
        K1Measurement {
            f_nt: [f1_nt, f2_nt],
            dac: [dac1, dac2],
            residual_nt: None,
            site_difference_nt: None,
            transverse_nt: None,
            uncertainty: K1UncertaintyInputs::default(),
        }
    }
}

tagged_enum! {
    /// A refinement applied to the report's formula.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "kind", rename_all = "snake_case")]
    pub enum K1Correction {
        /// The measured residuals R1, R2 (nT) replace the assumed 0.
        NullResidual { r1_nt: f64, r2_nt: f64 },
        /// The field at the sensor is `Ft − ΔF` (nT).
        SiteDifference { delta_f_nt: f64 },
        /// The field along the axis is short of F by these projection losses (nT, ≥ 0) in the
        /// parallel and antiparallel position.
        Misalignment { loss1_nt: f64, loss2_nt: f64 },
    }
}

/// One source of the uncertainty of K1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UncertaintyComponent {
    /// Standard uncertainty contributed to K1 (nT/code).
    pub nt_per_code: f64,
    /// The same relative to |K1| (ppm).
    pub ppm: f64,
    /// How it was evaluated.
    pub basis: String,
}

/// The uncertainty budget of K1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K1Uncertainty {
    /// Noise of the reference F over its windows (absent when no spread was given).
    pub reference_f: Option<UncertaintyComponent>,
    /// The null residual.
    pub null_residual: UncertaintyComponent,
    /// The site difference (absent when no u(ΔF) was given).
    pub site_difference: Option<UncertaintyComponent>,
    /// The projection loss of misalignment.
    pub misalignment: UncertaintyComponent,
    /// Root sum of squares of the components (nT/code).
    pub combined_nt_per_code: f64,
    /// The same relative to |K1| (ppm).
    pub combined_ppm: f64,
}

/// K1 of one axis: the report's value beside the refined one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K1Result {
    /// The report's formula `−(Ft1 + Ft2)/(DAC1 − DAC2)` (nT/code).
    pub k1_report: f64,
    /// The formula with every correction whose input was given (nT/code). Equal to
    /// `k1_report` when `corrections` is empty.
    pub k1: f64,
    /// `(k1 − k1_report)/|k1_report|` in ppm.
    pub refined_minus_report_ppm: f64,
    /// The field along the axis used in each position, `B1`, `B2` (nT).
    pub field_along_axis_nt: [f64; 2],
    /// The refinements applied, in the order they enter the formula.
    pub corrections: Vec<K1Correction>,
    /// Standard uncertainty of `k1`.
    pub uncertainty: K1Uncertainty,
}

const POSITION_NAMES: [&str; 2] = ["parallel", "antiparallel"];

/// K1 from a part-1 measurement, with every refinement whose input is given and its
/// uncertainty budget. The report's value is computed beside it.
pub fn k1_refined(m: &K1Measurement) -> Result<K1Result, MathError> {
    let k1_report = k1_report(m.f_nt[0], m.f_nt[1], m.dac[0], m.dac[1])?;
    let d = f64::from(m.dac[0]) - f64::from(m.dac[1]);
    let mut corrections = Vec::new();

    let residual = match m.residual_nt {
        Some([r1, r2]) => {
            let r1 = finite("R1", r1)?;
            let r2 = finite("R2", r2)?;
            corrections.push(K1Correction::NullResidual {
                r1_nt: r1,
                r2_nt: r2,
            });
            [r1, r2]
        }
        None => [0.0, 0.0],
    };

    let delta_f = match m.site_difference_nt {
        Some(df) => {
            let df = finite("ΔF", df)?;
            corrections.push(K1Correction::SiteDifference { delta_f_nt: df });
            df
        }
        None => 0.0,
    };
    // Field magnitude at the sensor in each position: a magnitude, so it must be positive.
    let at_sensor = [m.f_nt[0] - delta_f, m.f_nt[1] - delta_f];
    for (p, f) in at_sensor.iter().enumerate() {
        if *f <= 0.0 {
            return Err(MathError::NotPositive {
                name: [
                    "field at the sensor, parallel",
                    "field at the sensor, antiparallel",
                ][p],
                value: *f,
            });
        }
    }

    let mut along = at_sensor;
    if let Some(transverse) = m.transverse_nt {
        for (p, t) in transverse.iter().enumerate() {
            let a = finite("transverse reading", t[0])?;
            let b = finite("transverse reading", t[1])?;
            let t2 = a * a + b * b;
            if at_sensor[p] <= t2.sqrt() {
                return Err(MathError::TransverseExceedsField {
                    position: POSITION_NAMES[p],
                    field_nt: at_sensor[p],
                    transverse_nt: t2.sqrt(),
                });
            }
            along[p] = (at_sensor[p] * at_sensor[p] - t2).sqrt();
        }
        corrections.push(K1Correction::Misalignment {
            loss1_nt: at_sensor[0] - along[0],
            loss2_nt: at_sensor[1] - along[1],
        });
    }

    let numerator = along[0] + along[1] - residual[0] + residual[1];
    let k1 = -numerator / d;
    let uncertainty = budget(m, k1, d, at_sensor, along)?;
    Ok(K1Result {
        k1_report,
        k1,
        refined_minus_report_ppm: (k1 - k1_report) / k1_report.abs() * 1e6,
        field_along_axis_nt: along,
        corrections,
        uncertainty,
    })
}

/// First-order propagation of the input uncertainties into K1 = −N/D.
fn budget(
    m: &K1Measurement,
    k1: f64,
    d: f64,
    at_sensor: [f64; 2],
    along: [f64; 2],
) -> Result<K1Uncertainty, MathError> {
    let u = &m.uncertainty;
    let null_max = non_negative("null tolerance", u.null_max_nt)?;
    let t_max = non_negative("transverse tolerance", u.transverse_max_nt)?;
    let resolution = non_negative("reading resolution", u.reading_resolution_nt)?;
    let resolution_u = resolution / 12f64.sqrt();
    let scale = 1.0 / d.abs();
    let ppm = |nt_per_code: f64| nt_per_code / k1.abs() * 1e6;
    let component = |nt_per_code: f64, basis: String| UncertaintyComponent {
        nt_per_code,
        ppm: ppm(nt_per_code),
        basis,
    };
    // dB_p/dF_p: the misalignment square root scales a change of F by F/B (1 without it).
    let gain = [at_sensor[0] / along[0], at_sensor[1] / along[1]];

    let reference_f = match u.reference_f {
        Some(spreads) => {
            let mut sum = 0.0;
            for (p, s) in spreads.iter().enumerate() {
                non_negative("reference F standard deviation", s.std_dev_nt)?;
                let se = s.standard_error_nt();
                if !se.is_finite() {
                    return Err(MathError::NoSamples {
                        name: "reference F window",
                    });
                }
                sum += (gain[p] * se).powi(2);
            }
            Some(component(
                sum.sqrt() * scale,
                format!(
                    "standard error of the reference F window means (n = {}, {})",
                    spreads[0].count, spreads[1].count
                ),
            ))
        }
        None => None,
    };

    let null_residual = if m.residual_nt.is_some() {
        let mut sum = 0.0;
        for p in 0..2 {
            let se = match u.reading {
                Some(spreads) => {
                    non_negative("reading standard deviation", spreads[p].std_dev_nt)?;
                    spreads[p].standard_error_nt()
                }
                None => 0.0,
            };
            if !se.is_finite() {
                return Err(MathError::NoSamples {
                    name: "reading window",
                });
            }
            sum += se * se + resolution_u * resolution_u;
        }
        let basis = if u.reading.is_some() {
            "measured residuals: standard error of the reading windows and display resolution"
        } else {
            "measured residuals: display resolution only (no reading window spread given)"
        };
        component(sum.sqrt() * scale, basis.to_string())
    } else {
        let per_position = null_max / 3f64.sqrt();
        component(
            2f64.sqrt() * per_position * scale,
            format!("unmeasured residuals, rectangular within ±{null_max} nT in each position"),
        )
    };

    let site_difference = match u.site_difference_u_nt {
        Some(u_df) => {
            let u_df = non_negative("u(ΔF)", u_df)?;
            // ΔF lowers both positions' field together: its effect doubles, it does not average.
            Some(component(
                (gain[0] + gain[1]) * u_df * scale,
                format!("u(ΔF) = {u_df} nT, the same in both positions"),
            ))
        }
        None => None,
    };

    let misalignment = match m.transverse_nt {
        Some(t) => {
            let mut sum = 0.0;
            for p in 0..2 {
                for reading in t[p] {
                    sum += (reading / along[p] * resolution_u).powi(2);
                }
            }
            component(
                sum.sqrt() * scale,
                "corrected from the transverse readings; their display resolution".to_string(),
            )
        }
        None => {
            // Loss in [0, 2·t_max²/(2F)] per position, rectangular: width/√12.
            let mut sum = 0.0;
            for f in at_sensor {
                sum += (t_max * t_max / f / 12f64.sqrt()).powi(2);
            }
            component(
                sum.sqrt() * scale,
                format!(
                    "not corrected: transverse readings within ±{t_max} nT, projection loss \
                     rectangular in [0, t_max²/F]"
                ),
            )
        }
    };

    let mut sum = null_residual.nt_per_code.powi(2) + misalignment.nt_per_code.powi(2);
    for c in [&reference_f, &site_difference].into_iter().flatten() {
        sum += c.nt_per_code.powi(2);
    }
    let combined = sum.sqrt();
    Ok(K1Uncertainty {
        reference_f,
        null_residual,
        site_difference,
        misalignment,
        combined_nt_per_code: combined,
        combined_ppm: ppm(combined),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Truth: K1 = 2.11668395996094 nT/code (the seed's K1x), F = 47 000 nT.
    /// Parallel: B = +F, nulled when F + K1·DAC1 = 0; antiparallel: −F + K1·DAC2 = 0.
    #[test]
    fn recovers_a_known_positive_k1() {
        let k1: f64 = 2.116_683_959_960_94;
        let f: f64 = 47_000.0;
        let dac1 = (-f / k1).round() as i32;
        let dac2 = (f / k1).round() as i32;
        let got = k1_report(f, f, dac1, dac2).expect("distinct codes");
        // Rounding the codes to integers costs at most 1 code in 44 000: < 25 ppm.
        assert!((got - k1).abs() / k1 < 25e-6, "got {got}");
    }

    #[test]
    fn recovers_a_known_negative_k1z() {
        let k1: f64 = -2.149_644_613_265_99;
        let f: f64 = 46_500.0;
        let dac1 = (-f / k1).round() as i32;
        let dac2 = (f / k1).round() as i32;
        let got = k1_report(f, f, dac1, dac2).expect("distinct codes");
        assert!(got < 0.0);
        assert!((got - k1).abs() / k1.abs() < 25e-6, "got {got}");
    }

    #[test]
    fn exact_example() {
        // −(46 000 + 46 010) / (−21 000 − 21 000) = 92 010 / 42 000
        let got = k1_report(46_000.0, 46_010.0, -21_000, 21_000).expect("distinct codes");
        assert_eq!(got, 92_010.0 / 42_000.0);
    }

    #[test]
    fn equal_codes_are_an_error() {
        assert_eq!(
            k1_report(46_000.0, 46_000.0, 5, 5),
            Err(MathError::EqualDacCodes(5))
        );
    }

    #[test]
    fn non_finite_field_is_named() {
        let err = k1_report(f64::NAN, 1.0, 1, 2).expect_err("NaN");
        assert!(err.to_string().contains("Ft1"));
    }

    /// A simulated part-1 measurement from a truth: the field at the reference `f_ref`, the
    /// site difference, the transverse readings and the true K1. The codes are the best
    /// integers, so the residuals are not zero.
    struct Truth {
        k1: f64,
        f_ref: [f64; 2],
        delta_f: f64,
        transverse: [[f64; 2]; 2],
    }

    impl Truth {
        fn along(&self, p: usize) -> f64 {
            let f = self.f_ref[p] - self.delta_f;
            let [a, b] = self.transverse[p];
            (f * f - a * a - b * b).sqrt()
        }

        /// (DAC, R) of the best null in position `p`: B = +along (parallel), −along (anti).
        fn null(&self, p: usize) -> (i32, f64) {
            let b = if p == 0 {
                self.along(0)
            } else {
                -self.along(1)
            };
            let dac = (-b / self.k1).round() as i32;
            (dac, b + self.k1 * f64::from(dac))
        }

        fn measurement(&self) -> K1Measurement {
            let (dac1, r1) = self.null(0);
            let (dac2, r2) = self.null(1);
            K1Measurement {
                residual_nt: Some([r1, r2]),
                site_difference_nt: Some(self.delta_f),
                transverse_nt: Some(self.transverse),
                ..K1Measurement::plain(self.f_ref[0], self.f_ref[1], dac1, dac2)
            }
        }
    }

    fn assert_rel(got: f64, want: f64, rel: f64) {
        assert!(
            (got - want).abs() <= rel * want.abs(),
            "got {got}, want {want} (rel {:.3e})",
            (got - want) / want
        );
    }

    #[test]
    fn residual_corrected_k1_is_exact_for_a_positive_axis() {
        let truth = Truth {
            k1: 2.116_683_959_960_94,
            f_ref: [47_000.3, 47_001.1],
            delta_f: 0.0,
            transverse: [[0.0; 2]; 2],
        };
        let (_, r1) = truth.null(0);
        let (_, r2) = truth.null(1);
        assert!(r1.abs() > 0.05 && r2.abs() > 0.05, "residuals {r1} {r2}");
        let m = K1Measurement {
            site_difference_nt: None,
            transverse_nt: None,
            ..truth.measurement()
        };
        let got = k1_refined(&m).expect("valid");
        assert_rel(got.k1, truth.k1, 1e-12);
        // The plain formula misses the residuals: (R1 − R2)/(DAC1 − DAC2) relative error.
        let expected_report_error = -(r1 - r2) / (f64::from(m.dac[0]) - f64::from(m.dac[1]));
        assert_rel(got.k1_report - got.k1, expected_report_error, 1e-6);
        assert_eq!(
            got.corrections,
            vec![K1Correction::NullResidual {
                r1_nt: r1,
                r2_nt: r2
            }]
        );
    }

    #[test]
    fn all_refinements_recover_a_negative_k1z() {
        let truth = Truth {
            k1: -2.149_644_613_265_99,
            f_ref: [46_512.4, 46_513.9],
            delta_f: 1.5,
            transverse: [[40.0, -25.0], [-30.0, 60.0]],
        };
        let got = k1_refined(&truth.measurement()).expect("valid");
        assert!(got.k1 < 0.0);
        assert_rel(got.k1, truth.k1, 1e-12);
        assert_eq!(got.corrections.len(), 3);
        assert_eq!(
            got.corrections[1],
            K1Correction::SiteDifference { delta_f_nt: 1.5 }
        );
        // Misalignment losses F − √(F² − a² − b²).
        let f1: f64 = 46_512.4 - 1.5;
        let expected_loss1 = f1 - (f1 * f1 - 40.0 * 40.0 - 25.0 * 25.0).sqrt();
        match &got.corrections[2] {
            K1Correction::Misalignment { loss1_nt, .. } => {
                assert_rel(*loss1_nt, expected_loss1, 1e-9)
            }
            other => panic!("expected misalignment, got {other:?}"),
        }
    }

    #[test]
    fn site_difference_changes_the_numerator_by_twice_delta_f() {
        let plain = K1Measurement::plain(47_000.0, 47_000.0, -22_000, 22_000);
        let with_df = K1Measurement {
            site_difference_nt: Some(2.0),
            ..plain.clone()
        };
        let a = k1_refined(&plain).expect("valid");
        let b = k1_refined(&with_df).expect("valid");
        assert_eq!(a.k1, a.k1_report);
        assert!(a.corrections.is_empty());
        assert_eq!(b.k1, (47_000.0 + 47_000.0 - 4.0) / 44_000.0);
        // 4 nT in 94 000: 42.55 ppm smaller.
        assert!((b.refined_minus_report_ppm + 4.0 / 94_000.0 * 1e6).abs() < 1e-6);
    }

    #[test]
    fn transverse_larger_than_the_field_is_an_error() {
        let m = K1Measurement {
            transverse_nt: Some([[0.0, 0.0], [50_000.0, 0.0]]),
            ..K1Measurement::plain(47_000.0, 47_000.0, -22_000, 22_000)
        };
        assert!(matches!(
            k1_refined(&m),
            Err(MathError::TransverseExceedsField {
                position: "antiparallel",
                ..
            })
        ));
    }

    #[test]
    fn uncertainty_budget_of_the_plain_formula() {
        let mut m = K1Measurement::plain(47_000.0, 47_010.0, -22_000, 22_000);
        m.uncertainty.reference_f = Some([
            MeanSpread {
                std_dev_nt: 0.3,
                count: 300,
            },
            MeanSpread {
                std_dev_nt: 0.4,
                count: 100,
            },
        ]);
        m.uncertainty.site_difference_u_nt = Some(0.5);
        let got = k1_refined(&m).expect("valid");
        let d = 44_000.0;
        let k1 = 94_010.0 / d;
        let u = &got.uncertainty;
        let ref_f = ((0.3f64 / 300f64.sqrt()).powi(2) + (0.4f64 / 10.0).powi(2)).sqrt() / d;
        let null = 2f64.sqrt() * (1.0 / 3f64.sqrt()) / d;
        let site = 2.0 * 0.5 / d;
        let mis =
            ((1e4 / 47_000.0f64).powi(2) + (1e4 / 47_010.0f64).powi(2)).sqrt() / 12f64.sqrt() / d;
        let rc = u.reference_f.as_ref().expect("given");
        assert_rel(rc.nt_per_code, ref_f, 1e-12);
        assert_rel(u.null_residual.nt_per_code, null, 1e-12);
        assert_rel(
            u.site_difference.as_ref().expect("given").nt_per_code,
            site,
            1e-12,
        );
        assert_rel(u.misalignment.nt_per_code, mis, 1e-12);
        let combined = (ref_f * ref_f + null * null + site * site + mis * mis).sqrt();
        assert_rel(u.combined_nt_per_code, combined, 1e-12);
        assert_rel(u.combined_ppm, combined / k1 * 1e6, 1e-12);
        // Magnitudes: the unmeasured ±1 nT null dominates at ≈ 8.7 ppm.
        assert!(
            (u.null_residual.ppm - 8.69).abs() < 0.05,
            "{}",
            u.null_residual.ppm
        );
    }

    #[test]
    fn measured_residuals_shrink_the_null_term() {
        let truth = Truth {
            k1: 2.177_900_791_168_21,
            f_ref: [47_000.0, 47_000.0],
            delta_f: 0.0,
            transverse: [[10.0, 20.0], [-15.0, 5.0]],
        };
        let mut m = truth.measurement();
        m.site_difference_nt = None;
        m.uncertainty.reading = Some([
            MeanSpread {
                std_dev_nt: 0.02,
                count: 50,
            },
            MeanSpread {
                std_dev_nt: 0.02,
                count: 50,
            },
        ]);
        let got = k1_refined(&m).expect("valid");
        let d = (f64::from(m.dac[0]) - f64::from(m.dac[1])).abs();
        let res_u = 0.01 / 12f64.sqrt();
        let se = 0.02 / 50f64.sqrt();
        let expected = (2.0 * (se * se + res_u * res_u)).sqrt() / d;
        assert_rel(got.uncertainty.null_residual.nt_per_code, expected, 1e-12);
        // Measured transverse readings: only their resolution, |t|/B·res/√12.
        let b = got.field_along_axis_nt;
        let mis = ((10.0f64 / b[0]).powi(2)
            + (20.0f64 / b[0]).powi(2)
            + (15.0f64 / b[1]).powi(2)
            + (5.0f64 / b[1]).powi(2))
        .sqrt()
            * res_u
            / d;
        assert_rel(got.uncertainty.misalignment.nt_per_code, mis, 1e-9);
        assert!(
            got.uncertainty.combined_ppm < 0.1,
            "{}",
            got.uncertainty.combined_ppm
        );
    }

    #[test]
    fn non_positive_field_is_refused() {
        let m = K1Measurement {
            site_difference_nt: Some(10.0),
            ..K1Measurement::plain(47_000.0, 5.0, -22_000, 22_000)
        };
        assert_eq!(
            k1_refined(&m),
            Err(MathError::NotPositive {
                name: "field at the sensor, antiparallel",
                value: -5.0
            })
        );
    }

    #[test]
    fn negative_uncertainty_input_is_named() {
        let mut m = K1Measurement::plain(47_000.0, 47_000.0, -22_000, 22_000);
        m.uncertainty.site_difference_u_nt = Some(-1.0);
        assert_eq!(
            k1_refined(&m),
            Err(MathError::Negative {
                name: "u(ΔF)",
                value: -1.0
            })
        );
    }
}
