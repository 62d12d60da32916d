//! `taratura k1`: K1 of one axis from a part-1 measurement, the report's formula beside the
//! refined one, with its uncertainty budget.

use std::io::Write;
use std::str::FromStr;

use anyhow::Context;
use clap::Args;
use serde_json::{Value, json};
use taratura_shared::math::k1::{K1Measurement, K1UncertaintyInputs, k1_refined};
use taratura_shared::math::window::MeanSpread;
use taratura_shared::settings::Tolerances;

/// Two readings `A,B` in nT (the transverse axes, in instrument order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadingPair(pub [f64; 2]);

impl FromStr for ReadingPair {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        let [a, b] = parts.as_slice() else {
            return Err(format!("expected two readings NT,NT, got {s:?}"));
        };
        let parse = |v: &str| {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{v:?} is not a finite number of nT"))
        };
        Ok(ReadingPair([parse(a)?, parse(b)?]))
    }
}

#[derive(Debug, Args)]
pub struct K1Args {
    /// Mean reference total field over the parallel measurement, Ft1 (nT).
    #[arg(long, allow_hyphen_values = true)]
    pub f1: f64,
    /// Mean reference total field over the antiparallel measurement, Ft2 (nT).
    #[arg(long, allow_hyphen_values = true)]
    pub f2: f64,
    /// DAC code nulling the axis in the parallel position.
    #[arg(long, allow_hyphen_values = true)]
    pub dac1: i32,
    /// DAC code nulling the axis in the antiparallel position.
    #[arg(long, allow_hyphen_values = true)]
    pub dac2: i32,
    /// Axis reading at DAC1, R1 (nT): residual correction.
    #[arg(long, allow_hyphen_values = true, requires = "r2")]
    pub r1: Option<f64>,
    /// Axis reading at DAC2, R2 (nT).
    #[arg(long, allow_hyphen_values = true, requires = "r1")]
    pub r2: Option<f64>,
    /// Standard uncertainty of each residual reading (nT), e.g. the standard error of its
    /// window; without it only the display resolution is counted for measured residuals.
    #[arg(long = "r-u", requires = "r1")]
    pub r_u: Option<f64>,
    /// Site difference ΔF = F(reference pillar) − F(sensor) (nT).
    #[arg(long = "delta-f", allow_hyphen_values = true)]
    pub delta_f: Option<f64>,
    /// Standard uncertainty of ΔF (nT).
    #[arg(long = "delta-f-u")]
    pub delta_f_u: Option<f64>,
    /// Transverse readings in the parallel position, `A,B` (nT): misalignment correction.
    #[arg(long, allow_hyphen_values = true, requires = "transverse2")]
    pub transverse1: Option<ReadingPair>,
    /// Transverse readings in the antiparallel position, `A,B` (nT).
    #[arg(long, allow_hyphen_values = true, requires = "transverse1")]
    pub transverse2: Option<ReadingPair>,
    /// Standard deviation of the reference F samples in the parallel window (nT).
    #[arg(long, requires_all = ["f1_count", "f2_std", "f2_count"])]
    pub f1_std: Option<f64>,
    /// Number of reference F samples in the parallel window.
    #[arg(long, requires = "f1_std")]
    pub f1_count: Option<usize>,
    /// Standard deviation of the reference F samples in the antiparallel window (nT).
    #[arg(long, requires = "f1_std")]
    pub f2_std: Option<f64>,
    /// Number of reference F samples in the antiparallel window.
    #[arg(long, requires = "f1_std")]
    pub f2_count: Option<usize>,
    /// Null tolerance (nT): unmeasured residuals are taken within ±this.
    #[arg(long, default_value_t = Tolerances::default().null_max_nt)]
    pub null_max: f64,
    /// Transverse tolerance (nT): unmeasured transverse readings are taken within ±this.
    #[arg(long, default_value_t = Tolerances::default().transverse_max_nt)]
    pub transverse_max: f64,
}

/// The measurement the arguments describe.
pub fn measurement(args: &K1Args) -> K1Measurement {
    let reference_f = match (args.f1_std, args.f1_count, args.f2_std, args.f2_count) {
        (Some(s1), Some(n1), Some(s2), Some(n2)) => Some([
            MeanSpread {
                std_dev_nt: s1,
                count: n1,
            },
            MeanSpread {
                std_dev_nt: s2,
                count: n2,
            },
        ]),
        _ => None,
    };
    K1Measurement {
        f_nt: [args.f1, args.f2],
        dac: [args.dac1, args.dac2],
        residual_nt: args.r1.zip(args.r2).map(|(a, b)| [a, b]),
        site_difference_nt: args.delta_f,
        transverse_nt: args
            .transverse1
            .zip(args.transverse2)
            .map(|(a, b)| [a.0, b.0]),
        uncertainty: K1UncertaintyInputs {
            reference_f,
            // A standard uncertainty given directly is a spread of one sample.
            reading: args.r_u.map(|u| {
                [MeanSpread {
                    std_dev_nt: u,
                    count: 1,
                }; 2]
            }),
            site_difference_u_nt: args.delta_f_u,
            null_max_nt: args.null_max,
            transverse_max_nt: args.transverse_max,
            ..K1UncertaintyInputs::default()
        },
    }
}

/// The JSON printed by `taratura k1`.
pub fn k1_json(args: &K1Args) -> anyhow::Result<Value> {
    let result = k1_refined(&measurement(args)).context("computing K1")?;
    Ok(json!({
        "k1_report": result.k1_report,
        "k1": result.k1,
        "refined_minus_report_ppm": result.refined_minus_report_ppm,
        "uncertainty_ppm": result.uncertainty.combined_ppm,
        "uncertainty_nt_per_code": result.uncertainty.combined_nt_per_code,
        "field_along_axis_nt": result.field_along_axis_nt,
        "corrections": result.corrections,
        "uncertainty": result.uncertainty,
    }))
}

/// Write `value` as pretty JSON and a newline.
pub(crate) fn write_json(value: &Value, mut out: impl Write) -> anyhow::Result<()> {
    serde_json::to_writer_pretty(&mut out, value).context("writing JSON")?;
    writeln!(out).context("writing JSON")?;
    Ok(())
}

pub fn run(args: K1Args) -> anyhow::Result<()> {
    write_json(&k1_json(&args)?, std::io::stdout().lock())
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::cli::{Cli, Command};

    fn parse(extra: &[&str]) -> K1Args {
        let mut argv = vec!["taratura", "k1"];
        argv.extend_from_slice(extra);
        match Cli::try_parse_from(argv).expect("valid arguments").command {
            Command::K1(args) => args,
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn plain_formula_with_negative_codes() {
        let args = parse(&[
            "--f1", "46000", "--f2", "46010", "--dac1", "-21000", "--dac2", "21000",
        ]);
        let v = k1_json(&args).expect("valid");
        assert_eq!(v["k1_report"], json!(92_010.0 / 42_000.0));
        assert_eq!(v["k1"], v["k1_report"]);
        assert_eq!(v["corrections"], json!([]));
        // Unmeasured residuals dominate: √2·(1/√3)/42 000 relative to K1.
        let null = 2f64.sqrt() / 3f64.sqrt() / 42_000.0 / (92_010.0 / 42_000.0) * 1e6;
        let got = v["uncertainty"]["null_residual"]["ppm"]
            .as_f64()
            .expect("number");
        assert!((got - null).abs() < 1e-9, "{got} vs {null}");
    }

    #[test]
    fn refinements_with_hyphenated_pairs() {
        let args = parse(&[
            "--f1",
            "46000",
            "--f2",
            "46010",
            "--dac1",
            "-21000",
            "--dac2",
            "21000",
            "--r1",
            "-0.4",
            "--r2",
            "0.3",
            "--delta-f",
            "1.5",
            "--transverse1",
            "-30,40",
            "--transverse2",
            "20,-10",
        ]);
        assert_eq!(args.transverse1, Some(ReadingPair([-30.0, 40.0])));
        let v = k1_json(&args).expect("valid");
        let b1 = ((46_000.0f64 - 1.5).powi(2) - 900.0 - 1600.0).sqrt();
        let b2 = ((46_010.0f64 - 1.5).powi(2) - 400.0 - 100.0).sqrt();
        let expected = -(b1 + b2 + 0.4 + 0.3) / (-42_000.0);
        let got = v["k1"].as_f64().expect("number");
        assert!((got - expected).abs() < 1e-12, "{got} vs {expected}");
        assert_eq!(v["corrections"].as_array().map(Vec::len), Some(3));
    }

    #[test]
    fn residual_uncertainty_option_enters_the_null_term() {
        let args = parse(&[
            "--f1", "46000", "--f2", "46000", "--dac1", "-21000", "--dac2", "21000", "--r1", "0.2",
            "--r2", "-0.1", "--r-u", "0.05",
        ]);
        let v = k1_json(&args).expect("valid");
        let res = 0.01 / 12f64.sqrt();
        let expected = (2.0 * (0.05f64 * 0.05 + res * res)).sqrt() / 42_000.0;
        let got = v["uncertainty"]["null_residual"]["nt_per_code"]
            .as_f64()
            .expect("number");
        assert!((got - expected).abs() < 1e-18, "{got} vs {expected}");
    }

    #[test]
    fn bad_pair_and_missing_partner_are_refused() {
        assert!("1,2,3".parse::<ReadingPair>().is_err());
        assert!("1,x".parse::<ReadingPair>().is_err());
        let argv = [
            "taratura", "k1", "--f1", "1", "--f2", "1", "--dac1", "1", "--dac2", "2", "--r1", "0",
        ];
        assert!(Cli::try_parse_from(argv).is_err(), "--r1 needs --r2");
    }

    #[test]
    fn equal_codes_are_an_error_naming_them() {
        let args = parse(&["--f1", "1", "--f2", "1", "--dac1", "7", "--dac2", "7"]);
        let err = k1_json(&args).expect_err("equal codes");
        assert!(format!("{err:#}").contains("DAC1 and DAC2 are equal (7)"));
    }

    #[test]
    fn writes_one_json_document() {
        let mut out = Vec::new();
        write_json(&json!({"k1": 2.0}), &mut out).expect("write");
        let text = String::from_utf8(out).expect("utf-8");
        assert!(text.ends_with("}\n"));
        let back: Value = serde_json::from_str(&text).expect("JSON");
        assert_eq!(back["k1"], json!(2.0));
    }
}
