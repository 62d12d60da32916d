//! `taratura k2`: the signed K of a part-2 measurement and the new K2.

use anyhow::{Context, bail};
use clap::Args;
use serde_json::{Value, json};
use taratura_shared::math::k2::{
    fictitious_field, k_report_form, k_signed, k2_new, within_tolerance,
};
use taratura_shared::settings::Tolerances;

use super::k1::write_json;

#[derive(Debug, Args)]
pub struct K2Args {
    /// K1 of the axis stored in the instrument (nT/code, sign included).
    #[arg(long, allow_hyphen_values = true)]
    pub k1: f64,
    /// K2 of the axis stored in the instrument during the measurement.
    #[arg(long = "k2-old", allow_hyphen_values = true)]
    pub k2_old: f64,
    /// Mean reading at DAC0 + step, B+ (nT).
    #[arg(long = "b-plus", allow_hyphen_values = true)]
    pub b_plus: f64,
    /// Mean reading at DAC0 − step, B− (nT).
    #[arg(long = "b-minus", allow_hyphen_values = true)]
    pub b_minus: f64,
    /// DAC step either side of DAC0 (codes).
    #[arg(long, allow_hyphen_values = true, default_value_t = Tolerances::default().k2_step_codes)]
    pub step: i32,
    /// Tolerance on |K − 1|.
    #[arg(long, default_value_t = Tolerances::default().k_tolerance)]
    pub tolerance: f64,
}

/// The JSON printed by `taratura k2`.
pub fn k2_json(args: &K2Args) -> anyhow::Result<Value> {
    if args.step <= 0 {
        bail!(
            "--step must be a positive number of codes, got {}",
            args.step
        );
    }
    if !args.tolerance.is_finite() || args.tolerance < 0.0 {
        bail!(
            "--tolerance must be a finite number ≥ 0, got {}",
            args.tolerance
        );
    }
    let k = k_signed(args.k1, args.step, -args.step, args.b_plus, args.b_minus)
        .context("computing K")?;
    let k_report = k_report_form(args.k1, args.step, args.b_plus, args.b_minus)
        .context("computing the report's K")?;
    let k2 = k2_new(args.k2_old, k).context("computing K2_new")?;
    Ok(json!({
        "k": k,
        "k2_new": k2,
        "within_tolerance": within_tolerance(k, args.tolerance),
        "tolerance": args.tolerance,
        "k_minus_one": k - 1.0,
        "k_report_form": k_report,
        "field_plus_nt": fictitious_field(args.k1, args.step),
        "field_minus_nt": fictitious_field(args.k1, -args.step),
        "k2_old": args.k2_old,
        "step_codes": args.step,
    }))
}

pub fn run(args: K2Args) -> anyhow::Result<()> {
    write_json(&k2_json(&args)?, std::io::stdout().lock())
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::cli::{Cli, Command};

    fn parse(extra: &[&str]) -> K2Args {
        let mut argv = vec!["taratura", "k2"];
        argv.extend_from_slice(extra);
        match Cli::try_parse_from(argv).expect("valid arguments").command {
            Command::K2(args) => args,
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn negative_k1z_gives_a_positive_k() {
        // K1z = −2.15, step 1700: fictitious fields ∓3655 nT; measured ∓3653.9 nT.
        let args = parse(&[
            "--k1",
            "-2.15",
            "--k2-old",
            "9.4871e-5",
            "--b-plus",
            "-3653.9",
            "--b-minus",
            "3653.9",
        ]);
        let v = k2_json(&args).expect("valid");
        let k = 2.0 * -2.15 * 1700.0 / (-3653.9 - 3653.9);
        assert_eq!(v["k"], json!(k));
        assert!(k > 1.0);
        assert_eq!(v["k_report_form"], json!(-k));
        assert_eq!(v["k2_new"], json!(9.4871e-5 * k));
        // 3655/3653.9 − 1 = 3.0e-4: within 5e-4.
        assert_eq!(v["within_tolerance"], json!(true));
        assert_eq!(v["step_codes"], json!(1700));
    }

    #[test]
    fn custom_step_and_tolerance() {
        let args = parse(&[
            "--k1",
            "2.0",
            "--k2-old",
            "-1e-4",
            "--b-plus",
            "3004",
            "--b-minus",
            "-2996",
            "--step",
            "1500",
            "--tolerance",
            "1e-4",
        ]);
        let v = k2_json(&args).expect("valid");
        assert_eq!(v["k"], json!(6000.0 / 6000.0));
        assert_eq!(v["within_tolerance"], json!(true));
        let args = parse(&[
            "--k1",
            "2.0",
            "--k2-old",
            "-1e-4",
            "--b-plus",
            "3003",
            "--b-minus",
            "-2996",
            "--step",
            "1500",
            "--tolerance",
            "1e-4",
        ]);
        let v = k2_json(&args).expect("valid");
        assert_eq!(v["within_tolerance"], json!(false));
    }

    #[test]
    fn bad_inputs_are_named() {
        let args = parse(&[
            "--k1",
            "2",
            "--k2-old",
            "1",
            "--b-plus",
            "5",
            "--b-minus",
            "5",
        ]);
        let err = format!("{:#}", k2_json(&args).expect_err("B+ = B−"));
        assert!(err.contains("B+ − B− is zero"), "{err}");
        let args = parse(&[
            "--k1",
            "2",
            "--k2-old",
            "1",
            "--b-plus",
            "5",
            "--b-minus",
            "-5",
            "--step",
            "-3",
        ]);
        let err = format!("{:#}", k2_json(&args).expect_err("negative step"));
        assert!(err.contains("--step"), "{err}");
    }
}
