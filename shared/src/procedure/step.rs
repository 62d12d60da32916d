//! What the operator is asked to do: steps, their preconditions and the inputs they need.

use serde::{Deserialize, Serialize};

use super::precondition::Precondition;
use crate::Axis;
use crate::lean_de::tagged_enum;
use crate::math::k2::K2StepPlan;
use crate::math::null::NullStep;
use crate::vector::LevelPosition;

/// Orientation of the axis under calibration with respect to the total field (part 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Position {
    /// Axis along F: `B = +F`.
    Parallel,
    /// Sensor rotated 180°: `B = −F`.
    Antiparallel,
}

impl Position {
    /// Both positions, in the order they are measured.
    pub const BOTH: [Position; 2] = [Position::Parallel, Position::Antiparallel];

    /// 0 for parallel, 1 for antiparallel: the index in per-position arrays.
    pub const fn index(self) -> usize {
        match self {
            Position::Parallel => 0,
            Position::Antiparallel => 1,
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            Position::Parallel => "parallel",
            Position::Antiparallel => "antiparallel",
        }
    }
}

/// Which side of DAC0 a part-2 step goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepDirection {
    Plus,
    Minus,
}

impl StepDirection {
    pub const fn sign(self) -> &'static str {
        match self {
            StepDirection::Plus => "+",
            StepDirection::Minus => "−",
        }
    }
}

/// Part of the procedure a step belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Part {
    /// The storm check before starting.
    Preparation,
    /// Part 1: K1 per axis.
    K1,
    /// Part 2: K2 per axis.
    K2,
    /// The optional scalar calibration after part 2: offsets, scale factors and
    /// non-orthogonality from many orientations (shown, never written).
    Vector,
    /// Part 3: comparison with a reference vector magnetometer.
    Comparison,
    /// Nothing left to do (finished or aborted).
    End,
}

tagged_enum! {
    /// Identifies a step of the procedure. Iterations count from 1.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
    #[serde(tag = "step", rename_all = "snake_case")]
    pub enum StepId {
        /// Check the reference total field is quiet (no magnetic storm).
        FieldStability,
        /// Mount the sensor with `axis` parallel/antiparallel to F, other DACs at 0.
        Align { axis: Axis, position: Position },
        /// Null `axis` within ±1 nT and record the code, the readings and the UT time.
        Null { axis: Axis, position: Position },
        /// Reference F over both positions of `axis`: gives K1 of the axis.
        ReferenceField { axis: Axis },
        /// Write the K1 values into the instrument.
        WriteK1,
        /// Orient the sensor in the magnetic meridian and level it (part 2).
        K2Orient,
        /// Read DAC0 and the readings at DAC0 of all axes.
        K2Baseline { iteration: u32 },
        /// Step `axis` to DAC+ and DAC− and record B+ and B−.
        K2Measure { axis: Axis, iteration: u32 },
        /// Write the new K2 values of the axes not yet within tolerance.
        WriteK2 { iteration: u32 },
        /// Scalar calibration: set the sensor in level position `number` (from 1), null every
        /// axis, record a settled window and the reference F over it.
        VectorPosition { number: u32 },
        /// Part 3: record the comparison day (or skip it).
        Comparison,
        /// The procedure is complete.
        Done,
        /// The procedure was aborted.
        Aborted,
    }
}

impl StepId {
    /// The part this step belongs to.
    pub fn part(&self) -> Part {
        match self {
            StepId::FieldStability => Part::Preparation,
            StepId::Align { .. }
            | StepId::Null { .. }
            | StepId::ReferenceField { .. }
            | StepId::WriteK1 => Part::K1,
            StepId::K2Orient
            | StepId::K2Baseline { .. }
            | StepId::K2Measure { .. }
            | StepId::WriteK2 { .. } => Part::K2,
            StepId::VectorPosition { .. } => Part::Vector,
            StepId::Comparison => Part::Comparison,
            StepId::Done | StepId::Aborted => Part::End,
        }
    }
}

impl std::fmt::Display for StepId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepId::FieldStability => write!(f, "field stability check"),
            StepId::Align { axis, position } => write!(f, "align {axis} {}", position.name()),
            StepId::Null { axis, position } => write!(f, "null {axis} {}", position.name()),
            StepId::ReferenceField { axis } => write!(f, "reference field for {axis}"),
            StepId::WriteK1 => write!(f, "write K1"),
            StepId::K2Orient => write!(f, "orient for K2"),
            StepId::K2Baseline { iteration } => write!(f, "K2 baseline, iteration {iteration}"),
            StepId::K2Measure { axis, iteration } => {
                write!(f, "K2 measurement of {axis}, iteration {iteration}")
            }
            StepId::WriteK2 { iteration } => write!(f, "write K2, iteration {iteration}"),
            StepId::VectorPosition { number } => {
                write!(f, "scalar calibration, position {number}")
            }
            StepId::Comparison => write!(f, "comparison"),
            StepId::Done => write!(f, "done"),
            StepId::Aborted => write!(f, "aborted"),
        }
    }
}

/// An input a step needs, as the event that carries it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputKind {
    /// Live readings and DAC codes (for the green/red checks).
    Observation,
    /// Reference magnetometer total-field samples.
    ReferenceSamples,
    /// The operator's confirmation that the sensor is mounted as asked.
    SensorAlignedConfirmation,
    /// The operator's confirmation that the sensor is in the meridian and level.
    SensorInMeridianConfirmation,
    /// DAC codes and reading windows of a nulled position, with its UT time.
    PositionRecord,
    /// The K1 values written into the instrument.
    K1Written,
    /// DAC0 and the reading windows at DAC0.
    K2Baseline,
    /// DAC± codes and the settled B± windows.
    K2Measurement,
    /// The K2 values written into the instrument.
    K2Written,
    /// The comparison interval (or a skip).
    ComparisonRecord,
    /// A nulled level position's windows and the reference F over them (or a skip).
    VectorPosition,
}

/// A precondition of a step, as a UI lists it before any value is known.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreconditionSpec {
    pub precondition: Precondition,
    pub name: String,
    pub limit: f64,
}

/// What to do now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    pub id: StepId,
    pub part: Part,
    /// What the operator does, in English.
    pub instruction: String,
    /// Checked live on observations and again on the record that completes the step.
    pub preconditions: Vec<PreconditionSpec>,
    /// The events that complete the step (observations only feed the live checks).
    pub inputs: Vec<InputKind>,
    /// Null steps: the one-step null from the last observation, if it allows one.
    pub suggested_null: Option<NullStep>,
    /// K2 measurement steps: the DAC± codes to send and the readings expected.
    pub k2_plan: Option<K2StepPlan>,
    /// Scalar-calibration steps: the position to set.
    #[serde(default)]
    pub vector_position: Option<LevelPosition>,
}
