//! What the procedure keeps: one record per completed step, enough to recompute and audit
//! every number later.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use super::event::Observation;
use super::per_axis::PerAxis;
use super::precondition::Coefficient;
use super::step::StepId;
use crate::comparison::ComparisonReport;
use crate::lean_de::tagged_enum;
use crate::math::k1::{K1Measurement, K1Result};
use crate::math::k2::{K2Iteration, K2StepPlan};
use crate::math::window::WindowStats;
use crate::vector::{DefField, LevelPosition, VectorFit, VectorPair};

/// An operator's confirmation and the observation it was checked on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfirmRecord {
    pub time: DateTime<Utc>,
    pub observation: Option<Observation>,
}

/// A nulled part-1 position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PositionRecord {
    /// UT time of the measurement.
    pub time: DateTime<Utc>,
    /// DAC codes, instrument order.
    pub dac: [i32; 3],
    /// Settled reading windows, instrument order.
    pub readings: [WindowStats; 3],
}

/// The reference field of an axis' two positions and the K1 it gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceRecord {
    /// F windows of the parallel and antiparallel position.
    pub windows: [WindowStats; 2],
    /// The intervals they were taken over (centred on the positions' UT times).
    pub intervals: [[DateTime<Utc>; 2]; 2],
    /// What K1 was computed from.
    pub measurement: K1Measurement,
    /// K1, report's and refined, with its uncertainty.
    pub k1: K1Result,
}

/// Part 1 of one axis.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct K1AxisRecord {
    /// Alignment confirmations, parallel and antiparallel.
    pub aligned: [Option<ConfirmRecord>; 2],
    /// Nulled positions, parallel and antiparallel.
    pub nulled: [Option<PositionRecord>; 2],
    pub reference: Option<ReferenceRecord>,
}

/// Coefficients sent to the instrument (never discarded: the instrument keeps them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoefficientWrite {
    pub time: DateTime<Utc>,
    pub coefficient: Coefficient,
    pub values: PerAxis<f64>,
}

/// DAC0 and the readings there, with the coefficients in force at the time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K2BaselineRecord {
    pub time: DateTime<Utc>,
    pub dac0: [i32; 3],
    pub readings: [WindowStats; 3],
    pub k1: PerAxis<f64>,
    pub k2: PerAxis<f64>,
    /// DAC± and expected readings of each axis measured in this round.
    pub plans: PerAxis<Option<K2StepPlan>>,
}

/// One round of part 2: a baseline, a K measurement of every axis not yet within tolerance,
/// and the write of their new K2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct K2Round {
    pub iteration: u32,
    pub baseline: Option<K2BaselineRecord>,
    pub measurements: PerAxis<Option<K2Iteration>>,
    pub written: Option<CoefficientWrite>,
}

tagged_enum! {
    /// Part 3.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "kind", rename_all = "snake_case")]
    pub enum ComparisonRecord {
        Recorded {
            start: DateTime<Utc>,
            end: DateTime<Utc>,
            note: String,
            /// Statistics before the calibration (the candidate as it came).
            #[serde(default)]
            before: Option<Box<ComparisonReport>>,
            /// Statistics after it: the scale ratios should be nearer 1.
            #[serde(default)]
            after: Option<Box<ComparisonReport>>,
        },
        Skipped,
    }
}

/// Why and when the procedure stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AbortRecord {
    pub time: DateTime<Utc>,
    pub reason: String,
}

/// A re-measurement: the step asked for and the records it discarded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RemeasureRecord {
    pub step: StepId,
    pub discarded: Vec<StepId>,
}

/// One position of the scalar calibration: the settled window of the three axes with every
/// axis nulled, the reference F over the same interval, and the pair the fit uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VectorPositionRecord {
    /// Its number in the list of positions, from 1.
    pub number: u32,
    /// The position the operator was asked to set.
    pub position: LevelPosition,
    /// UT time of the middle of the window.
    pub time: DateTime<Utc>,
    /// The window's first and last sample: the reference F is averaged over the same.
    pub interval: [DateTime<Utc>; 2],
    /// DAC codes held during the window, instrument order.
    pub dac: [i32; 3],
    /// Reading windows (the variation), instrument order.
    pub readings: [WindowStats; 3],
    /// The reference magnetometer's F over the interval.
    pub reference: WindowStats,
    /// K1 in force: the measured vector is `V − K1·DAC` with it.
    pub k1: PerAxis<f64>,
    /// The fit's input: the measured vector, F at the sensor (the reference F minus ΔF) and
    /// their standard uncertainties (window standard errors, the display resolution's
    /// `res/√12` in quadrature on each axis).
    pub pair: VectorPair,
    /// Angle between the measured field direction and the one the named position gives at the
    /// site's inclination (degrees); `None` when the inclination is not known.
    #[serde(default)]
    pub direction_error_deg: Option<f64>,
}

/// The fit of the recorded positions, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VectorFitRecord {
    /// The positions fitted, in the order of the fit's residuals.
    pub numbers: Vec<u32>,
    /// The nine parameters with the site difference's uncertainty counted in the scale
    /// factors' covariance.
    pub fit: Option<VectorFit>,
    /// Why the fit refused the positions, in words.
    #[serde(default)]
    pub refused: Option<String>,
    /// The `.def` fields it would change (never written: [`crate::vector::NOT_WRITTEN`]).
    #[serde(default)]
    pub def_fields: Vec<DefField>,
}

/// The scalar calibration after part 2.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct VectorRecords {
    /// Recorded positions, in the order they were recorded.
    #[serde(default)]
    pub positions: Vec<VectorPositionRecord>,
    /// The operator left the remaining positions out.
    #[serde(default)]
    pub skipped: bool,
    /// Made when the last position is recorded (or the rest is skipped).
    #[serde(default)]
    pub fit: Option<VectorFitRecord>,
}

impl VectorRecords {
    /// Nothing recorded, nothing skipped.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty() && !self.skipped && self.fit.is_none()
    }

    /// The record of position `number`.
    pub fn position(&self, number: u32) -> Option<&VectorPositionRecord> {
        self.positions.iter().find(|p| p.number == number)
    }
}
