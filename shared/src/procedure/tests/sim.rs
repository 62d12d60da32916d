//! A simulated LEMI-025 on a calibration pillar, from a known truth, and an operator driving
//! the procedure with it.
//!
//! Truth model (the one of `math::k1` and `math::k2`): the field at the sensor is the reference
//! total field minus the site difference; per axis the instrument shows
//! `(B_axis + K1_true·DAC)·K2_stored/K2_true` plus a little noise, and for a few seconds after a
//! DAC change a decaying transient that the settling time must exclude.

use chrono::{DateTime, Utc};

use crate::Axis;
use crate::math::drift::K2DriftWindows;
use crate::math::window::{Sample, WindowStats, reading_window};
use crate::procedure::{
    Confirmation, Event, Observation, Outcome, PerAxis, Position, Procedure, ProcedureConfig,
    SiteDifference, StepId,
};
use crate::vector::VectorModel;

pub const T0: i64 = 1_426_068_000; // 2015-03-11 10:00 UT

pub fn time(seconds: i64) -> DateTime<Utc> {
    DateTime::from_timestamp(T0 + seconds, 0).expect("valid time")
}

/// The instrument's coefficients at the start: the seed report's `.def`.
pub fn seed_k1() -> PerAxis<f64> {
    PerAxis::from_array([
        2.116_683_959_960_94,
        2.177_900_791_168_21,
        -2.149_644_613_265_99,
    ])
}

pub fn seed_k2() -> PerAxis<f64> {
    PerAxis::from_array([
        -9.332_699_846_709_15e-5,
        -9.613_651_491_235_94e-5,
        9.487_177_885_603_16e-5,
    ])
}

#[derive(Debug, Clone)]
pub struct Truth {
    pub k1: PerAxis<f64>,
    pub k2: PerAxis<f64>,
    /// Mean reference total field (nT) and its slow variation.
    pub f0_nt: f64,
    pub f_amplitude_nt: f64,
    pub f_period_s: f64,
    pub delta_f_nt: f64,
    /// Part 1: transverse field on the two other axes, per calibrated axis and position.
    pub transverse_nt: PerAxis<[[f64; 2]; 2]>,
    /// Part 2: direction of F in sensor axes (meridian orientation, unit vector).
    pub meridian_direction: [f64; 3],
    pub reading_noise_nt: f64,
    pub reference_noise_nt: f64,
    /// Part 2: a linear drift of the field along each sensor axis (nT/s, instrument order),
    /// on top of the reference field's variation.
    pub meridian_drift_nt_per_s: [f64; 3],
    /// The scalar calibration's level positions: the triad's offsets and non-orthogonality
    /// (scale 1: the scale factors come from K1), applied to the field in those positions.
    pub sensor: VectorModel,
}

impl Truth {
    /// K1 true a few hundred ppm from the stored values (K1z negative), K2 true
    /// `k2_stored / k2_ratio` so that `K2_stored/K2_true = k2_ratio`.
    pub fn new(k2_ratio: f64) -> Truth {
        let stored = seed_k2();
        let norm = (0.454f64.powi(2) + 0.0006f64.powi(2) + 0.891f64.powi(2)).sqrt();
        Truth {
            k1: PerAxis::from_array([2.118_05, 2.176_72, -2.150_83]),
            k2: stored.map(|_, k2| k2 / k2_ratio),
            f0_nt: 46_890.0,
            f_amplitude_nt: 2.0,
            f_period_s: 7200.0,
            delta_f_nt: 1.5,
            transverse_nt: PerAxis::from_array([
                [[35.0, -60.0], [-20.0, 45.0]],
                [[12.0, 70.0], [-55.0, -8.0]],
                [[-40.0, 25.0], [30.0, -65.0]],
            ]),
            meridian_direction: [0.454 / norm, 0.0006 / norm, 0.891 / norm],
            reading_noise_nt: 0.01,
            reference_noise_nt: 0.05,
            meridian_drift_nt_per_s: [0.0; 3],
            sensor: VectorModel {
                scale: [1.0; 3],
                offset_nt: [2.0, -1.5, 1.0],
                non_orthogonality_arcmin: [1.2, -0.8, 0.5],
            },
        }
    }

    /// The inclination of the field (degrees): the meridian direction's.
    pub fn inclination_deg(&self) -> f64 {
        let [x, y, z] = self.meridian_direction;
        z.atan2(x.hypot(y)).to_degrees()
    }

    pub fn f_reference(&self, t: f64) -> f64 {
        self.f0_nt + self.f_amplitude_nt * (2.0 * std::f64::consts::PI * t / self.f_period_s).sin()
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mounting {
    Part1 {
        axis: Axis,
        position: Position,
    },
    Meridian,
    /// A level position of the scalar calibration: the field's direction in the orthogonal
    /// frame of the triad.
    Level([f64; 3]),
}

#[derive(Debug, Clone)]
pub struct Sim {
    pub truth: Truth,
    pub now: i64,
    pub dac: [i32; 3],
    pub k1_stored: PerAxis<f64>,
    pub k2_stored: PerAxis<f64>,
    pub mounting: Mounting,
    pub dac_changes: Vec<DateTime<Utc>>,
    /// The codes before the latest change (for the transient).
    pub dac_before: [i32; 3],
    pub settling_s: i64,
    pub window_s: i64,
    /// Run each K measurement as DAC0 → DAC+ → DAC0 → DAC− → DAC0 and send the DAC0 windows.
    pub k2_drift_windows: bool,
    rng: u64,
}

impl Sim {
    pub fn new(truth: Truth) -> Sim {
        Sim {
            truth,
            now: 0,
            dac: [0; 3],
            k1_stored: seed_k1(),
            k2_stored: seed_k2(),
            mounting: Mounting::Meridian,
            dac_changes: Vec::new(),
            dac_before: [0; 3],
            settling_s: 10,
            window_s: 60,
            k2_drift_windows: false,
            rng: 0x9E37_79B9_7F4A_7C15,
        }
    }

    /// Uniform in [−1, 1] (xorshift64).
    fn noise(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    pub fn config(&self) -> ProcedureConfig {
        let mut config = ProcedureConfig::new(seed_k1(), seed_k2());
        config.site_difference = Some(SiteDifference {
            delta_f_nt: self.truth.delta_f_nt,
            u_nt: 0.2,
        });
        config
    }

    /// Field along each sensor axis at time `t` (s).
    pub fn field(&self, t: f64) -> [f64; 3] {
        let f = self.truth.f_reference(t) - self.truth.delta_f_nt;
        match self.mounting {
            Mounting::Part1 { axis, position } => {
                let tr = self.truth.transverse_nt.get(axis)[position.index()];
                let along = (f * f - tr[0] * tr[0] - tr[1] * tr[1]).sqrt();
                let mut b = [0.0; 3];
                b[axis.index()] = match position {
                    Position::Parallel => along,
                    Position::Antiparallel => -along,
                };
                let [a, c] = axis.transverse();
                b[a.index()] = tr[0];
                b[c.index()] = tr[1];
                b
            }
            Mounting::Meridian => {
                let mut b = self.truth.meridian_direction.map(|d| d * f);
                for (b, rate) in b.iter_mut().zip(self.truth.meridian_drift_nt_per_s) {
                    *b += rate * t;
                }
                b
            }
            Mounting::Level(direction) => self.truth.sensor.distort(direction.map(|d| d * f)),
        }
    }

    /// The readings shown at time `t`, with noise and the transient after a DAC change.
    fn readings_at(&mut self, t: i64) -> [f64; 3] {
        let b = self.field(t as f64);
        // The output follows a DAC change with a 1 s lag: the old residual decays into the
        // new one (a 1700-code step leaves ≈ 0.16 nT after 10 s).
        let since_change = self
            .dac_changes
            .last()
            .filter(|c| **c <= time(t))
            .map(|c| (time(t) - *c).as_seconds_f64());
        let mut r = [0.0; 3];
        for axis in Axis::ALL {
            let i = axis.index();
            let k1 = self.truth.k1.get(axis);
            let residual = b[i] + k1 * f64::from(self.dac[i]);
            let transient = match since_change {
                Some(s) => k1 * f64::from(self.dac_before[i] - self.dac[i]) * (-s).exp(),
                None => 0.0,
            };
            r[i] = residual * self.k2_stored.get(axis) / self.truth.k2.get(axis)
                + transient
                + self.truth.reading_noise_nt * self.noise();
        }
        r
    }

    pub fn advance(&mut self, seconds: i64) {
        self.now += seconds;
    }

    pub fn set_dac(&mut self, axis: Axis, code: i32) {
        if self.dac[axis.index()] != code {
            self.dac_before = self.dac;
            self.dac[axis.index()] = code;
            self.dac_changes.push(time(self.now));
        }
    }

    pub fn observe(&mut self) -> Observation {
        Observation {
            time: time(self.now),
            dac: self.dac,
            reading_nt: self.readings_at(self.now),
        }
    }

    /// 1 Hz samples for settling + window seconds from now, reduced with the settling rule.
    /// Returns the UT time in the middle of the kept window and the three windows.
    pub fn read_windows(&mut self) -> (DateTime<Utc>, [WindowStats; 3]) {
        let start = self.now;
        let end = start + self.settling_s + self.window_s;
        let mut samples: [Vec<Sample>; 3] = Default::default();
        for t in start + 1..=end {
            let r = self.readings_at(t);
            for i in 0..3 {
                samples[i].push(Sample::new(time(t), r[i]));
            }
        }
        self.now = end;
        let windows = samples.map(|s| {
            reading_window(
                "simulated reading",
                &s,
                &self.dac_changes,
                time(start),
                time(end),
                self.settling_s as f64,
                10,
            )
            .expect("settled samples")
        });
        let mid = windows[0].first + (windows[0].last - windows[0].first) / 2;
        (mid, windows)
    }

    /// Reference total field every 5 s over `[from, to]` (s).
    pub fn reference(&mut self, from: i64, to: i64) -> Vec<Sample> {
        (from..=to)
            .step_by(5)
            .map(|t| {
                let f =
                    self.truth.f_reference(t as f64) + self.truth.reference_noise_nt * self.noise();
                Sample::new(time(t), f)
            })
            .collect()
    }

    /// The firmware's auto-compensation with the stored K1.
    pub fn auto_compensate(&mut self) {
        let b = self.field(self.now as f64);
        for axis in Axis::ALL {
            let code = (-b[axis.index()] / self.k1_stored.get(axis)).round() as i32;
            self.set_dac(axis, code);
        }
    }
}

/// The instrument keeps coefficients as 32-bit floats.
pub fn as_f32(v: f64) -> f64 {
    v as f32 as f64
}

/// An operator doing the current step with the simulated instrument, correctly.
pub fn do_step(p: &mut Procedure, sim: &mut Sim) -> Outcome {
    let step = p.current_step_id();
    let tolerance_null = p.config().tolerances.null_max_nt;
    match step {
        StepId::FieldStability => {
            let samples = sim.reference(sim.now - 3600, sim.now);
            p.apply(Event::ReferenceF { samples }).expect("quiet field")
        }
        StepId::Align { axis, position } => {
            sim.mounting = Mounting::Part1 { axis, position };
            for other in axis.transverse() {
                sim.set_dac(other, 0);
            }
            // Start from the auto-compensated code for this axis.
            let b = sim.field(sim.now as f64);
            let code = (-b[axis.index()] / sim.k1_stored.get(axis)).round() as i32;
            sim.set_dac(axis, code);
            sim.advance(sim.settling_s);
            let obs = sim.observe();
            p.apply(Event::Observation(obs)).expect("observation");
            p.apply(Event::Confirm {
                confirmation: Confirmation::SensorAligned { axis, position },
                time: time(sim.now),
            })
            .expect("aligned")
        }
        StepId::Null { axis, .. } => {
            // Follow the one-step null until the reading is within tolerance; when the field
            // sits between two codes, wait for it to drift.
            for _ in 0..40 {
                sim.advance(sim.settling_s);
                let obs = sim.observe();
                let outcome = p.apply(Event::Observation(obs)).expect("observation");
                let Outcome::Observed { suggested_null, .. } = outcome else {
                    panic!("observation gave {outcome:?}");
                };
                if obs.reading_nt[axis.index()].abs() <= tolerance_null * 0.9 {
                    break;
                }
                let next = suggested_null.expect("reading in range").dac;
                if next == sim.dac[axis.index()] {
                    sim.advance(60);
                } else {
                    sim.set_dac(axis, next);
                }
            }
            let (time, readings) = sim.read_windows();
            p.apply(Event::RecordPosition {
                time,
                dac: sim.dac,
                readings,
            })
            .expect("nulled position")
        }
        StepId::ReferenceField { .. } => {
            let samples = sim.reference(sim.now - 1800, sim.now + 200);
            sim.advance(200);
            p.apply(Event::ReferenceF { samples }).expect("reference")
        }
        StepId::WriteK1 => {
            let results = p.results();
            let written = PerAxis::from_fn(|axis| match results.k1.get(axis) {
                Some(r) => as_f32(r.k1),
                None => *sim.k1_stored.get(axis),
            });
            sim.k1_stored = written;
            p.apply(Event::K1Written {
                time: time(sim.now),
                k1: written,
            })
            .expect("K1 written")
        }
        StepId::K2Orient => {
            sim.mounting = Mounting::Meridian;
            sim.auto_compensate();
            sim.advance(sim.settling_s);
            // As the server does: the confirmation is checked on a settled observation.
            let observation = sim.observe();
            p.apply(Event::Observation(observation))
                .expect("observation");
            p.apply(Event::Confirm {
                confirmation: Confirmation::SensorInMeridian,
                time: time(sim.now),
            })
            .expect("oriented")
        }
        StepId::K2Baseline { .. } => {
            let (time, readings) = sim.read_windows();
            p.apply(Event::K2Baseline {
                time,
                dac: sim.dac,
                readings,
            })
            .expect("baseline")
        }
        StepId::K2Measure { axis, .. } => {
            let plan = p.current_step().k2_plan.expect("a plan for the axis");
            let i = axis.index();
            let before = sim
                .k2_drift_windows
                .then(|| sim.read_windows().1[i].clone());
            sim.set_dac(axis, plan.dac_plus);
            let (_, plus) = sim.read_windows();
            let between = sim.k2_drift_windows.then(|| {
                sim.set_dac(axis, plan.dac0);
                sim.read_windows().1[i].clone()
            });
            sim.set_dac(axis, plan.dac_minus);
            let (t, minus) = sim.read_windows();
            sim.set_dac(axis, plan.dac0);
            let drift = match (before, between) {
                (Some(before), Some(between)) => Some(K2DriftWindows {
                    before,
                    between,
                    after: sim.read_windows().1[i].clone(),
                }),
                _ => None,
            };
            p.apply(Event::K2IterationMeasured {
                axis,
                time: t,
                dac_plus: plan.dac_plus,
                dac_minus: plan.dac_minus,
                b_plus: plus[i].clone(),
                b_minus: minus[i].clone(),
                drift,
            })
            .expect("K measured")
        }
        StepId::WriteK2 { iteration } => {
            let round = &p.k2_rounds()[iteration as usize - 1];
            let written = PerAxis::from_fn(|axis| match round.measurements.get(axis) {
                Some(m) if !m.within_tolerance => as_f32(m.k2_new),
                _ => *sim.k2_stored.get(axis),
            });
            sim.k2_stored = written;
            // Stop → write → start: the firmware compensates again.
            sim.auto_compensate();
            p.apply(Event::K2Written {
                time: time(sim.now),
                k2: written,
            })
            .expect("K2 written")
        }
        StepId::VectorPosition { number } => {
            let position = p.current_step().vector_position.expect("a position to set");
            assert_eq!(position.number, number as usize);
            sim.mounting = Mounting::Level(position.field_direction(sim.truth.inclination_deg()));
            // Stop → start: the firmware compensates every axis with the stored K1; the server
            // then settles, reads a second, nulls what is left and settles again.
            sim.auto_compensate();
            sim.advance(sim.settling_s + 1);
            let start = sim.now;
            let (time, readings) = sim.read_windows();
            let interval = [readings[0].first, readings[0].last];
            let reference = sim.reference(start, sim.now);
            p.apply(Event::VectorPositionRecorded {
                number,
                time,
                interval,
                dac: sim.dac,
                readings,
                reference,
            })
            .expect("position recorded")
        }
        StepId::Comparison => p.apply(Event::SkipComparison).expect("skip"),
        StepId::Done | StepId::Aborted => panic!("nothing to do at {step}"),
    }
}

/// Do steps until `stop(step)` holds for the current step (or the procedure is done).
pub fn drive_until(p: &mut Procedure, sim: &mut Sim, stop: impl Fn(StepId) -> bool) {
    for _ in 0..200 {
        let step = p.current_step_id();
        if stop(step) || step == StepId::Done {
            return;
        }
        do_step(p, sim);
    }
    panic!("the procedure did not reach the stop step");
}
