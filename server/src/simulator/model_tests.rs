//! Known-truth tests of the physical model.

use super::*;
use crate::simulator::truth::{InstrumentTruth, OrientationTruth, SiteTruth};

/// 2026-01-01 12:00 UT.
const T0: f64 = 1_767_268_800.0;

/// A truth with exact stored coefficients, no offsets, exact presets.
fn exact_truth(preset: OrientationPreset) -> Truth {
    Truth {
        instrument: InstrumentTruth {
            k1_stored_error: [0.0; 3],
            k2_stored_error: [0.0; 3],
            offsets_nt: [0.0; 3],
            ..InstrumentTruth::default()
        },
        orientation: OrientationTruth {
            initial: preset,
            hand_error_arcmin: 0.0,
        },
        ..Truth::default()
    }
}

/// No noise, no daily variation: every number exact.
fn quiet(mut truth: Truth) -> Truth {
    truth.instrument.noise_nt = 0.0;
    truth.site.diurnal_amplitude_nt = 0.0;
    truth
}

#[test]
fn with_true_coefficients_the_full_field_is_the_ambient_projection() {
    let truth = exact_truth(OrientationPreset::Meridian);
    let mut model = InstrumentModel::new(&truth, 1, T0);
    model.auto_compensate(T0);
    assert_ne!(model.dac_codes(), [0, 0, 0]);
    let sigma = truth.instrument.noise_nt;
    let mut sum_error = [0.0; 3];
    let n = 2000;
    for k in 0..n {
        let t = T0 + 30.0 + 0.1 * k as f64;
        let projection = model.ambient_projection_nt(t);
        let reading = model.sample(t);
        let bias = model.bias_nt();
        let bias_wire = model.bias_raw().map(|raw| f64::from(raw) * 2.5);
        for a in 0..3 {
            let error = reading.variation_nt[a] - bias[a] - projection[a];
            assert!(error.abs() < 6.0 * sigma, "axis {a}: {error}");
            sum_error[a] += error;
            // On the wire the bias has 2.5 nT steps.
            let wire_error = reading.variation_nt[a] - bias_wire[a] - projection[a];
            assert!(
                wire_error.abs() <= 1.25 + 6.0 * sigma,
                "axis {a}: {wire_error}"
            );
        }
    }
    for (a, sum) in sum_error.iter().enumerate() {
        // Standard error of the mean: 0.015/√2000 ≈ 0.00034 nT.
        assert!(
            (sum / n as f64).abs() < 0.0015,
            "axis {a}: mean {}",
            sum / n as f64
        );
    }
}

#[test]
fn offsets_add_to_the_sensed_field() {
    let mut truth = quiet(exact_truth(OrientationPreset::Meridian));
    truth.instrument.offsets_nt = [2.0, -1.5, 1.0];
    let mut model = InstrumentModel::new(&truth, 1, T0);
    model.auto_compensate(T0);
    let t = T0 + 60.0;
    let projection = model.ambient_projection_nt(t);
    let reading = model.sample(t);
    let bias = model.bias_nt();
    for a in 0..3 {
        let full = reading.variation_nt[a] - bias[a];
        assert!((full - projection[a] - truth.instrument.offsets_nt[a]).abs() < 1e-6);
    }
}

#[test]
fn dac_step_changes_the_reading_by_k1_true_times_the_adc_scale_error() {
    let truth = quiet(Truth::default());
    let mut model = InstrumentModel::new(&truth, 3, T0);
    model.auto_compensate(T0);
    let before = model.display_noise_free_nt(T0 + 30.0);
    let dac0 = model.dac_codes();
    let t_step = T0 + 40.0;
    model.set_dac(Axis::Z, dac0[2] + 1700, t_step);
    let after = model.display_noise_free_nt(t_step + 30.0);
    let k1_true = truth.instrument.k1_true[2];
    let gain = model.stored().k2(Axis::Z) / truth.instrument.k2_true[2];
    assert!((gain - (1.0 + 8e-4)).abs() < 1e-7, "{gain}");
    let expected = k1_true * 1700.0 * gain;
    assert!(
        ((after[2] - before[2]) - expected).abs() < 1e-6,
        "{} vs {expected}",
        after[2] - before[2]
    );
    // The other axes do not move.
    assert!((after[0] - before[0]).abs() < 1e-6 && (after[1] - before[1]).abs() < 1e-6);
    // The reported bias follows the stored K1 (2.5 nT steps).
    let bias = model.bias_raw()[2];
    let stored_k1 = model.stored().k1(Axis::Z);
    assert_eq!(
        bias,
        (stored_k1 * f64::from(dac0[2] + 1700) / 2.5).round() as i16
    );
}

#[test]
fn output_is_disturbed_after_a_step_then_converges() {
    let truth = quiet(Truth::default());
    let mut model = InstrumentModel::new(&truth, 3, T0);
    model.auto_compensate(T0);
    let dac0 = model.dac_codes();
    let t_step = T0 + 40.0;
    model.set_dac(Axis::X, dac0[0] - 1700, t_step);
    let settled = model.display_noise_free_nt(t_step + 60.0)[0];
    let step = settled - model.display_noise_free_nt(t_step - 0.05)[0];
    // K1x > 0: −1700 codes lower the reading by K1x·1700·(K2stored/K2true).
    let expected = truth.instrument.k1_true[0] * -1700.0 * model.display_gain(Axis::X);
    assert!((step - expected).abs() < 1e-6, "{step} vs {expected}");
    let error = |tau: f64| (model.display_noise_free_nt(t_step + tau)[0] - settled).abs();
    // Half a second in, most of the step is still missing.
    assert!(error(0.5) > 0.3 * step.abs(), "{}", error(0.5));
    // Envelope e^(−τ/0.8)·(1 + 0.05) of the step.
    for tau in [1.0, 2.0, 3.0, 5.0, 8.0] {
        let bound = step.abs() * 1.05 * (-tau / 0.8f64).exp() + 1e-9;
        assert!(error(tau) <= bound, "τ = {tau}: {} > {bound}", error(tau));
    }
    assert!(model.is_settling(Axis::X, t_step + 5.0));
    // The calibration's 10 s exclusion leaves less than 0.2 nT of a 3600 nT step.
    assert!(error(10.0) < 0.2);
    assert!(error(20.0) < 1e-6);
}

#[test]
fn auto_compensation_nulls_axes_beyond_2000_nt_and_keeps_the_others() {
    let truth = quiet(Truth::default());
    let mut model = InstrumentModel::new(&truth, 11, T0);
    // Meridian with a hand error: X ≈ H, Z ≈ vertical, Y a few tens of nT.
    let before = model.display_noise_free_nt(T0);
    assert!(
        before[0].abs() >= 3999.0 && before[2].abs() >= 3999.0,
        "{before:?}"
    );
    assert!(before[1].abs() < 2000.0, "{before:?}");
    let changed = model.auto_compensate(T0);
    assert_eq!(changed, [true, false, true]);
    assert_eq!(model.dac_codes()[1], 0);
    let after = model.display_noise_free_nt(T0 + 30.0);
    assert!(after[0].abs() <= 4.0 && after[2].abs() <= 4.0, "{after:?}");
    assert!((after[1] - before[1]).abs() < 1e-9);
    // The codes are what the field needs: DAC ≈ −B/K1.
    let sensed = model.sensor_field_nt(T0);
    for a in [0, 2] {
        let ideal = -sensed[a] / truth.instrument.k1_true[a];
        assert!((f64::from(model.dac_codes()[a]) - ideal).abs() < 3.0);
    }
    // A second start leaves a compensated instrument alone.
    assert_eq!(model.auto_compensate(T0 + 60.0), [false, false, false]);
}

#[test]
fn auto_compensation_converges_with_a_badly_stored_k1() {
    let mut truth = quiet(exact_truth(OrientationPreset::ZParallel));
    truth.instrument.k1_stored_error = [0.1, -0.1, 0.1];
    let mut model = InstrumentModel::new(&truth, 5, T0);
    assert_eq!(model.auto_compensate(T0), [false, false, true]);
    let after = model.display_noise_free_nt(T0 + 30.0);
    assert!(after[2].abs() <= 4.0, "{after:?}");
}

#[test]
fn z_parallel_senses_f_on_z_and_nothing_across() {
    let truth = quiet(exact_truth(OrientationPreset::ZParallel));
    let model = InstrumentModel::new(&truth, 1, T0);
    let f = model.total_field_nt(T0);
    assert_eq!(f, 46_500.0);
    let b = model.ambient_projection_nt(T0);
    // Z tipped by the non-orthogonality (≈ 0.94') loses F·δ²/2 ≈ 0.002 nT.
    assert!((b[2] - f).abs() < 0.01, "{b:?}");
    assert!(b[0].abs() < 1e-6 && b[1].abs() < 1e-6, "{b:?}");
}

#[test]
fn antiparallel_presets_sense_minus_f() {
    for (preset, axis) in [
        (OrientationPreset::XAntiparallel, 0),
        (OrientationPreset::YAntiparallel, 1),
        (OrientationPreset::ZAntiparallel, 2),
    ] {
        let mut truth = quiet(exact_truth(preset));
        truth.instrument.non_orthogonality_arcmin = [0.0; 3];
        let model = InstrumentModel::new(&truth, 1, T0);
        let b = model.ambient_projection_nt(T0);
        assert!((b[axis] + 46_500.0).abs() < 1e-6, "{preset:?}: {b:?}");
    }
}

#[test]
fn meridian_senses_h_zero_and_z() {
    let truth = quiet(exact_truth(OrientationPreset::Meridian));
    let model = InstrumentModel::new(&truth, 1, T0);
    let b = model.ambient_projection_nt(T0);
    let i = 57f64.to_radians();
    assert!((b[0] - 46_500.0 * i.cos()).abs() < 1e-6, "{b:?}");
    // Y is 1.2' off perpendicular to X: it sees H·sin(1.2') ≈ 8.8 nT.
    assert!(b[1].abs() < 20.0, "{b:?}");
    // Z is tipped −0.8' towards X: it sees H·sin(−0.8') ≈ −5.9 nT of H.
    let tipped = 46_500.0 * i.sin() + 46_500.0 * i.cos() * (-0.8f64 / 60.0).to_radians().sin();
    assert!((b[2] - tipped).abs() < 0.01, "{b:?}");
    let mut orthogonal = truth.clone();
    orthogonal.instrument.non_orthogonality_arcmin = [0.0; 3];
    let b = InstrumentModel::new(&orthogonal, 1, T0).ambient_projection_nt(T0);
    assert!(b[1].abs() < 1e-6, "{b:?}");
    assert!((b[2] - 46_500.0 * i.sin()).abs() < 1e-6, "{b:?}");
}

#[test]
fn readings_saturate_at_the_measuring_range() {
    let truth = quiet(Truth::default());
    let mut model = InstrumentModel::new(&truth, 1, T0);
    let reading = model.sample(T0);
    let gain_x = model.display_gain(Axis::X);
    assert_eq!(reading.saturated, [true, false, true]);
    assert_eq!(reading.variation_nt[0], 4000.0 * gain_x);
}

#[test]
fn writing_k2_changes_the_displayed_scale_and_k1_the_bias() {
    let truth = quiet(Truth::default());
    let mut model = InstrumentModel::new(&truth, 2, T0);
    model.auto_compensate(T0);
    let dac0 = model.dac_codes();
    model.set_dac(Axis::Y, dac0[1] + 1000, T0 + 1.0);
    let t = T0 + 60.0;
    let before = model.display_noise_free_nt(t);
    let mut block = model.stored().to_protocol_block();
    // K2y is position 13 (0-based) in the block: make it true.
    block[13] = truth.instrument.k2_true[1] as f32;
    // K1y is position 10: double it.
    block[10] *= 2.0;
    let old_bias = model.bias_nt()[1];
    model.set_stored(block);
    let after = model.display_noise_free_nt(t);
    let old_gain = 1.0 - 8e-4;
    assert!(
        (after[1] - before[1] / old_gain).abs() < 1e-3,
        "{after:?} {before:?}"
    );
    assert!((model.bias_nt()[1] - 2.0 * old_bias).abs() < 1e-6);
}

#[test]
fn same_seed_same_numbers() {
    let truth = Truth::default();
    let mut a = InstrumentModel::new(&truth, 77, T0);
    let mut b = InstrumentModel::new(&truth, 77, T0);
    let mut c = InstrumentModel::new(&truth, 78, T0);
    a.auto_compensate(T0);
    b.auto_compensate(T0);
    c.auto_compensate(T0);
    let xs: Vec<[f64; 3]> = (0..50)
        .map(|k| a.sample(T0 + k as f64).variation_nt)
        .collect();
    let ys: Vec<[f64; 3]> = (0..50)
        .map(|k| b.sample(T0 + k as f64).variation_nt)
        .collect();
    let zs: Vec<[f64; 3]> = (0..50)
        .map(|k| c.sample(T0 + k as f64).variation_nt)
        .collect();
    assert_eq!(xs, ys);
    assert_ne!(xs, zs);
}

#[test]
fn site_defaults_are_used() {
    let truth = Truth {
        site: SiteTruth {
            f_nt: 48_000.0,
            ..SiteTruth::default()
        },
        ..Truth::default()
    };
    let model = InstrumentModel::new(&truth, 1, T0);
    // At 12:00 UT the daily variation is at its +20 nT maximum.
    assert!((model.total_field_nt(T0) - 48_020.0).abs() < 1e-9);
}

#[test]
fn brass_screw_tilts_bring_a_hand_set_sensor_into_alignment() {
    let mut truth = quiet(Truth::default());
    truth.orientation.hand_error_arcmin = 30.0;
    truth.instrument.non_orthogonality_arcmin = [0.0; 3];
    truth.instrument.offsets_nt = [0.0; 3];
    let mut model = InstrumentModel::new(&truth, 21, T0);
    model.set_preset(OrientationPreset::ZParallel, None);
    let b = model.ambient_projection_nt(T0);
    let f = model.total_field_nt(T0);
    // 30' by hand: hundreds of nT across.
    assert!(b[0].hypot(b[1]) > 150.0, "{b:?}");
    // Tilting +θ about X moves the field from Z towards +Y; about Y, towards −X. Two rounds
    // of screws, each computed from the transverse readings, as an operator would.
    for _ in 0..2 {
        let b = model.ambient_projection_nt(T0);
        let to_arcmin = |nt: f64| (nt / f).asin().to_degrees() * 60.0;
        model.tilt_arcmin(Axis::X, -to_arcmin(b[1]));
        model.tilt_arcmin(Axis::Y, to_arcmin(b[0]));
    }
    let b = model.ambient_projection_nt(T0);
    assert!(b[0].abs() < 0.5 && b[1].abs() < 0.5, "{b:?}");
    assert!((b[2] - f).abs() < 0.01);
}
