//! Black-box tests of `taratura k2`: the real binary, JSON on stdout.

use crate::cli_json;

use cli_json::{number, taratura};
use serde_json::Value;

#[test]
fn negative_k1z_gives_a_positive_k_and_the_new_k2() {
    // The seed's K1z and K2z; B± measured with the ADC 0.03 % slow.
    let (ok, v, stderr) = taratura(&[
        "k2",
        "--k1",
        "-2.14964461326599",
        "--k2-old",
        "9.48717788560316E-05",
        "--b-plus",
        "-3653.2",
        "--b-minus",
        "3653.4",
    ]);
    assert!(ok, "{stderr}");
    let k1 = -2.149_644_613_265_99;
    let k = (k1 * 1700.0 - k1 * -1700.0) / (-3653.2 - 3653.4);
    assert_eq!(number(&v, "k"), k);
    assert!((k - 1.0003).abs() < 1e-6, "K {k}");
    assert_eq!(number(&v, "k2_new"), 9.487_177_885_603_16e-5 * k);
    assert_eq!(v["within_tolerance"], Value::Bool(true));
    // The report's 2|Field+|/(B+ − B−) has the wrong sign here.
    assert_eq!(number(&v, "k_report_form"), -k);
}

#[test]
fn positive_k1_outside_tolerance() {
    let (ok, v, stderr) = taratura(&[
        "k2",
        "--k1",
        "2.11668395996094",
        "--k2-old",
        "-9.33269984670915E-05",
        "--b-plus",
        "3601.9",
        "--b-minus",
        "-3598.6",
    ]);
    assert!(ok, "{stderr}");
    let k = 2.0 * 2.116_683_959_960_94 * 1700.0 / (3601.9 + 3598.6);
    assert_eq!(number(&v, "k"), k);
    // 7196.73 / 7200.5 − 1 ≈ −5.2e-4: just outside ±5e-4.
    assert!(
        (k - 1.0f64).abs() > 5e-4 && (k - 1.0f64).abs() < 5.5e-4,
        "K {k}"
    );
    assert_eq!(v["within_tolerance"], Value::Bool(false));
    assert_eq!(number(&v, "k2_new"), -9.332_699_846_709_15e-5 * k);
}

#[test]
fn step_option_changes_the_fictitious_field() {
    let (ok, v, stderr) = taratura(&[
        "k2",
        "--k1",
        "2.0",
        "--k2-old",
        "1e-4",
        "--b-plus",
        "3010",
        "--b-minus",
        "-2990",
        "--step",
        "1500",
    ]);
    assert!(ok, "{stderr}");
    assert_eq!(number(&v, "k"), 6000.0 / 6000.0);
    assert_eq!(number(&v, "field_plus_nt"), 3000.0);
    assert_eq!(number(&v, "field_minus_nt"), -3000.0);
}

#[test]
fn equal_readings_fail_with_one_line_on_stderr() {
    let (ok, _, stderr) = taratura(&[
        "k2",
        "--k1",
        "2.0",
        "--k2-old",
        "1e-4",
        "--b-plus",
        "12.5",
        "--b-minus",
        "12.5",
    ]);
    assert!(!ok);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("B+ − B− is zero"), "{stderr}");
}
