//! Calibration math: K1 (DAC slope), K2 (ADC slope), nulling and reading windows.

pub mod k1;

use thiserror::Error;

/// Why a calibration formula cannot give a number.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MathError {
    #[error("DAC1 and DAC2 are equal ({0}): the two positions must have different DAC codes")]
    EqualDacCodes(i32),
    #[error("{name} is not a finite number ({value})")]
    NotFinite { name: &'static str, value: f64 },
}

pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, MathError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MathError::NotFinite { name, value })
    }
}
