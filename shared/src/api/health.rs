//! `GET /api/health`.

use serde::{Deserialize, Serialize};

use crate::math::k1::k1_report;

/// `GET /api/health`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Health {
    pub status: String,
    pub server_version: String,
    pub shared_version: String,
    /// K1 of a fixed example, computed by the shared core on the server. The browser computes
    /// the same value in WASM and shows both, proving they run the same math.
    pub k1_check_nt_per_code: f64,
}

/// The example behind [`Health::k1_check_nt_per_code`]: Ft1 = 46 000 nT, Ft2 = 46 010 nT,
/// DAC1 = −21 000, DAC2 = +21 000, so K1 = 92 010 / 42 000 nT/code.
pub fn k1_check_value() -> f64 {
    // The inputs are constants with distinct codes and finite fields: this cannot fail.
    k1_report(46_000.0, 46_010.0, -21_000, 21_000).unwrap_or(f64::NAN)
}
