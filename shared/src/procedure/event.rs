//! What happens during a procedure: the events fed to [`super::Procedure::apply`] and what
//! applying one did.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use super::per_axis::PerAxis;
use super::precondition::PreconditionStatus;
use super::step::{Position, StepId};
use crate::Axis;
use crate::comparison::ComparisonReport;
use crate::lean_de::tagged_enum;
use crate::math::drift::K2DriftWindows;
use crate::math::null::NullStep;
use crate::math::window::{Sample, WindowStats};

/// Live data from the instrument: one sample of all three DAC codes and readings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// UT time of the sample.
    pub time: DateTime<Utc>,
    /// DAC codes, instrument order (X, Y, Z).
    pub dac: [i32; 3],
    /// Readings (nT), instrument order.
    pub reading_nt: [f64; 3],
}

tagged_enum! {
    /// What the operator confirms.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
    #[serde(tag = "what", rename_all = "snake_case")]
    pub enum Confirmation {
        /// The sensor is mounted with `axis` parallel or (rotated 180°) antiparallel to F.
        SensorAligned { axis: Axis, position: Position },
        /// The sensor is in the magnetic meridian (X north, Y ≈ 0) and level; acquisition started.
        SensorInMeridian,
    }
}

tagged_enum! {
    /// An input to the procedure.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "event", rename_all = "snake_case")]
    pub enum Event {
        /// Live data: stored as the latest observation; returns the live checks.
        Observation(Observation),
        /// Reference total-field samples: the storm check before starting, or the F windows of
        /// an axis' two positions.
        ReferenceF { samples: Vec<Sample> },
        /// The operator confirms a mounting; checked against the latest observation.
        Confirm {
            confirmation: Confirmation,
            time: DateTime<Utc>,
        },
        /// A nulled position: the DAC codes and the settled reading window of each axis
        /// (instrument order), at UT `time` (the middle of the reading window).
        RecordPosition {
            time: DateTime<Utc>,
            dac: [i32; 3],
            readings: [WindowStats; 3],
        },
        /// The K1 values now in the instrument.
        K1Written {
            time: DateTime<Utc>,
            k1: PerAxis<f64>,
        },
        /// DAC0 and the settled reading windows at DAC0 (instrument order).
        K2Baseline {
            time: DateTime<Utc>,
            dac: [i32; 3],
            readings: [WindowStats; 3],
        },
        /// One K measurement of `axis`: the codes sent and the settled windows B+ and B−; with
        /// `drift`, the DAC0 windows of a `DAC0 → DAC+ → DAC0 → DAC− → DAC0` run, and K is then
        /// drift-corrected ([`crate::math::drift`]).
        K2IterationMeasured {
            axis: Axis,
            time: DateTime<Utc>,
            dac_plus: i32,
            dac_minus: i32,
            b_plus: WindowStats,
            b_minus: WindowStats,
            #[serde(default)]
            drift: Option<K2DriftWindows>,
        },
        /// The K2 values now in the instrument.
        K2Written {
            time: DateTime<Utc>,
            k2: PerAxis<f64>,
        },
        /// Part 3: the interval of the comparison with the reference vector magnetometer, and the
        /// comparison statistics of the day before and of the day after the calibration
        /// ([`crate::comparison::compare_iaga`]) when their data are at hand.
        ComparisonRecorded {
            start: DateTime<Utc>,
            end: DateTime<Utc>,
            note: String,
            #[serde(default)]
            before: Option<Box<ComparisonReport>>,
            #[serde(default)]
            after: Option<Box<ComparisonReport>>,
        },
        /// Scalar calibration: level position `number` recorded with every axis nulled — the DAC
        /// codes held and the settled reading windows (instrument order), the window's first and
        /// last sample time, and the reference samples covering it; dated at the window's middle.
        VectorPositionRecorded {
            number: u32,
            time: DateTime<Utc>,
            interval: [DateTime<Utc>; 2],
            dac: [i32; 3],
            readings: [WindowStats; 3],
            reference: Vec<Sample>,
        },
        /// Leave out the remaining positions of the scalar calibration (the recorded ones are
        /// fitted when there are enough).
        SkipVector,
        /// Go back and redo `step`, discarding it and every record depending on it.
        Remeasure { step: StepId },
        /// Leave out part 3.
        SkipComparison,
        /// Stop the procedure; nothing more is accepted.
        Abort { time: DateTime<Utc>, reason: String },
    }
}

impl Event {
    /// Short name of the event, for errors.
    pub fn kind(&self) -> &'static str {
        match self {
            Event::Observation(_) => "observation",
            Event::ReferenceF { .. } => "reference_f",
            Event::Confirm { .. } => "confirm",
            Event::RecordPosition { .. } => "record_position",
            Event::K1Written { .. } => "k1_written",
            Event::K2Baseline { .. } => "k2_baseline",
            Event::K2IterationMeasured { .. } => "k2_iteration_measured",
            Event::K2Written { .. } => "k2_written",
            Event::ComparisonRecorded { .. } => "comparison_recorded",
            Event::VectorPositionRecorded { .. } => "vector_position_recorded",
            Event::SkipVector => "skip_vector",
            Event::Remeasure { .. } => "remeasure",
            Event::SkipComparison => "skip_comparison",
            Event::Abort { .. } => "abort",
        }
    }
}

tagged_enum! {
    /// What applying an event did.
    #[derive(Debug, Clone, PartialEq, Serialize)]
    #[serde(tag = "outcome", rename_all = "snake_case")]
    pub enum Outcome {
        /// An observation was stored; the current step's checks on it.
        Observed {
            checks: Vec<PreconditionStatus>,
            suggested_null: Option<NullStep>,
        },
        /// A step was completed.
        Advanced { completed: StepId, next: StepId },
        /// A step and its dependants were discarded.
        Rewound {
            remeasure: StepId,
            discarded: Vec<StepId>,
            next: StepId,
        },
        /// The procedure was aborted.
        Aborted,
    }
}
