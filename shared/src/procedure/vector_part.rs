//! The optional scalar calibration after part 2 (docs/vector-calibration.md): one record per
//! level position — every axis nulled, a settled window, the reference F over the same
//! interval — and, once the last is in (or the rest is skipped), the fit of the nine
//! parameters and the `.def` fields it would change. Nothing of it is written to the
//! instrument.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use super::part1::{math, means, require};
use super::precondition::Precondition;
use super::record::{VectorFitRecord, VectorPositionRecord};
use super::{Procedure, ProcedureError, StepId};
use crate::Axis;
use crate::math::MathError;
use crate::math::window::{Sample, WindowStats, reference_window};
use crate::vector::{
    LevelPosition, PairUncertainty, SignedAxis, VectorPair, def_fields, fit, measured_vector,
};

/// One position in the results: where it was and what it gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VectorPositionSummary {
    pub number: u32,
    pub down: SignedAxis,
    pub heading_axis: Axis,
    pub heading_deg: f64,
    pub time: DateTime<Utc>,
    /// The measured vector `V − K1·DAC` (nT).
    pub b_nt: [f64; 3],
    /// F at the sensor (nT).
    pub f_nt: f64,
    /// `|b| − F` before the fit (nT).
    pub uncorrected_residual_nt: f64,
    /// `|B_corrected| − F` after the fit (nT), once there is one.
    pub residual_nt: Option<f64>,
    pub direction_error_deg: Option<f64>,
}

/// The scalar calibration so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VectorResults {
    /// Positions planned.
    pub orientations: usize,
    /// The site's inclination the positions are checked with (from part 2's meridian
    /// position), degrees.
    pub inclination_deg: Option<f64>,
    pub positions: Vec<VectorPositionSummary>,
    pub skipped: bool,
    pub fit: Option<VectorFitRecord>,
    /// Always false: the result is shown and exported, not written ([`crate::vector::NOT_WRITTEN`]).
    pub written: bool,
}

impl Procedure {
    /// The next scalar-calibration position, if the part is planned and not finished.
    pub(super) fn vector_step(&self) -> Option<StepId> {
        let config = self.config.vector.as_ref()?;
        if self.vector.skipped {
            return None;
        }
        (1..=config.orientations as u32)
            .find(|&number| self.vector.position(number).is_none())
            .map(|number| StepId::VectorPosition { number })
    }

    /// The level position `number` asks for.
    pub(super) fn vector_position_of(&self, number: u32) -> Option<LevelPosition> {
        let config = self.config.vector.as_ref()?;
        config
            .positions()
            .into_iter()
            .find(|p| p.number == number as usize)
    }

    /// The site's inclination (degrees, down positive) from part 2's meridian position: the
    /// measured vector of the observation its confirmation was checked on, if that
    /// observation was fresh.
    pub fn site_inclination_deg(&self) -> Option<f64> {
        let record = self.k2_oriented.as_ref()?;
        let observation = record.observation?;
        let age_s = (record.time - observation.time).as_seconds_f64().abs();
        if age_s > self.config.observation_max_age_s {
            return None;
        }
        let k1 = self.k1_in_force().to_array();
        let b: [f64; 3] =
            [0, 1, 2].map(|a| observation.reading_nt[a] - k1[a] * f64::from(observation.dac[a]));
        let horizontal = b[0].hypot(b[1]);
        (horizontal > 0.0 || b[2] != 0.0).then(|| b[2].atan2(horizontal).to_degrees())
    }

    /// Records position `number`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record_vector_position(
        &mut self,
        step_number: u32,
        number: u32,
        time: DateTime<Utc>,
        interval: [DateTime<Utc>; 2],
        dac: [i32; 3],
        readings: [WindowStats; 3],
        reference: &[Sample],
    ) -> Result<(), ProcedureError> {
        let step = StepId::VectorPosition {
            number: step_number,
        };
        if number != step_number {
            return Err(ProcedureError::WrongTarget {
                step,
                expected: format!("position {step_number}"),
                got: format!("position {number}"),
            });
        }
        let Some(position) = self.vector_position_of(number) else {
            return Err(ProcedureError::WrongTarget {
                step,
                expected: "a planned position".into(),
                got: format!("position {number}"),
            });
        };
        if interval[1] < interval[0] {
            return Err(ProcedureError::Math {
                step,
                source: MathError::ReversedInterval {
                    start: interval[0],
                    end: interval[1],
                },
            });
        }
        let t = self.config.tolerances.clone();
        let reading_nt = means(step, &readings)?;
        let mut codes = [0i16; 3];
        for (slot, code) in codes.iter_mut().zip(dac) {
            *slot = i16::try_from(code).map_err(|_| ProcedureError::Math {
                step,
                source: MathError::DacOutOfRange {
                    name: "scalar calibration DAC code",
                    code: i64::from(code),
                },
            })?;
        }
        let k1 = self.k1_in_force();
        let b_nt = measured_vector(reading_nt, codes, k1.to_array());

        let mut statuses = Vec::new();
        for axis in Axis::ALL {
            statuses.push(
                Precondition::VectorNull { axis }
                    .status(reading_nt[axis.index()].abs(), t.vector_null_max_nt),
            );
        }
        let in_window = reference
            .iter()
            .filter(|s| s.time >= interval[0] && s.time <= interval[1])
            .count();
        statuses.push(
            Precondition::VectorReferenceSamples
                .status(in_window as f64, t.reference_min_samples as f64),
        );
        let extremes = self.merged_extremes(step, reference)?;
        let range = extremes.check(t.field_range_max_nt);
        statuses.push(Precondition::FieldRange.status(range.range_nt, t.field_range_max_nt));
        let direction_error_deg = self.site_inclination_deg().map(|inclination| {
            let expected = position.field_direction(inclination);
            let norm = (b_nt.iter().map(|v| v * v).sum::<f64>()).sqrt();
            let cos = (0..3).map(|a| expected[a] * b_nt[a] / norm).sum::<f64>();
            cos.clamp(-1.0, 1.0).acos().to_degrees()
        });
        if let Some(angle) = direction_error_deg {
            statuses.push(
                Precondition::VectorDirection
                    // NaN (a zero vector) fails.
                    .status(angle, t.vector_direction_max_deg),
            );
        }
        require(step, &statuses)?;

        let f_window =
            reference_window(reference, interval[0], interval[1], t.reference_min_samples)
                .map_err(math(step))?;
        let delta_f = self.config.site_difference.map_or(0.0, |s| s.delta_f_nt);
        let resolution_u = t.reading_resolution_nt / 12f64.sqrt();
        let u_b = [0, 1, 2].map(|a| {
            let se = readings[a].standard_error_nt().unwrap_or(0.0);
            se.hypot(resolution_u)
        });
        let u_f = f_window.standard_error_nt().unwrap_or(0.0);
        let pair =
            VectorPair::new(b_nt, f_window.mean_nt - delta_f).with_uncertainty(PairUncertainty {
                b_nt: u_b,
                f_nt: u_f,
            });
        pair.validate()
            .map_err(|problem| ProcedureError::WrongTarget {
                step,
                expected: "the full field along the axes".into(),
                got: problem.to_string(),
            })?;
        self.vector.positions.push(VectorPositionRecord {
            number,
            position,
            time,
            interval,
            dac,
            readings,
            reference: f_window,
            k1,
            pair,
            direction_error_deg,
        });
        self.field_extremes = Some(extremes);
        if self.vector_step().is_none() {
            self.fit_vector();
        }
        Ok(())
    }

    /// Leaves out the remaining positions and fits those recorded.
    pub(super) fn skip_vector(&mut self) {
        self.vector.skipped = true;
        if self.vector.positions.is_empty() {
            self.vector.fit = None;
        } else {
            self.fit_vector();
        }
    }

    /// Fits the recorded positions (in number order), with the site difference's uncertainty
    /// common to every F; records a refusal in words.
    fn fit_vector(&mut self) {
        let mut records: Vec<&VectorPositionRecord> = self.vector.positions.iter().collect();
        records.sort_by_key(|r| r.number);
        let numbers: Vec<u32> = records.iter().map(|r| r.number).collect();
        let mut pairs: Vec<VectorPair> = records.iter().map(|r| r.pair).collect();
        // Stated uncertainties need a non-zero one in every pair (a display resolution of 0 and
        // a constant window would give none): else the noise is estimated from the residuals.
        let stated = pairs.iter().all(|p| {
            p.uncertainty
                .is_some_and(|u| u.f_nt > 0.0 || u.b_nt.iter().all(|&b| b > 0.0))
        });
        if !stated {
            for pair in &mut pairs {
                pair.uncertainty = None;
            }
        }
        let k1 = records
            .first()
            .map_or(self.k1_in_force(), |r| r.k1)
            .to_array();
        let common_u = self.config.site_difference.map_or(0.0, |s| s.u_nt);
        let coefficients = self
            .config
            .vector
            .as_ref()
            .and_then(|v| v.coefficients.as_ref());
        self.vector.fit = Some(match fit(&pairs) {
            Ok(result) => {
                let result = if common_u > 0.0 {
                    result.with_common_f_uncertainty(common_u)
                } else {
                    result
                };
                VectorFitRecord {
                    numbers,
                    def_fields: def_fields(&result, k1, coefficients),
                    fit: Some(result),
                    refused: None,
                }
            }
            Err(error) => VectorFitRecord {
                numbers,
                fit: None,
                refused: Some(error.to_string()),
                def_fields: Vec::new(),
            },
        });
    }

    /// Drops every scalar-calibration record (the coefficients they were measured with are
    /// being measured again).
    pub(super) fn discard_vector(&mut self, discarded: &mut Vec<StepId>) {
        let records = std::mem::take(&mut self.vector);
        let mut numbers: Vec<u32> = records.positions.iter().map(|p| p.number).collect();
        numbers.sort_unstable();
        discarded.extend(
            numbers
                .into_iter()
                .map(|number| StepId::VectorPosition { number }),
        );
    }

    /// The scalar calibration's results, when it is planned.
    pub(super) fn vector_results(&self) -> Option<VectorResults> {
        let config = self.config.vector.as_ref()?;
        let fit = self.vector.fit.as_ref();
        let mut records: Vec<&VectorPositionRecord> = self.vector.positions.iter().collect();
        records.sort_by_key(|r| r.number);
        let positions = records
            .into_iter()
            .map(|r| {
                let residual_nt = fit.and_then(|f| {
                    let index = f.numbers.iter().position(|&n| n == r.number)?;
                    f.fit.as_ref()?.residuals_nt.get(index).copied()
                });
                VectorPositionSummary {
                    number: r.number,
                    down: r.position.down,
                    heading_axis: r.position.heading_axis,
                    heading_deg: r.position.heading_deg,
                    time: r.time,
                    b_nt: r.pair.b_nt,
                    f_nt: r.pair.f_nt,
                    uncorrected_residual_nt: r.pair.magnitude_nt() - r.pair.f_nt,
                    residual_nt,
                    direction_error_deg: r.direction_error_deg,
                }
            })
            .collect();
        Some(VectorResults {
            orientations: config.orientations,
            inclination_deg: self.site_inclination_deg(),
            positions,
            skipped: self.vector.skipped,
            fit: fit.cloned(),
            written: false,
        })
    }
}
