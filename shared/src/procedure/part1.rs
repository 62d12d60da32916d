//! Part 1 (and the storm check before it): the event handlers that complete K1 steps.

use chrono::{DateTime, Utc};

use super::precondition::{Coefficient, Precondition, failures};
use super::record::{CoefficientWrite, ConfirmRecord, PositionRecord, ReferenceRecord};
use super::{Confirmation, InputKind, PerAxis, Position, Procedure, ProcedureError, StepId};
use crate::Axis;
use crate::math::k1::{K1Measurement, K1UncertaintyInputs, k1_refined};
use crate::math::window::{FieldExtremes, Sample, WindowStats, centred_interval, reference_window};
use crate::math::{MathError, finite};

/// `Err(PreconditionFailed)` listing the failed statuses, if any.
pub(super) fn require(
    step: StepId,
    statuses: &[super::PreconditionStatus],
) -> Result<(), ProcedureError> {
    let failed = failures(statuses);
    if failed.is_empty() {
        Ok(())
    } else {
        Err(ProcedureError::PreconditionFailed { step, failed })
    }
}

pub(super) fn math(step: StepId) -> impl Fn(MathError) -> ProcedureError {
    move |source| ProcedureError::Math { step, source }
}

/// The window means, refusing non-finite values.
pub(super) fn means(step: StepId, readings: &[WindowStats; 3]) -> Result<[f64; 3], ProcedureError> {
    let mut out = [0.0; 3];
    for (i, w) in readings.iter().enumerate() {
        out[i] = finite("reading window mean", w.mean_nt).map_err(math(step))?;
    }
    Ok(out)
}

/// The relative difference `|written − expected| / |expected|`.
pub(super) fn relative_difference(written: f64, expected: f64) -> f64 {
    ((written - expected) / expected).abs()
}

impl Procedure {
    pub(super) fn merged_extremes(
        &self,
        step: StepId,
        samples: &[Sample],
    ) -> Result<FieldExtremes, ProcedureError> {
        let new = FieldExtremes::from_samples(samples).map_err(math(step))?;
        Ok(match &self.field_extremes {
            Some(old) => old.merged(&new),
            None => new,
        })
    }

    pub(super) fn field_stability(&mut self, samples: &[Sample]) -> Result<(), ProcedureError> {
        let step = StepId::FieldStability;
        if samples.len() < 2 {
            return Err(ProcedureError::MissingInput {
                step,
                input: InputKind::ReferenceSamples,
                detail: format!(
                    "the storm check needs at least 2 reference samples, got {}",
                    samples.len()
                ),
            });
        }
        let limit = self.config.tolerances.field_range_max_nt;
        let recent = FieldExtremes::from_samples(samples)
            .map_err(math(step))?
            .check(limit);
        require(
            step,
            &[Precondition::FieldRange.status(recent.range_nt, limit)],
        )?;
        self.field_extremes = Some(self.merged_extremes(step, samples)?);
        self.field_stability = Some(recent);
        Ok(())
    }

    pub(super) fn align(
        &mut self,
        axis: Axis,
        position: Position,
        confirmation: Confirmation,
        time: DateTime<Utc>,
    ) -> Result<(), ProcedureError> {
        let step = StepId::Align { axis, position };
        let expected = Confirmation::SensorAligned { axis, position };
        if confirmation != expected {
            return Err(ProcedureError::WrongTarget {
                step,
                expected: format!("{expected:?}"),
                got: format!("{confirmation:?}"),
            });
        }
        let observation = self
            .last_observation
            .ok_or_else(|| ProcedureError::MissingInput {
                step,
                input: InputKind::Observation,
                detail: "an alignment is confirmed on a live observation; none received yet"
                    .to_string(),
            })?;
        let mut statuses = self.observation_checks(step, &observation.dac, &observation.reading_nt);
        let age_s = (time - observation.time).as_seconds_f64();
        statuses
            .push(Precondition::ObservationFresh.status(age_s, self.config.observation_max_age_s));
        require(step, &statuses)?;
        self.k1.get_mut(axis).aligned[position.index()] = Some(ConfirmRecord {
            time,
            observation: Some(observation),
        });
        Ok(())
    }

    pub(super) fn record_position(
        &mut self,
        axis: Axis,
        position: Position,
        time: DateTime<Utc>,
        dac: [i32; 3],
        readings: [WindowStats; 3],
    ) -> Result<(), ProcedureError> {
        let step = StepId::Null { axis, position };
        let reading_nt = means(step, &readings)?;
        require(step, &self.observation_checks(step, &dac, &reading_nt))?;
        self.k1.get_mut(axis).nulled[position.index()] = Some(PositionRecord {
            time,
            dac,
            readings,
        });
        Ok(())
    }

    pub(super) fn reference_field(
        &mut self,
        axis: Axis,
        samples: &[Sample],
    ) -> Result<(), ProcedureError> {
        let step = StepId::ReferenceField { axis };
        let t = self.config.tolerances.clone();
        let record = self.k1.get(axis);
        let (Some(parallel), Some(antiparallel)) = (&record.nulled[0], &record.nulled[1]) else {
            return Err(ProcedureError::MissingInput {
                step,
                input: InputKind::PositionRecord,
                detail: "both positions must be recorded first".to_string(),
            });
        };
        let positions = [parallel, antiparallel];
        let mut intervals = [[parallel.time; 2]; 2];
        let mut statuses = Vec::new();
        for (p, record) in positions.iter().enumerate() {
            let (start, end) =
                centred_interval(record.time, t.reference_window_s).map_err(math(step))?;
            intervals[p] = [start, end];
            let count = samples
                .iter()
                .filter(|s| s.time >= start && s.time <= end)
                .count();
            statuses.push(
                Precondition::ReferenceSamples {
                    position: Position::BOTH[p],
                }
                .status(count as f64, t.reference_min_samples as f64),
            );
        }
        let extremes = self.merged_extremes(step, samples)?;
        let range = extremes.check(t.field_range_max_nt);
        statuses.push(Precondition::FieldRange.status(range.range_nt, t.field_range_max_nt));
        require(step, &statuses)?;

        let window = |p: usize| {
            reference_window(
                samples,
                intervals[p][0],
                intervals[p][1],
                t.reference_min_samples,
            )
            .map_err(math(step))
        };
        let windows = [window(0)?, window(1)?];
        let [a, b] = axis.transverse();
        let i = axis.index();
        let spreads = |w: [&WindowStats; 2]| match (w[0].spread(), w[1].spread()) {
            (Some(s0), Some(s1)) => Some([s0, s1]),
            _ => None,
        };
        let measurement = K1Measurement {
            f_nt: [windows[0].mean_nt, windows[1].mean_nt],
            dac: [parallel.dac[i], antiparallel.dac[i]],
            residual_nt: Some([
                parallel.readings[i].mean_nt,
                antiparallel.readings[i].mean_nt,
            ]),
            site_difference_nt: self.config.site_difference.map(|s| s.delta_f_nt),
            transverse_nt: Some([
                [
                    parallel.readings[a.index()].mean_nt,
                    parallel.readings[b.index()].mean_nt,
                ],
                [
                    antiparallel.readings[a.index()].mean_nt,
                    antiparallel.readings[b.index()].mean_nt,
                ],
            ]),
            uncertainty: K1UncertaintyInputs {
                reference_f: spreads([&windows[0], &windows[1]]),
                reading: spreads([&parallel.readings[i], &antiparallel.readings[i]]),
                site_difference_u_nt: self.config.site_difference.map(|s| s.u_nt),
                ..K1UncertaintyInputs::from_tolerances(&t)
            },
        };
        let k1 = k1_refined(&measurement).map_err(math(step))?;
        self.k1.get_mut(axis).reference = Some(ReferenceRecord {
            windows,
            intervals,
            measurement,
            k1,
        });
        self.field_extremes = Some(extremes);
        Ok(())
    }

    pub(super) fn write_k1(
        &mut self,
        time: DateTime<Utc>,
        written: PerAxis<f64>,
    ) -> Result<(), ProcedureError> {
        let step = StepId::WriteK1;
        let limit = self.config.tolerances.coefficient_match_rel;
        let in_force = self.k1_in_force();
        let results = self.k1_results();
        let statuses: Vec<_> = Axis::ALL
            .iter()
            .map(|&axis| {
                let value = *written.get(axis);
                // A calibrated axis may take the refined or the report's value; the operator
                // chooses, the record shows which matched.
                let difference = match results.get(axis) {
                    Some(r) => relative_difference(value, r.k1)
                        .min(relative_difference(value, r.k1_report)),
                    None => relative_difference(value, *in_force.get(axis)),
                };
                Precondition::CoefficientMatches {
                    axis,
                    coefficient: Coefficient::K1,
                }
                .status(difference, limit)
            })
            .collect();
        require(step, &statuses)?;
        let write = CoefficientWrite {
            time,
            coefficient: Coefficient::K1,
            values: written,
        };
        self.coefficient_writes.push(write.clone());
        self.k1_written = Some(write);
        Ok(())
    }
}
