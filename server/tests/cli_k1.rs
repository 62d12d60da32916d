//! Black-box tests of `taratura k1`: the real binary, JSON on stdout.

use crate::cli_json;

use cli_json::{number, taratura};

#[test]
fn report_formula_with_a_negative_dac1() {
    let (ok, v, stderr) = taratura(&[
        "k1", "--f1", "46000", "--f2", "46010", "--dac1", "-21000", "--dac2", "21000",
    ]);
    assert!(ok, "{stderr}");
    // −(46 000 + 46 010) / (−21 000 − 21 000)
    let k1 = 92_010.0 / 42_000.0;
    assert_eq!(number(&v, "k1_report"), k1);
    assert_eq!(number(&v, "k1"), k1);
    // Budget without measured inputs: residuals uniform in ±1 nT, transverse in ±100 nT.
    let d = 42_000.0;
    let null = 2f64.sqrt() / 3f64.sqrt() / d;
    let mis = ((1e4 / 46_000.0f64).powi(2) + (1e4 / 46_010.0f64).powi(2)).sqrt() / 12f64.sqrt() / d;
    let ppm = (null * null + mis * mis).sqrt() / k1 * 1e6;
    assert!((number(&v, "uncertainty_ppm") - ppm).abs() < 1e-9, "{v}");
}

#[test]
fn negative_k1z() {
    let (ok, v, stderr) = taratura(&[
        "k1", "--f1", "46500", "--f2", "46500", "--dac1", "21630", "--dac2", "-21630",
    ]);
    assert!(ok, "{stderr}");
    assert_eq!(number(&v, "k1_report"), -93_000.0 / 43_260.0);
}

#[test]
fn every_refinement_given() {
    let (ok, v, stderr) = taratura(&[
        "k1",
        "--f1",
        "46512.4",
        "--f2",
        "46513.9",
        "--dac1",
        "21625",
        "--dac2",
        "-21627",
        "--r1",
        "-0.62",
        "--r2",
        "0.35",
        "--delta-f",
        "1.5",
        "--delta-f-u",
        "0.2",
        "--transverse1",
        "40,-25",
        "--transverse2",
        "-30,60",
        "--f1-std",
        "0.3",
        "--f1-count",
        "300",
        "--f2-std",
        "0.4",
        "--f2-count",
        "100",
    ]);
    assert!(ok, "{stderr}");
    let f1 = 46_512.4f64 - 1.5;
    let f2 = 46_513.9f64 - 1.5;
    let b1 = (f1 * f1 - 40.0 * 40.0 - 25.0 * 25.0).sqrt();
    let b2 = (f2 * f2 - 30.0 * 30.0 - 60.0 * 60.0).sqrt();
    let d = 21_625.0 + 21_627.0;
    let k1 = -(b1 + b2 - (-0.62) + 0.35) / d;
    assert!((number(&v, "k1") - k1).abs() < 1e-13, "{v}");
    assert_eq!(number(&v, "k1_report"), -(46_512.4 + 46_513.9) / d);
    let kinds: Vec<&str> = v["corrections"]
        .as_array()
        .expect("list")
        .iter()
        .filter_map(|c| c["kind"].as_str())
        .collect();
    assert_eq!(kinds, ["null_residual", "site_difference", "misalignment"]);
    // Reference F: standard errors 0.3/√300 and 0.4/√100, scaled by F/B (≈ 1).
    let u_ref = ((f1 / b1 * 0.3 / 300f64.sqrt()).powi(2) + (f2 / b2 * 0.04).powi(2)).sqrt() / d;
    let got = v["uncertainty"]["reference_f"]["nt_per_code"]
        .as_f64()
        .expect("reference F component");
    assert!((got - u_ref).abs() < 1e-15, "{got} vs {u_ref}");
    // ΔF: 2·0.2 nT (both positions together).
    let got = v["uncertainty"]["site_difference"]["nt_per_code"]
        .as_f64()
        .expect("site component");
    assert!((got - (f1 / b1 + f2 / b2) * 0.2 / d).abs() < 1e-15);
}

#[test]
fn equal_codes_fail_with_one_line_on_stderr() {
    let (ok, _, stderr) = taratura(&[
        "k1", "--f1", "46000", "--f2", "46000", "--dac1", "5", "--dac2", "5",
    ]);
    assert!(!ok);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("DAC1 and DAC2 are equal (5)"), "{stderr}");
}

#[test]
fn a_residual_without_its_partner_is_refused() {
    let (ok, _, stderr) = taratura(&[
        "k1", "--f1", "46000", "--f2", "46000", "--dac1", "-5", "--dac2", "5", "--r1", "0.2",
    ]);
    assert!(!ok);
    assert!(stderr.contains("--r2"), "{stderr}");
}
