//! The step's checks on the newest frame, here in the browser. The server evaluates them only
//! when it publishes the session (an event, a progress update); while the operator turns the
//! brass screws nothing is published, yet the gauges must move with every frame. So the
//! readings and DAC codes come from the live stream, the limits from the step, and the
//! comparison from the shared core ([`Precondition::status`]) — the server's own rule.

use taratura_shared::api::LiveFrame;
use taratura_shared::procedure::{Precondition, PreconditionStatus, Step};

/// One check as the page shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveCheck {
    pub precondition: Precondition,
    pub limit: f64,
    /// The value compared with the limit (e.g. `|reading|`), if known.
    pub value: Option<f64>,
    /// The signed reading behind it, for the gauges (which way to turn).
    pub signed: Option<f64>,
    pub ok: Option<bool>,
}

/// The frame's mean readings and its DAC codes: what the server calls an observation.
pub fn observation(frame: &LiveFrame) -> Option<([f64; 3], [i32; 3])> {
    if frame.samples.is_empty() {
        return None;
    }
    let n = frame.samples.len() as f64;
    let mut sum = [0.0; 3];
    for sample in &frame.samples {
        for (s, v) in sum.iter_mut().zip(sample.variation_nt) {
            *s += v;
        }
    }
    Some((sum.map(|s| s / n), frame.dac.map(i32::from)))
}

/// The step's checks: live where the frame tells, else the server's last evaluation.
pub fn live_checks(
    step: &Step,
    server: &[PreconditionStatus],
    frame: Option<&LiveFrame>,
) -> Vec<LiveCheck> {
    let observed = frame.and_then(observation);
    step.preconditions
        .iter()
        .map(|spec| {
            let p = spec.precondition;
            let live = observed.and_then(|(reading, dac)| match p {
                Precondition::TransverseReading { axis }
                | Precondition::NullReading { axis }
                | Precondition::Part2Reading { axis }
                | Precondition::InMeasuringRange { axis } => {
                    let r = reading[axis.index()];
                    Some((r.abs(), Some(r)))
                }
                Precondition::OtherDacZero { axis } => {
                    Some((f64::from(dac[axis.index()]).abs(), None))
                }
                _ => None,
            });
            match live {
                Some((value, signed)) => LiveCheck {
                    precondition: p,
                    limit: spec.limit,
                    value: Some(value),
                    signed,
                    ok: Some(p.status(value, spec.limit).ok),
                },
                None => {
                    let known = server.iter().find(|s| s.precondition == p);
                    LiveCheck {
                        precondition: p,
                        limit: spec.limit,
                        value: known.map(|s| s.value),
                        signed: None,
                        ok: known.map(|s| s.ok),
                    }
                }
            }
        })
        .collect()
}

/// Whether the check is a reading the operator watches from the mount (a big gauge).
pub fn is_gauge(p: &Precondition) -> bool {
    matches!(
        p,
        Precondition::TransverseReading { .. }
            | Precondition::NullReading { .. }
            | Precondition::Part2Reading { .. }
    )
}
