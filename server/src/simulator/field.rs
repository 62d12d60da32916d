//! The geomagnetic field at the sensor as a function of time.
//!
//! Direction fixed by the inclination I and declination D; magnitude
//! `F(t) = F + A·sin(2π(t_ut − φ)/P) + storm(t)`, where `t_ut` is the UT time in seconds. The
//! variation is along F, so the reference magnetometer sees all of it and each axis its
//! projection. Times are Unix seconds (f64) of the simulation's virtual clock.

use nalgebra::Vector3;

use super::truth::{SiteTruth, Storm};

/// Period of the storm's pulsations (s): Pc5-like, so that minute means still vary.
const STORM_PULSATION_PERIOD_S: f64 = 180.0;
/// Relative amplitude of the pulsations.
const STORM_PULSATION_FRACTION: f64 = 0.2;

/// A storm placed on the clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveStorm {
    /// Unix second it starts.
    pub start_s: f64,
    /// Its shape.
    pub storm: Storm,
}

impl ActiveStorm {
    /// Its change of F at time `t` (0 outside the storm): a half-sine envelope of the
    /// amplitude with pulsations.
    pub fn delta_f_nt(&self, t: f64) -> f64 {
        let tau = t - self.start_s;
        if !(0.0..=self.storm.duration_s).contains(&tau) {
            return 0.0;
        }
        let envelope = (std::f64::consts::PI * tau / self.storm.duration_s).sin();
        let pulsation = STORM_PULSATION_FRACTION
            * (std::f64::consts::TAU * tau / STORM_PULSATION_PERIOD_S).sin();
        self.storm.amplitude_nt * envelope * (1.0 + pulsation)
    }

    /// Whether `t` is within the storm.
    pub fn is_active(&self, t: f64) -> bool {
        (0.0..=self.storm.duration_s).contains(&(t - self.start_s))
    }
}

/// The site field.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteField {
    site: SiteTruth,
    direction: Vector3<f64>,
    storm: Option<ActiveStorm>,
}

impl SiteField {
    /// The field of a site; a storm of the truth starts `start_after_s` after `epoch_s`.
    pub fn new(site: &SiteTruth, epoch_s: f64) -> Self {
        let (i, d) = (
            site.inclination_deg.to_radians(),
            site.declination_deg.to_radians(),
        );
        Self {
            site: site.clone(),
            direction: Vector3::new(i.cos() * d.cos(), i.cos() * d.sin(), i.sin()),
            storm: site.storm.map(|storm| ActiveStorm {
                start_s: epoch_s + storm.start_after_s,
                storm,
            }),
        }
    }

    /// Unit vector of F in NED.
    pub fn direction(&self) -> Vector3<f64> {
        self.direction
    }

    /// The magnitude of F at `t` (nT).
    pub fn magnitude_nt(&self, t: f64) -> f64 {
        let s = &self.site;
        let diurnal = s.diurnal_amplitude_nt
            * (std::f64::consts::TAU * (t.rem_euclid(86_400.0) - s.diurnal_phase_s)
                / s.diurnal_period_s)
                .sin();
        let storm = self.storm.map_or(0.0, |storm| storm.delta_f_nt(t));
        s.f_nt + diurnal + storm
    }

    /// The field vector in NED at `t` (nT).
    pub fn vector_ned(&self, t: f64) -> Vector3<f64> {
        self.direction * self.magnitude_nt(t)
    }

    /// Starts (or replaces) a storm, or ends it with `None`.
    pub fn set_storm(&mut self, storm: Option<ActiveStorm>) {
        self.storm = storm;
    }

    /// The storm on the clock, if any.
    pub fn storm(&self) -> Option<ActiveStorm> {
        self.storm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 2026-01-01 00:00 UT.
    const MIDNIGHT: f64 = 1_767_225_600.0;

    #[test]
    fn diurnal_variation_peaks_at_noon_with_the_stated_amplitude() {
        let field = SiteField::new(&SiteTruth::default(), MIDNIGHT);
        assert!((field.magnitude_nt(MIDNIGHT + 43_200.0) - 46_520.0).abs() < 1e-9);
        assert!((field.magnitude_nt(MIDNIGHT) - 46_480.0).abs() < 1e-9);
        assert!((field.magnitude_nt(MIDNIGHT + 21_600.0) - 46_500.0).abs() < 1e-9);
        // Direction: I = 57°, D = 3°.
        let v = field.vector_ned(MIDNIGHT + 21_600.0);
        let h = v.x.hypot(v.y);
        assert!((v.z.atan2(h).to_degrees() - 57.0).abs() < 1e-9);
        assert!((v.y.atan2(v.x).to_degrees() - 3.0).abs() < 1e-9);
    }

    #[test]
    fn storm_changes_f_only_while_it_lasts() {
        let site = SiteTruth {
            diurnal_amplitude_nt: 0.0,
            storm: Some(Storm {
                amplitude_nt: -400.0,
                start_after_s: 100.0,
                duration_s: 1000.0,
            }),
            ..SiteTruth::default()
        };
        let field = SiteField::new(&site, MIDNIGHT);
        assert_eq!(field.magnitude_nt(MIDNIGHT + 50.0), 46_500.0);
        assert_eq!(field.magnitude_nt(MIDNIGHT + 1200.0), 46_500.0);
        // Mid-storm: envelope 1, pulsation sin(2π·500/180).
        let pulse = 1.0 + 0.2 * (std::f64::consts::TAU * 500.0 / 180.0).sin();
        let mid = field.magnitude_nt(MIDNIGHT + 600.0);
        assert!((mid - (46_500.0 - 400.0 * pulse)).abs() < 1e-9, "{mid}");
        let storm = field.storm().expect("storm placed");
        assert!(storm.is_active(MIDNIGHT + 600.0) && !storm.is_active(MIDNIGHT + 99.0));
    }
}
