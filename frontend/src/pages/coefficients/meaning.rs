//! What each coefficient is, in the page's language (after the vendor's user manual).

use taratura_shared::coefficients::CoefficientKey;

pub fn meaning_key(key: CoefficientKey) -> &'static str {
    use CoefficientKey::*;
    match key {
        Ax1 | Ay1 | Az1 => "coefficients.meaning.dac_offset",
        Ax2 | Ay2 | Az2 => "coefficients.meaning.adc_offset",
        Kxy | Kyz | Kxz => "coefficients.meaning.non_orthogonality",
        K1x | K1y | K1z => "coefficients.meaning.k1",
        K2x | K2y | K2z => "coefficients.meaning.k2",
        Ktf => "coefficients.meaning.ktf",
        Kte => "coefficients.meaning.kte",
        Ktf0 => "coefficients.meaning.ktf0",
        Kte0 => "coefficients.meaning.kte0",
        Kvbat => "coefficients.meaning.kvbat",
    }
}
