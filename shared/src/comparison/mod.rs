//! Part 3 of the procedure: the comparison test.
//!
//! After calibration the LEMI-025 (the *candidate*) records next to a reference vector
//! magnetometer (the report uses a DMI FGE fluxgate at L'Aquila) for a day, before and after
//! the calibration. Overlay plots show whether the traces agree; the numbers here say by how
//! much, per component:
//!
//! - the mean and standard deviation of the difference `candidate − reference`, and
//! - the least-squares line `candidate = ratio · reference + offset` — the scale ratio is what a
//!   calibration corrects (1 when both instruments have the same sensitivity), the offset
//!   absorbs the two baselines.
//!
//! The numbers claim no more precision than the data hold: every standard error includes the
//! resolution the values were rounded to (0.01 nT in IAGA-2002: at least 0.01/√12 nT of noise
//! on each series) and counts correlated residuals as fewer points, and a scale ratio whose
//! standard error exceeds the tolerance (|K − 1| ≤ 5·10⁻⁴ by default) is reported as not
//! resolvable from these data, with the span of the reference that would resolve it.
//!
//! [`component`] holds the statistics of one paired component, [`align`] pairs two series by UT
//! time, [`cadence`] filters a 1-second file to minutes before it meets a 1-minute one, [`report`] compares two IAGA-2002 files element by element.

pub mod align;
mod blocks;
pub mod cadence;
pub mod component;
mod drift;
mod error;
mod level_order;
pub mod report;
pub mod time_shift;

pub use align::{TimedValue, pair_by_time};
pub use cadence::{
    at_common_cadence, cadence_for_reference, record_interval_s, seconds_to_minutes,
};
pub use component::{
    ComponentComparison, DEFAULT_TOLERANCE, Precision, compare_pairs, compare_pairs_with,
    compare_timed, detect_resolution,
};
pub use error::ComparisonError;
pub use report::{
    ComparisonReport, ElementComparison, ElementJob, ElementOutcome, ElementPair, PairedSample,
    SkippedElement, compare_iaga, compare_iaga_running, compare_iaga_with, one_after_another,
    paired_series,
};
pub use time_shift::{NoShift, TimeShift, estimate_time_shift};
