//! A compensation DAC and how the instrument's digital filter sees its steps.
//!
//! The coil field follows a new DAC code at once; the *output* does not. For a step of
//! `Δ` codes at `t0` (field `ΔF = K1_true·Δ`), the filtered compensation field at `t ≥ t0`
//! has moved by
//!
//! ```text
//! ΔF·(1 − e^(−τ/T)) + [|ΔF| > threshold] · f·ΔF·e^(−τ/T)·sin(2πτ/P),   τ = t − t0
//! ```
//!
//! (see [`SettlingTruth`]); steps superpose. Samples stamped before `t0` see the old code. A
//! step is forgotten (folded into the base code) once its transient is below 1e-20 of it.

use serde::{Deserialize, Serialize};

use super::truth::SettlingTruth;

/// A remembered DAC change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DacStep {
    time_s: f64,
    codes: f64,
}

/// One axis' compensation DAC. Serialised whole (steps included) so that a simulator resumed
/// from its saved state (`persist`) sees a step made just before the restart still settle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DacChannel {
    /// The code before every remembered step.
    base_code: i16,
    steps: Vec<DacStep>,
    code: i16,
}

impl DacChannel {
    /// A DAC settled at `code`.
    pub fn new(code: i16) -> Self {
        Self {
            base_code: code,
            steps: Vec::new(),
            code,
        }
    }

    /// The code now set.
    pub fn code(&self) -> i16 {
        self.code
    }

    /// Sets the code at time `t` (Unix s); the output settles as described in the module docs.
    pub fn set(&mut self, code: i16, t: f64, settling: &SettlingTruth) {
        self.forget_settled(t, settling);
        if code == self.code {
            return;
        }
        self.steps.push(DacStep {
            time_s: t,
            codes: f64::from(code) - f64::from(self.code),
        });
        self.code = code;
    }

    /// Whether the channel can be what `set` makes: finite step times, whole step sizes that
    /// add up from the base code to the code. A saved channel that is not is corrupt.
    pub fn is_consistent(&self) -> bool {
        let mut code = f64::from(self.base_code);
        for step in &self.steps {
            if !step.time_s.is_finite() || step.codes.fract() != 0.0 {
                return false;
            }
            code += step.codes;
        }
        code == f64::from(self.code)
    }

    /// Whether the output may still be disturbed by a step at `t` (a step within 50 time
    /// constants, or 1 s).
    pub fn is_settling(&self, t: f64, settling: &SettlingTruth) -> bool {
        let horizon = forget_after_s(settling);
        self.steps
            .iter()
            .any(|step| t >= step.time_s && t - step.time_s < horizon)
    }

    /// The compensation field the output sees at time `t` (nT), `K1_true·DAC` once settled.
    pub fn filtered_field_nt(&self, t: f64, k1_true: f64, settling: &SettlingTruth) -> f64 {
        let mut codes = f64::from(self.base_code);
        let mut ringing_nt = 0.0;
        for step in &self.steps {
            let tau = t - step.time_s;
            if tau < 0.0 {
                continue;
            }
            let decay = if settling.time_constant_s > 0.0 {
                (-tau / settling.time_constant_s).exp()
            } else {
                0.0
            };
            codes += step.codes * (1.0 - decay);
            let step_nt = k1_true * step.codes;
            if step_nt.abs() > settling.ringing_threshold_nt {
                ringing_nt += settling.ringing_fraction
                    * step_nt
                    * decay
                    * (std::f64::consts::TAU * tau / settling.ringing_period_s).sin();
            }
        }
        k1_true * codes + ringing_nt
    }

    fn forget_settled(&mut self, t: f64, settling: &SettlingTruth) {
        let horizon = forget_after_s(settling);
        let mut base = f64::from(self.base_code);
        self.steps.retain(|step| {
            let keep = t - step.time_s < horizon;
            if !keep {
                base += step.codes;
            }
            keep
        });
        // Sums of integer code differences starting from an int16 code stay integers in range.
        self.base_code = base.round().clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16;
    }
}

/// After this long (s) a step's transient is below e^(−50) of it.
fn forget_after_s(settling: &SettlingTruth) -> f64 {
    (50.0 * settling.time_constant_s).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const K1: f64 = -2.15;

    #[test]
    fn settled_channel_gives_k1_times_code() {
        let dac = DacChannel::new(-1000);
        assert_eq!(
            dac.filtered_field_nt(5.0, K1, &SettlingTruth::default()),
            2150.0
        );
    }

    #[test]
    fn a_step_approaches_exponentially_and_rings_then_settles() {
        let settling = SettlingTruth::default();
        let mut dac = DacChannel::new(0);
        dac.set(1700, 100.0, &settling);
        assert_eq!(dac.code(), 1700);
        let full = K1 * 1700.0;
        // Before the step: old code. At the step: nothing has moved yet.
        assert_eq!(dac.filtered_field_nt(99.9, K1, &settling), 0.0);
        assert_eq!(dac.filtered_field_nt(100.0, K1, &settling), 0.0);
        // One time constant later: 1 − 1/e of the step plus the ringing term.
        let tau: f64 = 0.8;
        let expected = full * (1.0 - (-1.0f64).exp())
            + 0.05 * full * (-1.0f64).exp() * (std::f64::consts::TAU * tau / 1.2).sin();
        let got = dac.filtered_field_nt(100.0 + tau, K1, &settling);
        assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
        assert!(dac.is_settling(100.8, &settling));
        // After 10 s (the procedure's default exclusion): within 0.2 nT of 3655 nT.
        let err10 = (dac.filtered_field_nt(110.0, K1, &settling) - full).abs();
        assert!(err10 < 0.2 && err10 > 0.0, "{err10}");
        // After 20 s: settled to well below the noise.
        assert!((dac.filtered_field_nt(120.0, K1, &settling) - full).abs() < 1e-6);
        assert!(!dac.is_settling(150.0, &settling));
    }

    #[test]
    fn small_steps_do_not_ring_and_steps_superpose() {
        let settling = SettlingTruth::default();
        let mut dac = DacChannel::new(10);
        dac.set(20, 0.0, &settling); // 21.5 nT: below 150 nT, no ringing
        let at = |t: f64| dac.filtered_field_nt(t, K1, &settling);
        let expected = K1 * (10.0 + 10.0 * (1.0 - (-1.0f64).exp()));
        assert!((at(0.8) - expected).abs() < 1e-9);
        let mut dac2 = dac.clone();
        dac2.set(10, 0.4, &settling); // back before settled
        let e1 = (-0.8f64 / 0.8).exp();
        let e2 = (-0.4f64 / 0.8).exp();
        let expected = K1 * (10.0 + 10.0 * (1.0 - e1) - 10.0 * (1.0 - e2));
        assert!((dac2.filtered_field_nt(0.8, K1, &settling) - expected).abs() < 1e-9);
    }

    #[test]
    fn old_steps_are_folded_into_the_base_code() {
        let settling = SettlingTruth::default();
        let mut dac = DacChannel::new(0);
        dac.set(500, 0.0, &settling);
        dac.set(700, 1000.0, &settling);
        assert_eq!(dac.steps.len(), 1);
        assert_eq!(dac.base_code, 500);
        assert_eq!(dac.filtered_field_nt(2000.0, K1, &settling), K1 * 700.0);
    }

    #[test]
    fn zero_time_constant_steps_at_once() {
        let settling = SettlingTruth {
            time_constant_s: 0.0,
            ..SettlingTruth::default()
        };
        let mut dac = DacChannel::new(0);
        dac.set(1700, 5.0, &settling);
        assert_eq!(dac.filtered_field_nt(5.0, K1, &settling), K1 * 1700.0);
    }
}
