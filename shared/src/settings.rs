//! Tolerances and timing of the calibration procedure.
//!
//! Every limit the seed report states is a setting here, defaulting to the report's value, so an
//! observatory can tighten or relax one without touching the code. Values the report leaves open
//! (settling time, window lengths, display resolution, iteration limit) have documented defaults.

use serde::{Deserialize, Serialize};

/// Limits and timings used by the math and by the guided procedure.
///
/// Deserialising accepts a partial object: a missing key takes its default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Tolerances {
    /// Part 1: the two axes transverse to the one under calibration must read within ±this
    /// (nT) for the alignment to be good. Report: ±100 nT.
    pub transverse_max_nt: f64,
    /// Part 1: the axis under calibration is nulled when it reads within ±this (nT).
    /// Report: ±1 nT.
    pub null_max_nt: f64,
    /// Storm check: the range (max − min) of the reference total field over the whole
    /// procedure must not exceed this (nT). Report: 2000 nT ("non varino più di ±2000 nT").
    pub field_range_max_nt: f64,
    /// Part 2: a calibration is good when |K − 1| ≤ this. Report: 0.0005.
    pub k_tolerance: f64,
    /// Part 2: DAC step either side of DAC0, in codes. Report: 1700.
    pub k2_step_codes: i32,
    /// Part 2: at DAC0 all three readings must be within ±this (nT). Report: ±100 nT.
    pub part2_reading_max_nt: f64,
    /// The instrument's measuring range of the residual: ±this (nT). Report (table 2): ±4000 nT.
    pub measuring_range_nt: f64,
    /// Samples within this many seconds after a DAC change are discarded. The report only says
    /// the firmware filter is valid for changes under 150 nT in 0.5 s and a part-2 step is
    /// ≈ 3600 nT; 10 s leaves the 3.72 Hz FIR filter and the feedback loop ample time.
    pub settling_s: f64,
    /// Length of a reading window (s) averaged for a null position or a part-2 level. The report
    /// does not give one; 60 s of 1 Hz data gives a standard error well under 0.01 nT.
    pub reading_window_s: f64,
    /// Length of the reference total-field window (s), centred on the UT time of a part-1
    /// record. The report says "the minutes of the measurement"; 5 minutes holds five one-minute
    /// values of an observatory reference (IAGA-2002 minute data) or 300 one-second values.
    pub reference_window_s: f64,
    /// At least this many reference samples must fall in a reference window (2 gives a standard
    /// deviation).
    pub reference_min_samples: usize,
    /// Display resolution of the instrument's readings (nT); its rectangular standard
    /// uncertainty (resolution/√12) is the floor of a reading's uncertainty. Report (table 2):
    /// 0.01 nT at the display.
    pub reading_resolution_nt: f64,
    /// Part 2: give up iterating an axis after this many K measurements (each further
    /// measurement is refused until the operator re-measures or aborts).
    pub k2_max_iterations: u32,
    /// A coefficient written to the instrument matches the computed one when their relative
    /// difference is within this: the instrument keeps K1 and K2 as 32-bit floats
    /// (≈ 6e-8 relative rounding).
    pub coefficient_match_rel: f64,
    /// Scalar calibration (the optional part after part 2): every axis must read within ±this
    /// (nT) over a position's window. One DAC code is ≈ 2.15 nT and the one-step null leaves at
    /// most half a code, so 2 nT always admits the best code; the K2 term the nine parameters
    /// cannot absorb, `(ε2 − ε1)·r`, is then below a picotesla (docs/vector-calibration.md).
    pub vector_null_max_nt: f64,
    /// Scalar calibration: the measured field direction must be within this angle (degrees) of
    /// the one the named position gives at the site's inclination (from part 2's meridian
    /// position). Adjacent headings of the 48 positions are ≈ 24° apart at I = 57°; a few
    /// arc-minutes of hand error pass.
    pub vector_direction_max_deg: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            transverse_max_nt: 100.0,
            null_max_nt: 1.0,
            field_range_max_nt: 2000.0,
            k_tolerance: 5e-4,
            k2_step_codes: 1700,
            part2_reading_max_nt: 100.0,
            measuring_range_nt: 4000.0,
            settling_s: 10.0,
            reading_window_s: 60.0,
            reference_window_s: 300.0,
            reference_min_samples: 2,
            reading_resolution_nt: 0.01,
            k2_max_iterations: 5,
            coefficient_match_rel: 1e-6,
            vector_null_max_nt: 2.0,
            vector_direction_max_deg: 10.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_reports_values() {
        let t = Tolerances::default();
        assert_eq!(t.transverse_max_nt, 100.0);
        assert_eq!(t.null_max_nt, 1.0);
        assert_eq!(t.field_range_max_nt, 2000.0);
        assert_eq!(t.k_tolerance, 0.0005);
        assert_eq!(t.k2_step_codes, 1700);
        assert_eq!(t.part2_reading_max_nt, 100.0);
        assert_eq!(t.measuring_range_nt, 4000.0);
    }

    #[test]
    fn a_partial_json_object_keeps_the_other_defaults() {
        let t: Tolerances =
            serde_json::from_str(r#"{"k_tolerance": 0.0002, "k2_step_codes": 1500}"#)
                .expect("valid settings");
        assert_eq!(t.k_tolerance, 0.0002);
        assert_eq!(t.k2_step_codes, 1500);
        assert_eq!(t.null_max_nt, 1.0);
        assert_eq!(t.settling_s, 10.0);
    }

    #[test]
    fn round_trips_through_json() {
        let t = Tolerances {
            settling_s: 4.5,
            ..Tolerances::default()
        };
        let json = serde_json::to_string(&t).expect("serialise");
        let back: Tolerances = serde_json::from_str(&json).expect("deserialise");
        assert_eq!(back, t);
    }
}
