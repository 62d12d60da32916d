//! The long measurements: settling, reading windows from the instrument's stream, reference-F
//! windows, the one-step null and the K2 sequence. Each applies its procedure event only when
//! it is complete: a measurement cut short (an abort, a crash) applies nothing.

use std::sync::Arc;

use chrono::{DateTime, TimeDelta, Utc};
use serde_json::json;
use taratura_shared::Axis;
use taratura_shared::math::K2DriftWindows;
use taratura_shared::math::coverage::coverage;
use taratura_shared::math::null::one_step_null;
use taratura_shared::math::window::{Sample, WindowStats};
use taratura_shared::procedure::{Confirmation, Event, Position, StepId};
use taratura_shared::settings::Tolerances;

use super::actions::{instrument_now, refusal};
use super::frames::{FrameTap, Second, axis_windows, midpoint};
use super::ops::{dac_words, execute, set_dacs, stream_error};
use super::session::ActiveSession;
use crate::error::ApiError;
use crate::instrument::DriverCommand;
use crate::storage::CalibrationRecord;

/// How long to wait for the reference magnetometer's next reading before giving up (wall).
const REFERENCE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(15);

/// Progress over a whole action made of phases of known length (instrument seconds).
struct Progress {
    total_s: f64,
    done_s: f64,
}

impl Progress {
    fn new(total_s: f64) -> Self {
        Progress {
            total_s: total_s.max(1e-9),
            done_s: 0.0,
        }
    }

    async fn report(&self, session: &ActiveSession, phase: &str, in_phase_s: f64, settling_s: f64) {
        let done = self.done_s + in_phase_s;
        session
            .progress(phase, done / self.total_s, self.total_s - done, settling_s)
            .await;
    }

    fn finish_phase(&mut self, length_s: f64) {
        self.done_s += length_s;
    }
}

/// A settled reading window.
struct Window {
    samples: Vec<(DateTime<Utc>, [f64; 3])>,
    dac: [i16; 3],
}

impl Window {
    fn stats(&self) -> Result<[WindowStats; 3], ApiError> {
        axis_windows(&self.samples).map_err(|e| ApiError::Conflict(e.to_string()))
    }

    /// The mean reading of axis index `i` over the window.
    fn mean(&self, i: usize) -> f64 {
        let n = self.samples.len().max(1) as f64;
        self.samples.iter().map(|(_, r)| r[i]).sum::<f64>() / n
    }

    fn time(&self) -> DateTime<Utc> {
        match (self.samples.first(), self.samples.last()) {
            (Some((first, _)), Some((last, _))) => midpoint(*first, *last),
            _ => Utc::now(),
        }
    }
}

pub(super) fn seconds(s: f64) -> TimeDelta {
    TimeDelta::microseconds((s * 1e6).round() as i64)
}

/// Waits out `settling_s` after the session's last change (a DAC change seen in the frames
/// restarts it), then averages `window_s` seconds. Reports progress as phase `phase`.
async fn read_window(
    session: &ActiveSession,
    tap: &mut FrameTap,
    progress: &Progress,
    phase: &str,
    settling_s: f64,
    window_s: f64,
) -> Result<Window, ApiError> {
    let mut second = tap.next().await.map_err(stream_error)?;
    // After a restart nothing is known of the last change: settle from now.
    let mut settle_from = session.last_change().await.unwrap_or(second.time);
    let mut dac = second.dac;
    let mut samples = Vec::new();
    // Fixed once the first settled frame is seen: a window whose settling ended before the
    // stream was read starts at the first frame read, not in the past.
    let mut window_start: Option<DateTime<Utc>> = None;
    loop {
        if second.dac != dac {
            if !samples.is_empty() {
                return Err(stream_error(super::frames::StreamError::DacChanged {
                    from: dac,
                    to: second.dac,
                }));
            }
            // Changed while settling (by another command): settle again from here.
            dac = second.dac;
            settle_from = second.time;
            window_start = None;
            session.mark_change(second.time).await;
        }
        let settled_at = settle_from + seconds(settling_s);
        if second.end() <= settled_at {
            let wait = (settled_at - second.end()).as_seconds_f64();
            let settled = (settling_s - wait).clamp(0.0, settling_s);
            progress
                .report(session, &format!("{phase}: settling"), settled, wait)
                .await;
        } else {
            let start = *window_start.get_or_insert(settled_at.max(second.time));
            let end = start + seconds(window_s);
            samples.extend(
                second
                    .samples
                    .iter()
                    .filter(|(t, _)| *t >= start && *t < end)
                    .copied(),
            );
            let covered = (second.end().min(end) - start).as_seconds_f64();
            progress
                .report(
                    session,
                    &format!("{phase}: averaging"),
                    settling_s + covered,
                    0.0,
                )
                .await;
            if second.end() >= end && !samples.is_empty() {
                return Ok(Window { samples, dac });
            }
        }
        second = tap.next().await.map_err(stream_error)?;
    }
}

/// Waits until the last change has settled (no window read).
pub async fn settle(session: &ActiveSession) -> Result<(), ApiError> {
    let t = session.record().await.procedure.config().tolerances.clone();
    let mut tap = instrument(session)?;
    let progress = Progress::new(t.settling_s);
    let Some(change) = session.last_change().await else {
        return Ok(());
    };
    let until = change + seconds(t.settling_s);
    loop {
        let second = tap.next().await.map_err(stream_error)?;
        if second.time >= until {
            return Ok(());
        }
        let wait = (until - second.time).as_seconds_f64();
        progress
            .report(session, "settling", t.settling_s - wait, wait)
            .await;
    }
}

/// Waits until the reference magnetometer has readings up to `until` (instrument time).
async fn reference_until(
    session: &ActiveSession,
    progress: &Progress,
    phase: &str,
    until: DateTime<Utc>,
) -> Result<(), ApiError> {
    let reference = session.state.reference.clone();
    let mut readings = reference.subscribe();
    let length = progress.total_s - progress.done_s;
    loop {
        let latest = reference.recent(1).last().map(|r| r.time);
        if latest.is_some_and(|t| t >= until) {
            return Ok(());
        }
        if let Some(latest) = latest {
            let left = (until - latest).as_seconds_f64();
            progress
                .report(session, phase, (length - left).max(0.0), 0.0)
                .await;
        }
        match tokio::time::timeout(REFERENCE_TIMEOUT, readings.recv()).await {
            Ok(Ok(_)) | Ok(Err(tokio::sync::broadcast::error::RecvError::Lagged(_))) => {}
            Ok(Err(_)) => return Err(ApiError::Unavailable("the reference store closed".into())),
            Err(_) => {
                return Err(ApiError::Unavailable(format!(
                    "no reading from the reference magnetometer for {} s: is it connected?",
                    REFERENCE_TIMEOUT.as_secs()
                )));
            }
        }
    }
}

/// `record`, whatever the step.
pub async fn record(session: &Arc<ActiveSession>, user: &str) -> Result<(), ApiError> {
    let record = session.record().await;
    let tolerances = record.procedure.config().tolerances.clone();
    match record.procedure.current_step_id() {
        StepId::FieldStability => field_stability(session, user, &tolerances).await,
        StepId::Null { .. } => null_position(session, user, &tolerances).await,
        StepId::ReferenceField { axis } => reference_field(session, user, axis, &tolerances).await,
        StepId::K2Baseline { .. } => k2_baseline(session, user, &tolerances).await,
        StepId::K2Measure { axis, .. } => k2_measure(session, user, axis, &tolerances).await,
        StepId::VectorPosition { number } => {
            vector_position(session, user, number, &tolerances).await
        }
        step => Err(ApiError::Conflict(format!(
            "the step '{step}' records nothing"
        ))),
    }
}

fn instrument(session: &ActiveSession) -> Result<FrameTap, ApiError> {
    Ok(FrameTap::new(session.state.instrument()?))
}

/// The storm check: the reference F over the last reference window.
async fn field_stability(
    session: &Arc<ActiveSession>,
    user: &str,
    t: &Tolerances,
) -> Result<(), ApiError> {
    let now = instrument_now(session);
    let from = now - seconds(t.reference_window_s);
    let progress = Progress::new(1.0);
    let mut samples = session.state.reference.samples(from, now);
    if samples.len() < 2 {
        // Not enough recent data yet (a reference just connected): wait for two readings.
        let until = now + TimeDelta::seconds(2);
        reference_until(session, &progress, "waiting for reference readings", until).await?;
        samples = session.state.reference.samples(from, until);
    }
    session
        .apply(user, now, Event::ReferenceF { samples }, None, |_| {})
        .await
        .map_err(refusal)?;
    Ok(())
}

/// A nulled part-1 position: the settled window and its DAC codes, dated at its middle.
async fn null_position(
    session: &Arc<ActiveSession>,
    user: &str,
    t: &Tolerances,
) -> Result<(), ApiError> {
    record_window(session, user, t, "reading window", |time, dac, readings| {
        Event::RecordPosition {
            time,
            dac,
            readings,
        }
    })
    .await
}

/// A settled reading window of the three axes, applied as the event `event` makes of it
/// (dated at the window's middle); the session then expects the window's DAC codes.
async fn record_window(
    session: &Arc<ActiveSession>,
    user: &str,
    t: &Tolerances,
    phase: &str,
    event: impl FnOnce(DateTime<Utc>, [i32; 3], [WindowStats; 3]) -> Event,
) -> Result<(), ApiError> {
    let mut tap = instrument(session)?;
    let progress = Progress::new(t.settling_s + t.reading_window_s);
    let window = read_window(
        session,
        &mut tap,
        &progress,
        phase,
        t.settling_s,
        t.reading_window_s,
    )
    .await?;
    let time = window.time();
    let dac = window.dac;
    let event = event(time, dac.map(i32::from), window.stats()?);
    session
        .apply(user, time, event, None, |record| {
            record.expected_dac = Some(dac)
        })
        .await
        .map_err(refusal)?;
    Ok(())
}

/// The reference F over both positions of `axis`: windows centred on their UT times, so the
/// session waits until the second one is complete.
async fn reference_field(
    session: &Arc<ActiveSession>,
    user: &str,
    axis: Axis,
    t: &Tolerances,
) -> Result<(), ApiError> {
    let record = session.record().await;
    let nulled = &record.procedure.k1_records().get(axis).nulled;
    let (Some(parallel), Some(antiparallel)) = (&nulled[0], &nulled[1]) else {
        return Err(ApiError::Conflict(format!(
            "reference field for {axis}: both positions must be recorded first"
        )));
    };
    let half = seconds(t.reference_window_s / 2.0);
    let from = parallel.time.min(antiparallel.time) - half;
    let until = parallel.time.max(antiparallel.time) + half;
    let now = instrument_now(session);
    let progress = Progress::new((until - now).as_seconds_f64().max(1.0));
    reference_until(
        session,
        &progress,
        "waiting for the reference F window",
        until,
    )
    .await?;
    let samples: Vec<Sample> = session.state.reference.samples(from, until);
    // A window with a hole (the reference link was down, the readings before a restart were
    // not kept) is not averaged into F: the position is measured again, and the session says
    // why.
    for (position, record) in Position::BOTH.into_iter().zip([parallel, antiparallel]) {
        let (start, end) = (record.time - half, record.time + half);
        let covered = coverage(&samples, &samples, start, end);
        if covered.complete() {
            continue;
        }
        let now = instrument_now(session);
        session
            .apply(
                user,
                now,
                Event::Remeasure {
                    step: StepId::Null { axis, position },
                },
                None,
                |_| {},
            )
            .await
            .map_err(refusal)?;
        session
            .note(
                user,
                now,
                format!(
                    "the reference F window of {axis} {position} ({} – {} UT) has no reading for \
                     {:.0} s from {} UT (at most {:.0} s may be missing): the reference link was \
                     down or its readings were lost; {axis} {position} is measured again — mount \
                     the sensor as the step asks",
                    time_of_day(start),
                    time_of_day(end),
                    covered.longest_gap_s,
                    time_of_day(covered.gap_start),
                    covered.allowed_gap_s,
                    position = position.name(),
                ),
                |_| {},
            )
            .await?;
        return Ok(());
    }
    session
        .apply(user, until, Event::ReferenceF { samples }, None, |_| {})
        .await
        .map_err(refusal)?;
    Ok(())
}

/// `HH:MM:SS` of a UT time, for the session's notes.
fn time_of_day(time: DateTime<Utc>) -> String {
    time.format("%H:%M:%S").to_string()
}

async fn k2_baseline(
    session: &Arc<ActiveSession>,
    user: &str,
    t: &Tolerances,
) -> Result<(), ApiError> {
    record_window(session, user, t, "DAC0 window", |time, dac, readings| {
        Event::K2Baseline {
            time,
            dac,
            readings,
        }
    })
    .await
}

/// One K measurement of `axis`: DAC0 → DAC+ → DAC0 → DAC− → DAC0, a settled window at each,
/// so the field's drift during the sequence can be taken out (docs/k2-drift.md).
async fn k2_measure(
    session: &Arc<ActiveSession>,
    user: &str,
    axis: Axis,
    t: &Tolerances,
) -> Result<(), ApiError> {
    let record = session.record().await;
    let plan = record.procedure.current_step().k2_plan.ok_or_else(|| {
        ApiError::Conflict(format!(
            "K2 measurement of {axis}: no DAC± plan (record the baseline first)"
        ))
    })?;
    let step = record.procedure.current_step_id();
    let StepId::K2Measure { iteration, .. } = step else {
        return Err(ApiError::Conflict(format!(
            "the step '{step}' is no K measurement"
        )));
    };
    let dac0 = record
        .procedure
        .k2_rounds()
        .get((iteration as usize).saturating_sub(1))
        .and_then(|r| r.baseline.as_ref())
        .map(|b| b.dac0[axis.index()])
        .ok_or_else(|| ApiError::Conflict(format!("K2 round {iteration} has no baseline")))?;
    let code = |c: i32| {
        i16::try_from(c)
            .map_err(|_| ApiError::Conflict(format!("DAC code {c} for {axis} is outside int16")))
    };
    let sequence = [
        ("DAC0 before", code(dac0)?),
        ("DAC+", code(plan.dac_plus)?),
        ("DAC0 between", code(dac0)?),
        ("DAC−", code(plan.dac_minus)?),
        ("DAC0 after", code(dac0)?),
    ];
    let phase_s = t.settling_s + t.reading_window_s;
    let mut progress = Progress::new(phase_s * sequence.len() as f64);
    let mut tap = instrument(session)?;
    let mut windows = Vec::with_capacity(sequence.len());
    for (name, code) in sequence {
        let mut target = [None; 3];
        target[axis.index()] = Some(code);
        set_dacs(
            session,
            &mut tap,
            user,
            target,
            &format!("K2 of {axis}: {name}"),
        )
        .await?;
        let phase = format!("{axis} at {name} ({code})");
        let window = read_window(
            session,
            &mut tap,
            &progress,
            &phase,
            t.settling_s,
            t.reading_window_s,
        )
        .await?;
        progress.finish_phase(phase_s);
        windows.push(window.stats()?[axis.index()].clone());
    }
    let [before, b_plus, between, b_minus, after] = match <[WindowStats; 5]>::try_from(windows) {
        Ok(w) => w,
        Err(_) => return Err(ApiError::Internal(anyhow::anyhow!("five windows expected"))),
    };
    let time = instrument_now(session);
    let event = Event::K2IterationMeasured {
        axis,
        time,
        dac_plus: plan.dac_plus,
        dac_minus: plan.dac_minus,
        b_plus,
        b_minus,
        drift: Some(K2DriftWindows {
            before,
            between,
            after,
        }),
    };
    session
        .apply(user, time, event, None, |_| {})
        .await
        .map_err(refusal)?;
    Ok(())
}

/// Null steps one press of Null takes at most. With the stored K1 up to 0.1 % off, the first
/// step from a reading at the edge of the range leaves 40–50 nT, the second a few hundredths
/// of a nT plus the code's rounding: two or three steps are the rule, four allow for a field
/// that moved meanwhile.
const NULL_STEPS: usize = 4;

/// Nulls the step's axis as an operator would: a one-step null from one settled second,
/// repeated on the new code's settled second until the reading is within the null tolerance
/// (at most [`NULL_STEPS`] steps, each in the session's history). A saturated axis (just
/// turned) is brought into range from the reference F first: along F the field is ±F. When
/// the nearest code itself leaves more than the tolerance (the field half-way between two
/// codes, one code ≈ K1 ≈ 2.2 nT), stepping again cannot help: the note says so, and the
/// field's own drift brings the axis within a moment later.
pub async fn null(session: &Arc<ActiveSession>, user: &str) -> Result<(), ApiError> {
    let record = session.record().await;
    let StepId::Null { axis, position } = record.procedure.current_step_id() else {
        return Err(ApiError::Conflict("the step is no null step".into()));
    };
    let t = record.procedure.config().tolerances.clone();
    let k1 = *record.procedure.k1_in_force().get(axis);
    let i = axis.index();
    let mut tap = instrument(session)?;
    let step_s = t.settling_s + 1.0;
    let mut progress = Progress::new((NULL_STEPS + 1) as f64 * step_s);
    let mut steps = 0;
    loop {
        let phase = if steps == 0 {
            "null".to_string()
        } else {
            format!("null, step {}", steps + 1)
        };
        let window = read_window(session, &mut tap, &progress, &phase, t.settling_s, 1.0).await?;
        progress.finish_phase(step_s);
        let reading = window.mean(i);
        let from = i32::from(window.dac[i]);
        let settled_dac = window.dac;
        let at = window.samples.last().map(|s| s.0);
        let within = reading.abs() <= t.null_max_nt;
        if within || steps == NULL_STEPS {
            let words = match (within, steps) {
                (true, 0) => format!(
                    "null {axis}: {reading:.2} nT at DAC {from}, already within ±{} nT",
                    t.null_max_nt
                ),
                (true, _) => format!(
                    "null {axis}: {reading:.2} nT at DAC {from}, within ±{} nT after {steps} \
                     step{}",
                    t.null_max_nt,
                    if steps == 1 { "" } else { "s" }
                ),
                (false, _) => format!(
                    "null {axis}: still {reading:.2} nT at DAC {from} after {steps} steps, \
                     outside ±{} nT: is the sensor still moving? Press Null again once it is \
                     still",
                    t.null_max_nt
                ),
            };
            if let Some(at) = at {
                session
                    .note(user, at, words, |record| {
                        record.expected_dac = Some(settled_dac)
                    })
                    .await?;
            }
            return Ok(());
        }
        let code = null_code(session, &record, axis, position, reading, from)?;
        if code == from {
            // The nearest code already: another step would set the same code.
            if let Some(at) = at {
                session
                    .note(
                        user,
                        at,
                        format!(
                            "null {axis}: DAC {from} is the nearest code and leaves {reading:.2} \
                             nT, outside ±{} nT (the field lies between two codes): press Null \
                             again in a moment, as the field drifts",
                            t.null_max_nt
                        ),
                        |record| record.expected_dac = Some(settled_dac),
                    )
                    .await?;
            }
            return Ok(());
        }
        let code = i16::try_from(code).map_err(|_| {
            ApiError::Conflict(format!(
                "null {axis}: the code {code} is outside the DAC's −32768 … 32767"
            ))
        })?;
        steps += 1;
        let applied = set_dacs(
            session,
            &mut tap,
            user,
            {
                let mut target = [None; 3];
                target[i] = Some(code);
                target
            },
            &format!("null {axis}, step {steps}"),
        )
        .await?;
        let dac = applied.dac;
        session
            .note(
                user,
                applied.time,
                format!(
                    "null {axis}, step {steps}: DAC {from} → {code} (reading was {reading:.2} nT, \
                     K1 {k1})"
                ),
                |record| record.expected_dac = Some(dac),
            )
            .await?;
    }
}

/// The code one null step sets from a settled `reading` at code `from`. Within 10 nT of the
/// range's edge the reading is clipped and says nothing of the field: the code comes from the
/// reference F instead (R = B + K1·DAC = 0 with B = ±F along the axis).
fn null_code(
    session: &ActiveSession,
    record: &CalibrationRecord,
    axis: Axis,
    position: Position,
    reading: f64,
    from: i32,
) -> Result<i32, ApiError> {
    let t = &record.procedure.config().tolerances;
    let k1 = *record.procedure.k1_in_force().get(axis);
    if reading.abs() >= t.measuring_range_nt - 10.0 {
        let f = session
            .state
            .reference
            .recent(1)
            .last()
            .map(|r| r.f_nt)
            .ok_or_else(|| {
                ApiError::Conflict(format!(
                    "null {axis}: the reading is at the edge of the measuring range and there \
                     is no reference F to estimate the field from"
                ))
            })?;
        let delta_f = record
            .procedure
            .config()
            .site_difference
            .map_or(0.0, |s| s.delta_f_nt);
        let along = match position {
            Position::Parallel => f - delta_f,
            Position::Antiparallel => -(f - delta_f),
        };
        return Ok((-along / k1).round() as i32);
    }
    Ok(one_step_null(from, reading, k1, t.measuring_range_nt)
        .map_err(|e| ApiError::Conflict(format!("null {axis}: {e}")))?
        .dac)
}

/// Part 2's mounting: acquisition restarted so the firmware auto-compensates; any axis still
/// over the part-2 limit is nulled; then the confirmation is checked on a settled second.
pub async fn orient(session: &Arc<ActiveSession>, user: &str) -> Result<(), ApiError> {
    let record = session.record().await;
    let t = record.procedure.config().tolerances.clone();
    let k1 = record.procedure.k1_in_force();
    let progress = Progress::new(2.0 * (t.settling_s + 1.0));
    progress
        .report(
            session,
            "restarting acquisition (auto-compensation)",
            0.0,
            0.0,
        )
        .await;
    let why = json!({"why": "part 2: the firmware auto-compensates on start"});
    execute(session, user, DriverCommand::Stop, why.clone()).await?;
    execute(session, user, DriverCommand::Start, why).await?;
    // Subscribed after the start: a frame still queued from before the stop would date the
    // compensation too early (with a fast simulator, by more than the settling time).
    let mut tap = instrument(session)?;
    let first: Second = tap.next().await.map_err(stream_error)?;
    session.mark_change(first.time).await;
    let mut window = read_window(
        session,
        &mut tap,
        &progress,
        "auto-compensation",
        t.settling_s,
        1.0,
    )
    .await?;
    let mut target = [None; 3];
    for axis in Axis::ALL {
        let reading = window.mean(axis.index());
        if reading.abs() > t.part2_reading_max_nt {
            let step = one_step_null(
                i32::from(window.dac[axis.index()]),
                reading,
                *k1.get(axis),
                t.measuring_range_nt,
            )
            .map_err(|e| {
                ApiError::Conflict(format!(
                    "orient for K2: {axis} reads {reading:.1} nT and cannot be nulled ({e}); turn \
                     the sensor nearer the meridian"
                ))
            })?;
            target[axis.index()] = i16::try_from(step.dac).ok();
        }
    }
    if target.iter().any(Option::is_some) {
        let before = window.dac;
        let applied = set_dacs(
            session,
            &mut tap,
            user,
            target,
            "part 2: readings within ±100 nT",
        )
        .await?;
        session
            .note(
                user,
                applied.time,
                format!(
                    "part 2: nulled after auto-compensation, DAC codes {} → {}",
                    dac_words(before),
                    dac_words(applied.dac)
                ),
                |_| {},
            )
            .await?;
        window = read_window(
            session,
            &mut tap,
            &progress,
            "after the null",
            t.settling_s,
            1.0,
        )
        .await?;
    }
    let observation = taratura_shared::procedure::Observation {
        time: window.time(),
        dac: window.dac.map(i32::from),
        reading_nt: [0, 1, 2].map(|i| window.mean(i)),
    };
    let time = observation.time;
    session
        .apply(user, time, Event::Observation(observation), None, |_| {})
        .await
        .map_err(refusal)?;
    let dac = window.dac;
    session
        .apply(
            user,
            time,
            Event::Confirm {
                confirmation: Confirmation::SensorInMeridian,
                time,
            },
            None,
            |record| record.expected_dac = Some(dac),
        )
        .await
        .map_err(refusal)?;
    Ok(())
}

/// Null steps of a scalar-calibration position before giving up (one usually does: the
/// firmware's compensation leaves each axis within 4 nT, or untouched under 2000 nT).
const VECTOR_NULL_TRIES: usize = 3;

/// A scalar-calibration position (docs/vector-calibration.md): the sensor was just set, so
/// acquisition is restarted and the firmware compensates every axis; each axis still off is
/// given its one-step null (`DAC ← DAC − round(R/K1)`, within half a code ≈ 1.1 nT) from a
/// settled second; then a settled window and the reference F over the same interval.
async fn vector_position(
    session: &Arc<ActiveSession>,
    user: &str,
    number: u32,
    t: &Tolerances,
) -> Result<(), ApiError> {
    let record = session.record().await;
    let k1 = record.procedure.k1_in_force();
    let null_s = t.settling_s + 1.0;
    let mut progress = Progress::new(null_s + t.settling_s + t.reading_window_s + 1.0);
    progress
        .report(
            session,
            &format!("position {number}: restarting acquisition (auto-compensation)"),
            0.0,
            0.0,
        )
        .await;
    let why = json!({
        "why": format!("scalar calibration position {number}: the firmware compensates on start")
    });
    execute(session, user, DriverCommand::Stop, why.clone()).await?;
    execute(session, user, DriverCommand::Start, why).await?;
    // Subscribed only now: frames from before the stop (the sensor turned, the old codes)
    // must not date the compensation, or the settling would seem long over.
    let mut tap = instrument(session)?;
    let first: Second = tap.next().await.map_err(stream_error)?;
    session.mark_change(first.time).await;
    let phase = format!("position {number}: null");
    let mut nulled = false;
    for _ in 0..VECTOR_NULL_TRIES {
        let window = read_window(session, &mut tap, &progress, &phase, t.settling_s, 1.0).await?;
        let mut target = [None; 3];
        for axis in Axis::ALL {
            let i = axis.index();
            let reading = window.mean(i);
            if reading.abs() >= t.measuring_range_nt - 10.0 {
                return Err(ApiError::Conflict(format!(
                    "scalar calibration position {number}: {axis} reads {reading:.1} nT, at the \
                     edge of the measuring range, after the firmware's compensation: is the \
                     sensor still moving? Record again once it is still"
                )));
            }
            let step = one_step_null(
                i32::from(window.dac[i]),
                reading,
                *k1.get(axis),
                t.measuring_range_nt,
            )
            .map_err(|e| {
                ApiError::Conflict(format!(
                    "scalar calibration position {number}: {axis} reads {reading:.1} nT after \
                     the firmware's compensation and cannot be nulled ({e}); is the sensor \
                     still moving? Record again"
                ))
            })?;
            if step.dac != i32::from(window.dac[i]) {
                target[i] = i16::try_from(step.dac).ok();
            }
        }
        if target.iter().all(Option::is_none) {
            nulled = true;
            break;
        }
        let before = window.dac;
        let applied = set_dacs(
            session,
            &mut tap,
            user,
            target,
            &format!("scalar calibration position {number}: every axis nulled"),
        )
        .await?;
        session
            .note(
                user,
                applied.time,
                format!(
                    "scalar calibration position {number}: nulled, DAC codes {} → {}",
                    dac_words(before),
                    dac_words(applied.dac)
                ),
                |_| {},
            )
            .await?;
    }
    if !nulled {
        // Three steps and still moving: the window's own check says by how much.
        tracing::info!(
            session = session.id,
            number,
            "the null kept changing; recording as it is"
        );
    }
    progress.finish_phase(null_s);
    let window = read_window(
        session,
        &mut tap,
        &progress,
        &format!("position {number}: reading window"),
        t.settling_s,
        t.reading_window_s,
    )
    .await?;
    progress.finish_phase(t.settling_s + t.reading_window_s);
    let (Some((first, _)), Some((last, _))) = (window.samples.first(), window.samples.last())
    else {
        return Err(ApiError::Conflict("an empty reading window".into()));
    };
    let interval = [*first, *last];
    reference_until(
        session,
        &progress,
        &format!("position {number}: waiting for the reference F"),
        interval[1],
    )
    .await?;
    let reference: Vec<Sample> = session.state.reference.samples(interval[0], interval[1]);
    let time = window.time();
    let dac = window.dac;
    let event = Event::VectorPositionRecorded {
        number,
        time,
        interval,
        dac: dac.map(i32::from),
        readings: window.stats()?,
        reference,
    };
    session
        .apply(user, time, event, None, |record| {
            record.expected_dac = Some(dac)
        })
        .await
        .map_err(refusal)?;
    Ok(())
}
