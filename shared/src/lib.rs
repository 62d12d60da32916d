//! Calibration core of Taratura.
//!
//! Everything here is pure: no I/O, no clock, no async runtime. The same code runs in the
//! server and, compiled to `wasm32-unknown-unknown`, in the operator's browser, so both sides
//! always agree on every number shown.

pub mod api;
pub mod axis;
pub mod cdf;
pub mod coefficients;
pub mod comparison;
pub mod convert;
pub mod convert_file;
pub mod convert_lemibin;
pub mod filter;
pub mod iaga;
pub mod imagcdf;
pub mod lean_de;
pub mod math;
pub mod plot;
pub mod procedure;
pub mod protocol;
pub mod publish;
pub mod reference;
pub mod settings;
pub mod ten_hz;
pub mod time_text;
pub mod vector;

pub use axis::Axis;

/// Version of the calibration core, shown by the server and the browser so that an operator
/// can see both run the same math.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
