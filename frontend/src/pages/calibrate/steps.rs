//! What each step is called and what the operator is asked to do, in the page's language:
//! plain words with the axis, the position and the limits of this session filled in. The
//! server's own English instruction is shown beside it as a detail.

use taratura_shared::Axis;
use taratura_shared::procedure::{Part, Position, Precondition, Step, StepId};
use taratura_shared::vector::{LevelPosition, SignedAxis};

use crate::i18n::{t, tf};

/// The step's serde tag (`"null"`, `"k2_measure"`, …): stable, for tests and CSS.
pub fn tag(id: &StepId) -> &'static str {
    match id {
        StepId::FieldStability => "field_stability",
        StepId::Align { .. } => "align",
        StepId::Null { .. } => "null",
        StepId::ReferenceField { .. } => "reference_field",
        StepId::WriteK1 => "write_k1",
        StepId::K2Orient => "k2_orient",
        StepId::K2Baseline { .. } => "k2_baseline",
        StepId::K2Measure { .. } => "k2_measure",
        StepId::WriteK2 { .. } => "write_k2",
        StepId::VectorPosition { .. } => "vector_position",
        StepId::Comparison => "comparison",
        StepId::Done => "done",
        StepId::Aborted => "aborted",
    }
}

/// "parallel" / "antiparallel" in the page's language.
pub fn position_word(position: Position) -> String {
    t(match position {
        Position::Parallel => "calibrate.position.parallel",
        Position::Antiparallel => "calibrate.position.antiparallel",
    })
}

/// The part a step belongs to, in words.
pub fn part_name(part: Part) -> String {
    t(match part {
        Part::Preparation => "calibrate.part.preparation",
        Part::K1 => "calibrate.part.k1",
        Part::K2 => "calibrate.part.k2",
        Part::Vector => "calibrate.part.vector",
        Part::Comparison => "calibrate.part.comparison",
        Part::End => "calibrate.part.end",
    })
}

/// The axis, position and round of a step, as placeholders.
fn args(id: &StepId) -> Vec<(&'static str, String)> {
    let mut args = Vec::new();
    match id {
        StepId::Align { axis, position } | StepId::Null { axis, position } => {
            let [a, b] = axis.transverse();
            args.push(("axis", axis.name().to_string()));
            args.push(("a", a.name().to_string()));
            args.push(("b", b.name().to_string()));
            args.push(("position", position_word(*position)));
        }
        StepId::ReferenceField { axis } => args.push(("axis", axis.name().to_string())),
        StepId::K2Measure { axis, iteration } => {
            args.push(("axis", axis.name().to_string()));
            args.push(("iteration", iteration.to_string()));
        }
        StepId::K2Baseline { iteration } | StepId::WriteK2 { iteration } => {
            args.push(("iteration", iteration.to_string()));
        }
        StepId::VectorPosition { number } => args.push(("number", number.to_string())),
        _ => {}
    }
    args
}

/// A level position in words, in the page's language: "Z down, X towards magnetic north".
/// Built from the position's fields (the shared core's `description()` is English).
pub fn level_position_words(position: &LevelPosition) -> String {
    position_words(position.down, position.heading_axis, position.heading_deg)
}

/// A level position in words from its fields: the axis down (or up), the heading axis and its
/// magnetic heading (degrees).
pub fn position_words(down: SignedAxis, heading_axis: Axis, heading_deg: f64) -> String {
    let face = tf(
        if down.negative {
            "calibrate.vector.face.up"
        } else {
            "calibrate.vector.face.down"
        },
        &[("axis", down.axis.name().to_string())],
    );
    let axis = heading_axis.name().to_string();
    let quarter = heading_deg / 90.0;
    let heading = if quarter.fract() == 0.0 && (0.0..4.0).contains(&quarter) {
        let cardinal = ["north", "east", "south", "west"][quarter as usize];
        tf(
            &format!("calibrate.vector.heading.{cardinal}"),
            &[("axis", axis)],
        )
    } else {
        tf(
            "calibrate.vector.heading.degrees",
            &[("axis", axis), ("degrees", format_limit(heading_deg))],
        )
    };
    tf(
        "calibrate.vector.position",
        &[("face", face), ("heading", heading)],
    )
}

/// The step's short title, e.g. "Align X parallel".
pub fn title(id: &StepId) -> String {
    tf(&format!("calibrate.step.{}.title", tag(id)), &args(id))
}

/// A step named in a list (the re-measure choice, the history).
pub fn short_name(id: &StepId) -> String {
    title(id)
}

/// The limit of the first precondition of `step` that `pick` accepts, as text.
fn limit_of(step: &Step, pick: impl Fn(&Precondition) -> bool) -> String {
    step.preconditions
        .iter()
        .find(|p| pick(&p.precondition))
        .map(|p| format_limit(p.limit))
        .unwrap_or_else(|| "—".into())
}

/// A limit without needless decimals (100, 1, 0.5).
pub fn format_limit(limit: f64) -> String {
    if limit.fract() == 0.0 {
        format!("{limit:.0}")
    } else {
        format!("{limit}")
    }
}

/// The instruction in plain words, with the step's axis, position and limits; `total` is the
/// number of scalar-calibration positions planned.
pub fn instruction(step: &Step, abort_reason: Option<&str>, total: Option<usize>) -> String {
    let id = &step.id;
    let mut args = args(id);
    if let Some(position) = &step.vector_position {
        args.push(("position", level_position_words(position)));
        args.push(("total", total.map_or_else(|| "—".into(), |t| t.to_string())));
    }
    let key = match id {
        StepId::Align {
            position: Position::Parallel,
            ..
        } => "calibrate.step.align.parallel".to_string(),
        StepId::Align {
            position: Position::Antiparallel,
            ..
        } => "calibrate.step.align.antiparallel".to_string(),
        other => format!("calibrate.step.{}.text", tag(other)),
    };
    let limit = match id {
        StepId::Align { .. } => limit_of(step, |p| {
            matches!(p, Precondition::TransverseReading { .. })
        }),
        StepId::Null { .. } => limit_of(step, |p| matches!(p, Precondition::NullReading { .. })),
        StepId::K2Baseline { .. } => {
            limit_of(step, |p| matches!(p, Precondition::Part2Reading { .. }))
        }
        StepId::FieldStability => limit_of(step, |p| matches!(p, Precondition::FieldRange)),
        StepId::VectorPosition { .. } => {
            limit_of(step, |p| matches!(p, Precondition::VectorNull { .. }))
        }
        _ => "—".into(),
    };
    args.push(("limit", limit));
    let step_codes = step
        .k2_plan
        .map(|p| (p.dac_plus - p.dac0).to_string())
        .unwrap_or_else(|| "1700".into());
    args.push(("step", step_codes));
    args.push((
        "reason",
        abort_reason.map(str::to_string).unwrap_or_default(),
    ));
    tf(&key, &args)
}
