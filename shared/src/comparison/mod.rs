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
//! [`component`] holds the statistics of one paired component, [`align`] pairs two series by UT
//! time, [`report`] compares two IAGA-2002 files element by element.

pub mod align;
pub mod component;
mod error;
pub mod report;

pub use align::{TimedValue, pair_by_time};
pub use component::{ComponentComparison, compare_pairs};
pub use error::ComparisonError;
pub use report::{ComparisonReport, ElementComparison, ElementPair, SkippedElement, compare_iaga};
