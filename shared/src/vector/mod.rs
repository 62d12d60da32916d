//! Scalar calibration of the vector magnetometer (issue 12, docs/vector-calibration.md): the
//! nine parameters — three scale factors, three offsets, three non-orthogonality angles — for
//! which the magnitude of the corrected vector equals the reference F in every orientation
//! (Merayo et al. 2000, "Scalar calibration of vector magnetometers", Meas. Sci. Technol. 11).
//!
//! - [`model`]: `B_corrected = T⁻¹·S⁻¹·(B_measured − O)` and the convention of `T`.
//! - [`pair`]: one orientation's (measured vector, F), with optional uncertainties;
//!   [`measured`]: the measured vector from a LEMI-025's variation and DAC codes.
//! - [`fit`]: Gauss–Newton from the identity, with covariance, correlation, residuals and the
//!   problem's condition (`condition`); [`result`]: what it returns; [`error`]: its refusals.
//! - [`orientations`]: positions to set (the 24 rotations of a cube on a level plate).
//! - [`lines`]: the JSON Lines files of `taratura vector fit` and `apply`.
//!
//! A session calls [`fit`] with its pairs and shows the [`VectorFit`]; [`cube_rotations`]
//! names the positions for the wizard.

mod condition;
pub mod def;
pub mod error;
pub mod fit;
mod jacobian;
pub mod lines;
pub mod measured;
pub mod model;
pub mod orientations;
pub mod pair;
pub mod result;
mod student;

pub use def::{DefField, NOT_WRITTEN, def_fields};
pub use error::{PairProblem, VectorError};
pub use fit::{CONDITION_LIMIT, FitOptions, fit, fit_with};
pub use lines::{LineError, VectorReading, parse_pair_line, parse_pairs, parse_readings};
pub use measured::measured_vector;
pub use model::{ARCMIN_PER_RAD, VectorModel, measuring_axes};
pub use orientations::{LevelPosition, SignedAxis, cube_rotations, level_positions};
pub use pair::{PairUncertainty, VectorPair};
pub use result::{NoiseBasis, PARAMETERS, VectorFit};

/// The fit refuses fewer orientations than this: nine parameters leave `n − 9` residuals to
/// estimate the noise and to show a model that does not fit; 12 leaves three.
pub const MIN_PAIRS: usize = 12;

/// The field directions must leave their best plane by at least this (degrees, rms): within
/// it the offset and scale across the plane are not determined.
pub const MIN_SPREAD_DEG: f64 = 2.0;
