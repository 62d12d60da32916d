//! What the live plots need and nothing more: a bounded history of the 10 Hz stream and of the
//! reference magnetometer, and min/max decimation to one value range per pixel column.
//!
//! A browser tab watching the observatory may stay open for days, and a 24 h plot of 10 Hz data
//! holds 864 000 samples per axis: far more than a canvas has pixels. Two decisions keep that
//! smooth and bounded:
//!
//! - **History**: the last hour at the full 10 Hz (36 000 samples), older data folded into one
//!   min/max pair per second, kept for 24 h (82 800 seconds). At six float32 channels that is
//!   ≈1.2 MB + ≈4.6 MB, fixed, whatever the tab's age. An hour of full rate covers every span an
//!   operator uses while nulling or rotating (1 min, 10 min, 1 h); a 6 h or 24 h span has
//!   fewer pixel columns than seconds, so per-second extremes lose nothing visible.
//! - **Decimation**: every pixel column gets the minimum and maximum of all the samples (or
//!   per-second extremes) that fall in it. Drawing the column's vertical stroke from minimum
//!   to maximum keeps every spike and the full noise band, which plain subsampling would hide
//!   or alias. Columns are aligned to absolute time and cached ([`ColumnCache`]), so a redraw
//!   decimates only what arrived since the last one, then draws a few thousand line segments,
//!   whatever the span.

mod cache;
mod decimate;
mod history;

pub use cache::{ColumnCache, Decimated};
pub use decimate::{Envelope, min_max_columns};
pub use history::{FULL_RATE_SPAN_MS, HISTORY_SPAN_MS, ReferenceHistory, SampleHistory};
