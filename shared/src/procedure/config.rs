//! How a procedure is set up: axis orders, tolerances, the instrument's coefficients at the
//! start and the site difference.

use serde::{Deserialize, Serialize};

use super::error::ProcedureError;
use super::per_axis::PerAxis;
use crate::Axis;
use crate::coefficients::Coefficients;
use crate::settings::Tolerances;

/// Difference of total field between the reference magnetometer's pillar and the sensor
/// (`F_ref − F_sensor`), measured beforehand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SiteDifference {
    /// ΔF (nT).
    pub delta_f_nt: f64,
    /// Its standard uncertainty (nT).
    pub u_nt: f64,
}

/// The orientation counts a scalar calibration offers: `6·k` level positions with `k` = 2, 4
/// and 8 headings per face (`crate::vector::level_positions`).
pub const VECTOR_ORIENTATIONS: [usize; 3] = [12, 24, 48];

/// The optional scalar calibration after part 2 (docs/vector-calibration.md): the sensor set in
/// `orientations` level positions, a settled window in each, and a fit of the nine parameters.
/// Its result is shown and exported, never written to the instrument.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VectorConfig {
    /// How many positions: 12, 24 (the cube rotations) or 48.
    pub orientations: usize,
    /// The instrument's coefficients at the start, for the `.def` fields the fit would change
    /// (offsets and non-orthogonality terms are not changed by the session, so these are the
    /// ones in force; K1 comes from the procedure's writes).
    #[serde(default)]
    pub coefficients: Option<Coefficients>,
}

impl VectorConfig {
    /// `orientations` positions, without the instrument's coefficients.
    pub fn new(orientations: usize) -> Self {
        VectorConfig {
            orientations,
            coefficients: None,
        }
    }

    /// Headings per face of the level positions.
    pub fn headings_per_face(&self) -> usize {
        self.orientations / 6
    }

    /// The positions to set, in order.
    pub fn positions(&self) -> Vec<crate::vector::LevelPosition> {
        crate::vector::level_positions(self.headings_per_face())
    }
}

fn default_k1_order() -> Vec<Axis> {
    // The report calibrates Z first, then X and Y.
    vec![Axis::Z, Axis::X, Axis::Y]
}

fn default_k2_order() -> Vec<Axis> {
    Axis::ALL.to_vec()
}

fn yes() -> bool {
    true
}

fn default_observation_age() -> f64 {
    30.0
}

/// Configuration of a procedure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcedureConfig {
    /// Axes of part 1, in order (default Z, X, Y). Axes left out keep their stored K1.
    #[serde(default = "default_k1_order")]
    pub k1_axis_order: Vec<Axis>,
    /// Axes of part 2, in order (default X, Y, Z). Axes left out keep their stored K2.
    #[serde(default = "default_k2_order")]
    pub k2_axis_order: Vec<Axis>,
    #[serde(default)]
    pub tolerances: Tolerances,
    /// K1 in the instrument at the start (its `.def`), nT/code: used for the null hints
    /// until part 1 writes new values.
    pub k1_stored: PerAxis<f64>,
    /// K2 in the instrument at the start.
    pub k2_stored: PerAxis<f64>,
    /// Site difference ΔF; `None` when not measured (taken as 0, not as an uncertainty).
    #[serde(default)]
    pub site_difference: Option<SiteDifference>,
    /// Start with the storm check on recent reference data.
    #[serde(default = "yes")]
    pub check_field_before_start: bool,
    /// Plan part 3 (it can still be skipped).
    #[serde(default = "yes")]
    pub comparison: bool,
    /// An alignment is confirmed only on an observation at most this old (s).
    #[serde(default = "default_observation_age")]
    pub observation_max_age_s: f64,
    /// The scalar calibration after part 2; `None`: not planned (the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vector: Option<VectorConfig>,
}

impl ProcedureConfig {
    /// Defaults for everything but the instrument's current coefficients.
    pub fn new(k1_stored: PerAxis<f64>, k2_stored: PerAxis<f64>) -> Self {
        ProcedureConfig {
            k1_axis_order: default_k1_order(),
            k2_axis_order: default_k2_order(),
            tolerances: Tolerances::default(),
            k1_stored,
            k2_stored,
            site_difference: None,
            check_field_before_start: true,
            comparison: true,
            observation_max_age_s: default_observation_age(),
            vector: None,
        }
    }

    /// Refuse a configuration the procedure cannot run with, naming the field.
    pub fn validate(&self) -> Result<(), ProcedureError> {
        let bad = |msg: String| Err(ProcedureError::InvalidConfig(msg));
        for (name, order) in [
            ("k1_axis_order", &self.k1_axis_order),
            ("k2_axis_order", &self.k2_axis_order),
        ] {
            if order.is_empty() {
                return bad(format!("{name} is empty"));
            }
            for (i, axis) in order.iter().enumerate() {
                if order[..i].contains(axis) {
                    return bad(format!("{name} lists {axis} twice"));
                }
            }
        }
        for axis in Axis::ALL {
            for (name, value) in [
                ("k1_stored", *self.k1_stored.get(axis)),
                ("k2_stored", *self.k2_stored.get(axis)),
            ] {
                if !value.is_finite() || value == 0.0 {
                    return bad(format!(
                        "{name}.{} must be a finite non-zero number, got {value}",
                        axis.name().to_lowercase()
                    ));
                }
            }
        }
        let t = &self.tolerances;
        for (name, value) in [
            ("tolerances.transverse_max_nt", t.transverse_max_nt),
            ("tolerances.null_max_nt", t.null_max_nt),
            ("tolerances.field_range_max_nt", t.field_range_max_nt),
            ("tolerances.k_tolerance", t.k_tolerance),
            ("tolerances.part2_reading_max_nt", t.part2_reading_max_nt),
            ("tolerances.measuring_range_nt", t.measuring_range_nt),
            ("tolerances.settling_s", t.settling_s),
            ("tolerances.reading_window_s", t.reading_window_s),
            ("tolerances.reference_window_s", t.reference_window_s),
            ("tolerances.reading_resolution_nt", t.reading_resolution_nt),
            ("tolerances.coefficient_match_rel", t.coefficient_match_rel),
            ("tolerances.vector_null_max_nt", t.vector_null_max_nt),
            (
                "tolerances.vector_direction_max_deg",
                t.vector_direction_max_deg,
            ),
            ("observation_max_age_s", self.observation_max_age_s),
        ] {
            if !value.is_finite() || value < 0.0 {
                return bad(format!("{name} must be a finite number ≥ 0, got {value}"));
            }
        }
        if t.k2_step_codes <= 0 {
            return bad(format!(
                "tolerances.k2_step_codes must be positive, got {}",
                t.k2_step_codes
            ));
        }
        if t.k2_max_iterations == 0 {
            return bad("tolerances.k2_max_iterations must be at least 1".to_string());
        }
        if let Some(vector) = &self.vector
            && !VECTOR_ORIENTATIONS.contains(&vector.orientations)
        {
            return bad(format!(
                "vector.orientations must be one of {VECTOR_ORIENTATIONS:?} (level positions, \
                 2, 4 or 8 headings on each of the six faces), got {}",
                vector.orientations
            ));
        }
        if let Some(sd) = self.site_difference
            && (!sd.delta_f_nt.is_finite() || !sd.u_nt.is_finite() || sd.u_nt < 0.0)
        {
            return bad(format!(
                "site_difference must be finite with u ≥ 0, got ΔF {} ± {}",
                sd.delta_f_nt, sd.u_nt
            ));
        }
        Ok(())
    }
}
