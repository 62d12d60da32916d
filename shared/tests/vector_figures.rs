//! The figures of issue 12's closing note: the standard errors of the nine parameters reached
//! with 12, 24 and 48 level positions at the simulator's default noise (run with
//! `cargo test -p taratura-shared --test vector_figures -- --nocapture` to see them).
//!
//! Noise of one orientation, as a session would state it: the mean of a 60 s window (the
//! procedure's `reading_window_s`) of 10 Hz LEMI-025 samples with 0.015 nT of white noise
//! each (0.61 pT per axis), and of 60 GSM-90 readings with 0.02 nT each (2.6 pT). The standard
//! errors follow from the geometry and that noise alone, `(JᵀWJ)⁻¹` at the truth (noise-free
//! pairs, so no Birge factor), and scale linearly with the noise.

use crate::vector_support;

use taratura_shared::vector::{VectorFit, fit};
use vector_support::{Draws, Noise, level_directions, pairs, truth};

/// The fit of `6·k` level positions at the default site, uncertainties stated at `noise`.
fn standard_errors(headings_per_face: usize, noise: Noise) -> VectorFit {
    let mut data = pairs(
        &truth(),
        &level_directions(headings_per_face),
        Noise::NONE,
        true,
        &mut Draws(1),
    );
    for pair in &mut data {
        if let Some(u) = pair.uncertainty.as_mut() {
            u.b_nt = [noise.b_nt; 3];
            u.f_nt = noise.f_nt;
        }
    }
    fit(&data).expect("a good fit")
}

fn worst(values: [f64; 3]) -> f64 {
    values.into_iter().fold(0.0, f64::max)
}

#[test]
fn parameter_uncertainties_with_12_24_and_48_orientations() {
    for (label, noise) in [
        ("simulator default noise, 60 s windows", Noise::simulator()),
        (
            "with the 0.01 nT display resolution as a floor",
            Noise::INSTRUMENT,
        ),
    ] {
        eprintln!(
            "{label}: σ_b = {:.2} pT per axis, σ_F = {:.2} pT",
            1000.0 * noise.b_nt,
            1000.0 * noise.f_nt
        );
        eprintln!("   n   scale (ppm)          offset (pT)          angle (arcsec)       cond");
        let mut previous: Option<VectorFit> = None;
        for k in [2, 4, 8] {
            let fit = standard_errors(k, noise);
            let ppm = fit.scale_std_error.map(|e| e * 1e6);
            let pt = fit.offset_std_error_nt.map(|e| e * 1e3);
            let arcsec = fit.non_orthogonality_std_error_arcmin.map(|e| e * 60.0);
            eprintln!(
                "  {:>2}   {:.4} {:.4} {:.4}   {:.3} {:.3} {:.3}   {:.4} {:.4} {:.4}   {:.2}",
                fit.n,
                ppm[0],
                ppm[1],
                ppm[2],
                pt[0],
                pt[1],
                pt[2],
                arcsec[0],
                arcsec[1],
                arcsec[2],
                fit.condition_number
            );
            // Every parameter is resolved far beyond what the instrument needs: scale factors
            // to under 0.1 ppm, offsets to under 2 pT, angles to under 0.02″.
            assert!(worst(ppm) < 0.1, "{ppm:?}");
            assert!(worst(pt) < 2.0, "{pt:?}");
            assert!(worst(arcsec) < 0.02, "{arcsec:?}");
            // More orientations, smaller errors: about 1/√2 per doubling.
            if let Some(previous) = previous {
                for (now, before) in fit.std_errors().iter().zip(previous.std_errors()) {
                    let ratio = now / before;
                    assert!((0.6..0.85).contains(&ratio), "ratio {ratio}");
                }
            }
            previous = Some(fit);
        }
    }
}
