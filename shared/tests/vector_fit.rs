//! Known-truth tests of the scalar calibration: synthetic orientations from a known model.

use crate::vector_support;

use taratura_shared::vector::{
    FitOptions, NoiseBasis, PARAMETERS, VectorError, VectorModel, VectorPair, cube_rotations, fit,
    fit_with,
};
use vector_support::{Draws, F_NT, INCLINATION_DEG, Noise, level_directions, pairs, truth};

fn truth_values() -> [f64; 9] {
    let t = truth();
    let (s, o, a) = (t.scale, t.offset_nt, t.non_orthogonality_arcmin);
    [s[0], s[1], s[2], o[0], o[1], o[2], a[0], a[1], a[2]]
}

#[test]
fn without_noise_the_fit_finds_the_model_exactly() {
    let directions = level_directions(4);
    let data = pairs(&truth(), &directions, Noise::NONE, false, &mut Draws(1));
    let found = fit(&data).expect("a good fit");
    let expected = truth_values();
    for (j, (value, expected)) in found.values().iter().zip(expected).enumerate() {
        let tolerance = if (3..6).contains(&j) { 1e-7 } else { 1e-9 };
        assert!(
            (value - expected).abs() < tolerance,
            "{}: {value} vs {expected}",
            PARAMETERS[j]
        );
    }
    assert!(found.rms_residual_nt < 1e-8, "{}", found.rms_residual_nt);
    // The uncorrected magnitudes are off by the scale errors: 5e-4 of 46 500 nT is 23 nT.
    assert!(
        found.uncorrected_rms_nt > 10.0 && found.uncorrected_rms_nt < 30.0,
        "{}",
        found.uncorrected_rms_nt
    );
    assert_eq!(found.n, 24);
    assert_eq!(found.degrees_of_freedom, 15);
    assert!(
        found.iterations >= 2 && found.iterations <= 6,
        "{}",
        found.iterations
    );
}

#[test]
fn a_perfect_triad_fits_the_identity() {
    let data = pairs(
        &VectorModel::IDENTITY,
        &level_directions(4),
        Noise::INSTRUMENT,
        true,
        &mut Draws(2),
    );
    let found = fit(&data).expect("a good fit");
    assert_eq!(found.noise, NoiseBasis::Stated);
    for (j, (value, error)) in found.values().iter().zip(found.std_errors()).enumerate() {
        let identity = if j < 3 { 1.0 } else { 0.0 };
        assert!(
            (value - identity).abs() < 4.0 * error,
            "{}: {value} ± {error}",
            PARAMETERS[j]
        );
    }
    // Nothing to correct: before and after are both at the noise.
    assert!(
        found.uncorrected_rms_nt < 0.02,
        "{}",
        found.uncorrected_rms_nt
    );
}

#[test]
fn every_parameter_is_recovered_within_its_stated_uncertainty() {
    let data = pairs(
        &truth(),
        &level_directions(4),
        Noise::INSTRUMENT,
        true,
        &mut Draws(3),
    );
    let found = fit(&data).expect("a good fit");
    let errors = found.std_errors();
    eprintln!(
        "24 cube rotations, instrument noise: rms {:.4} nT (before {:.2} nT), χ²/ν {:.2}, \
         condition {:.1}",
        found.rms_residual_nt,
        found.uncorrected_rms_nt,
        found.chi2_per_dof.unwrap_or(f64::NAN),
        found.condition_number
    );
    for (j, (value, expected)) in found.values().iter().zip(truth_values()).enumerate() {
        let z = (value - expected) / errors[j];
        eprintln!(
            "  {:<28} {value:>12.7} ± {:.2e} (truth {expected:.7}, z {z:+.2})",
            PARAMETERS[j], errors[j]
        );
        // One draw: within 4σ (a 1-in-16 000 miss per parameter); the coverage test below
        // checks the errors' calibration.
        assert!(z.abs() < 4.0, "{}: z = {z}", PARAMETERS[j]);
    }
    // The errors are small enough to matter: ppm scale, pT offsets, arc-second angles.
    assert!(found.scale_std_error.iter().all(|&e| e > 1e-8 && e < 1e-6));
    assert!(
        found
            .offset_std_error_nt
            .iter()
            .all(|&e| e > 1e-4 && e < 0.01)
    );
    assert!(
        found
            .non_orthogonality_std_error_arcmin
            .iter()
            .all(|&e| e > 1e-4 && e < 0.01)
    );
    // The residuals are the noise of one residual, √(σ_b² + σ_F²) ≈ 3.9 pT, less the nine
    // parameters' share.
    let sigma = (Noise::INSTRUMENT.b_nt.powi(2) + Noise::INSTRUMENT.f_nt.powi(2)).sqrt();
    assert!(
        found.rms_residual_nt > 0.4 * sigma && found.rms_residual_nt < 1.5 * sigma,
        "{}",
        found.rms_residual_nt
    );
    // The correlation matrix is one: unit diagonal, symmetric, within ±1.
    for i in 0..9 {
        assert!((found.correlation[i][i] - 1.0).abs() < 1e-12);
        for j in 0..9 {
            assert!((found.correlation[i][j] - found.correlation[j][i]).abs() < 1e-12);
            assert!(found.correlation[i][j].abs() <= 1.0 + 1e-12);
        }
    }
}

/// How often the truth lies within ±2 standard errors, and within ±k standard errors for the
/// fit's own 95 % coverage factor k, over every parameter of many fits.
struct Coverage {
    within_two: f64,
    within_k: f64,
    per_parameter: [f64; 9],
}

impl Coverage {
    fn of(
        draws: usize,
        state: bool,
        directions: impl Fn(&mut Draws) -> Vec<[f64; 3]>,
        seed: u64,
    ) -> Coverage {
        let mut rng = Draws(seed);
        let expected = truth_values();
        let mut within = [0usize; 9];
        let mut within_k = 0;
        for _ in 0..draws {
            let set = directions(&mut rng);
            let data = pairs(&truth(), &set, Noise::INSTRUMENT, state, &mut rng);
            let found = fit(&data).expect("a good fit");
            let errors = found.std_errors();
            for j in 0..9 {
                let off = (found.values()[j] - expected[j]).abs();
                within[j] += usize::from(off <= 2.0 * errors[j]);
                within_k += usize::from(off <= found.coverage_factor_95 * errors[j]);
            }
        }
        let trials = (9 * draws) as f64;
        Coverage {
            within_two: within.iter().sum::<usize>() as f64 / trials,
            within_k: within_k as f64 / trials,
            per_parameter: within.map(|w| w as f64 / draws as f64),
        }
    }

    fn print(&self, what: &str) {
        eprintln!(
            "{what}: {:.1} % within ±2σ ({:.1} % within ±k95·σ); per parameter {:?}",
            100.0 * self.within_two,
            100.0 * self.within_k,
            self.per_parameter.map(|p| (1000.0 * p).round() / 10.0)
        );
    }
}

#[test]
fn the_truth_lies_within_two_standard_errors_about_95_percent_of_the_time() {
    // 500 draws of 24 random orientations each, uncertainties stated.
    let random = |rng: &mut Draws| (0..24).map(|_| rng.direction()).collect::<Vec<_>>();
    let stated = Coverage::of(500, true, random, 11);
    stated.print("stated noise, 24 random orientations, 500 draws");
    assert!((0.92..=0.98).contains(&stated.within_two));
    assert!(
        stated
            .per_parameter
            .iter()
            .all(|p| (0.88..=0.99).contains(p))
    );

    // The a-posteriori σ on the 48 level positions (39 degrees of freedom: Student's t at
    // 95 % is 2.02, so ±2σ still covers about 95 %).
    let level = |_: &mut Draws| level_directions(8);
    let estimated = Coverage::of(500, false, level, 12);
    estimated.print("a-posteriori noise, 48 level positions, 500 draws");
    assert!((0.92..=0.98).contains(&estimated.within_two));

    // With 12 orientations the a-posteriori σ rests on 3 degrees of freedom: ±2σ covers
    // only about 86 %, the fit's coverage factor (t = 3.18) about 95 %.
    let twelve = |_: &mut Draws| level_directions(2);
    let few = Coverage::of(500, false, twelve, 13);
    few.print("a-posteriori noise, 12 level positions, 500 draws");
    assert!((0.80..=0.90).contains(&few.within_two));
    assert!((0.92..=0.98).contains(&few.within_k));
}

#[test]
fn a_model_fitted_on_the_cube_brings_other_orientations_within_the_noise_of_f() {
    let mut rng = Draws(21);
    let training = pairs(
        &truth(),
        &level_directions(4),
        Noise::INSTRUMENT,
        true,
        &mut rng,
    );
    let model = fit(&training).expect("a good fit").model();
    let held_out_directions: Vec<[f64; 3]> = (0..40).map(|_| rng.direction()).collect();
    let held_out = pairs(
        &truth(),
        &held_out_directions,
        Noise::INSTRUMENT,
        false,
        &mut rng,
    );
    let rms = |residual: &dyn Fn(&VectorPair) -> f64| {
        (held_out.iter().map(|p| residual(p).powi(2)).sum::<f64>() / held_out.len() as f64).sqrt()
    };
    let magnitude = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let before = rms(&|pair| pair.magnitude_nt() - pair.f_nt);
    let after = rms(&|pair| magnitude(model.correct(pair.b_nt)) - pair.f_nt);
    let sigma = (Noise::INSTRUMENT.b_nt.powi(2) + Noise::INSTRUMENT.f_nt.powi(2)).sqrt();
    eprintln!("held out: rms {before:.3} nT before, {after:.4} nT after (noise {sigma:.4} nT)");
    assert!(before > 5.0, "{before}");
    // The noise of one residual and the fitted model's own uncertainty: within 1.5σ.
    assert!(after < 1.5 * sigma, "{after} vs noise {sigma}");
}

#[test]
fn five_pairs_are_refused_naming_twelve() {
    let data = pairs(
        &truth(),
        &level_directions(4)[..5],
        Noise::INSTRUMENT,
        false,
        &mut Draws(4),
    );
    let error = fit(&data).expect_err("five pairs");
    assert_eq!(error, VectorError::TooFewPairs { n: 5 });
    assert_eq!(
        error.to_string(),
        "5 pair(s) given; the fit needs at least 12 orientations: nine parameters, and three or \
         more residuals beyond them to tell the noise from the model"
    );
    // Eleven are still too few, twelve are enough.
    let twelve = pairs(
        &truth(),
        &level_directions(2),
        Noise::INSTRUMENT,
        false,
        &mut Draws(4),
    );
    assert!(matches!(
        fit(&twelve[..11]),
        Err(VectorError::TooFewPairs { n: 11 })
    ));
    assert_eq!(fit(&twelve).expect("twelve orientations").n, 12);
}

#[test]
fn orientations_in_one_plane_are_refused() {
    // The field turned about the sensor's Z axis only: every direction in the XY plane.
    let directions: Vec<[f64; 3]> = (0..24)
        .map(|k| {
            let angle = std::f64::consts::TAU * k as f64 / 24.0;
            [angle.cos(), angle.sin(), 0.0]
        })
        .collect();
    let data = pairs(
        &truth(),
        &directions,
        Noise::INSTRUMENT,
        false,
        &mut Draws(5),
    );
    let error = fit(&data).expect_err("one plane");
    let message = error.to_string();
    assert!(
        matches!(error, VectorError::NotSpanning { .. }),
        "{message}"
    );
    assert!(
        message.starts_with("the orientations do not span three dimensions"),
        "{message}"
    );
    // The plane's normal is Z (the truth's non-orthogonality tips it by an arc-minute).
    assert!(message.contains("[0.000, 0.000, 1.000]"), "{message}");
}

#[test]
fn the_six_axis_positions_alone_do_not_determine_the_angles() {
    // Part 1's positions, each four times (turned about F): the field along ±X, ±Y, ±Z only.
    let axes = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let directions: Vec<[f64; 3]> = axes.iter().cycle().take(24).copied().collect();
    for noise in [Noise::NONE, Noise::INSTRUMENT] {
        let data = pairs(&truth(), &directions, noise, false, &mut Draws(6));
        let error = fit(&data).expect_err("six directions");
        let message = error.to_string();
        assert!(
            matches!(error, VectorError::IllConditioned { .. }),
            "{message}"
        );
        assert!(message.contains("non_orthogonality"), "{message}");
        assert!(message.contains("cube rotations"), "{message}");
    }
}

#[test]
fn a_non_finite_value_is_refused_naming_the_pair() {
    let mut data = pairs(
        &truth(),
        &level_directions(4),
        Noise::INSTRUMENT,
        false,
        &mut Draws(7),
    );
    data[6].b_nt[2] = f64::NAN;
    let error = fit(&data).expect_err("NaN");
    assert_eq!(
        error.to_string(),
        "pair 7: b_nt[2] is NaN, not a finite number"
    );
    data[6].b_nt[2] = 1.0;
    data[2].f_nt = f64::INFINITY;
    assert_eq!(
        fit(&data).expect_err("infinite F").to_string(),
        "pair 3: f_nt is inf, not a finite number"
    );
}

#[test]
fn uncertainties_for_some_pairs_only_are_refused() {
    let mut data = pairs(
        &truth(),
        &level_directions(4),
        Noise::INSTRUMENT,
        true,
        &mut Draws(8),
    );
    data[4].uncertainty = None;
    assert_eq!(
        fit(&data).expect_err("mixed").to_string(),
        "pair 1 states its uncertainty but pair 5 does not: give it for every pair or for none"
    );
}

#[test]
fn a_fit_that_does_not_converge_says_so() {
    let data = pairs(
        &truth(),
        &level_directions(4),
        Noise::INSTRUMENT,
        true,
        &mut Draws(9),
    );
    let error = fit_with(&data, &FitOptions { max_iterations: 1 }).expect_err("one step");
    let message = error.to_string();
    assert!(
        message.starts_with("the fit did not converge after 1 iteration(s): the last step"),
        "{message}"
    );
    // Pairs that no triad explains: F 40 % low in every other orientation.
    let mut inconsistent = data.clone();
    for pair in inconsistent.iter_mut().step_by(2) {
        pair.f_nt *= 0.6;
    }
    let error = fit(&inconsistent).expect_err("inconsistent");
    assert!(matches!(error, VectorError::NotConverged { .. }), "{error}");
}

#[test]
fn the_cube_rotations_condition_the_fit_at_laquila() {
    let cube = cube_rotations();
    let directions: Vec<[f64; 3]> = cube
        .iter()
        .map(|position| position.field_direction(INCLINATION_DEG))
        .collect();
    let data = pairs(&truth(), &directions, Noise::NONE, false, &mut Draws(10));
    let found = fit(&data).expect("a good fit");
    eprintln!(
        "condition number of the 24 cube rotations at I = 57°: {:.2}",
        found.condition_number
    );
    assert!(found.condition_number < 100.0, "{}", found.condition_number);
    // The positions give F in sensor axes as their description says: Z down, X north.
    let first = data[0].b_nt;
    assert!((first[0] - F_NT * INCLINATION_DEG.to_radians().cos()).abs() < 30.0);
    assert!(first[1].abs() < 30.0);
}

#[test]
fn an_error_common_to_every_f_moves_only_the_scale_factors() {
    let data = pairs(
        &truth(),
        &level_directions(4),
        Noise::INSTRUMENT,
        true,
        &mut Draws(14),
    );
    let found = fit(&data).expect("a good fit");
    // ΔF wrong by 0.1 nT: every F 0.1 nT high.
    let shifted: Vec<VectorPair> = data
        .iter()
        .map(|pair| VectorPair {
            f_nt: pair.f_nt + 0.1,
            ..*pair
        })
        .collect();
    let moved = fit(&shifted).expect("a good fit");
    for a in 0..3 {
        // S·(1 − δ/F): 2.15 ppm lower.
        let expected = found.scale[a] * (1.0 - 0.1 / found.f_mean_nt);
        assert!((moved.scale[a] - expected).abs() < 1e-10, "{a}");
        assert!((moved.offset_nt[a] - found.offset_nt[a]).abs() < 1e-6);
        let angle = found.non_orthogonality_arcmin[a];
        assert!((moved.non_orthogonality_arcmin[a] - angle).abs() < 1e-7);
    }
    // Its uncertainty, counted: the scale factors' errors grow to about 2.15 ppm, fully
    // correlated; nothing else changes.
    let counted = found.clone().with_common_f_uncertainty(0.1);
    assert_eq!(counted.common_f_uncertainty_nt, 0.1);
    for a in 0..3 {
        let expected = found.scale_std_error[a].hypot(found.scale[a] * 0.1 / found.f_mean_nt);
        assert!((counted.scale_std_error[a] - expected).abs() < 1e-15);
        assert!(counted.scale_std_error[a] > 2e-6 && counted.scale_std_error[a] < 2.3e-6);
        assert_eq!(counted.offset_std_error_nt[a], found.offset_std_error_nt[a]);
    }
    assert!(
        counted.correlation[0][1] > 0.99,
        "{}",
        counted.correlation[0][1]
    );
}
