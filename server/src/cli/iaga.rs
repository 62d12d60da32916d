//! `taratura iaga stats FILE`: summary statistics of an IAGA-2002 file as JSON.
//! `taratura iaga compare REFERENCE CANDIDATE`: part 3's comparison statistics as JSON.

use std::path::PathBuf;

use anyhow::Context;
use chrono::{DateTime, SecondsFormat, Utc};
use clap::{Args, Subcommand};
use serde_json::{Map, Value, json};
use taratura_shared::comparison::{
    ComparisonReport, DEFAULT_TOLERANCE, ElementJob, ElementOutcome, ElementPair, Precision,
    compare_iaga_running,
};
use taratura_shared::iaga::{IagaFile, IagaStats, iaga_stats, parse_iaga};

#[derive(Debug, Args)]
pub struct IagaArgs {
    #[command(subcommand)]
    pub command: IagaCommand,
}

#[derive(Debug, Subcommand)]
pub enum IagaCommand {
    /// Print station, record count, channels, time span, cadence and per-channel missing
    /// count, mean, min and max of an IAGA-2002 file.
    Stats {
        /// The IAGA-2002 file (.min, .sec, …).
        file: PathBuf,
    },
    /// Compare a candidate instrument's file with a reference instrument's file over the
    /// times both cover (part 3 of the procedure): per element the mean and standard
    /// deviation of candidate − reference, and the fitted line candidate = ratio · reference +
    /// offset with the ratio's standard error and its departure from 1 in ppm.
    ///
    /// The standard errors include the data's resolution (found from the values: 0.01 for
    /// IAGA-2002's two decimals) and count correlated residuals as fewer points; a ratio
    /// whose standard error exceeds the tolerance is reported as not resolvable from these
    /// data (`resolvable`, `verdict`), with the reference span that would resolve it.
    Compare {
        /// The reference magnetometer's IAGA-2002 file.
        reference: PathBuf,
        /// The calibrated instrument's IAGA-2002 file, at the same cadence.
        candidate: PathBuf,
        /// An element to compare: `H` (same code in both files) or `H=X` (reference H with
        /// candidate X). Repeat for more; by default every code the two files share.
        #[arg(long = "pair", value_name = "REF[=CAND]")]
        pairs: Vec<ElementPair>,
        /// The resolution both files' values were rounded to, in their unit (e.g. 0.1 for an
        /// instrument that resolves 0.1 nT written with two decimals). Default: found from
        /// each column's values.
        #[arg(long, value_name = "Q", value_parser = resolution, allow_negative_numbers = true)]
        resolution: Option<f64>,
        /// The reference's resolution alone (overrides --resolution for it).
        #[arg(long, value_name = "Q", value_parser = resolution, allow_negative_numbers = true)]
        reference_resolution: Option<f64>,
        /// The candidate's resolution alone (overrides --resolution for it).
        #[arg(long, value_name = "Q", value_parser = resolution, allow_negative_numbers = true)]
        candidate_resolution: Option<f64>,
        /// The tolerance on |ratio − 1| that matters (5e-4 = 500 ppm): a ratio whose standard
        /// error exceeds it is not resolvable from the data.
        #[arg(long, value_name = "RATIO", default_value_t = DEFAULT_TOLERANCE, value_parser = tolerance)]
        tolerance: f64,
        /// Compare files whose headers name different stations (refused by default, as the
        /// likely wrong file).
        #[arg(long)]
        any_station: bool,
        /// Fit no drift beside the scale: by default a smooth drift in time (a line, and on
        /// records of days the curve of periods down to two days) is fitted, as two fluxgates
        /// drift apart with their temperatures (docs/comparison.md).
        #[arg(long)]
        no_drift: bool,
        /// Move the candidate by the time shift found from the data before the fit (when the
        /// shift is resolvable: its error within a tenth of the cadence). The shift is reported
        /// either way, per element, as `time_shift_s` and `time_shift_std_error_s`.
        #[arg(long)]
        align_time: bool,
    },
}

pub fn run(args: IagaArgs) -> anyhow::Result<()> {
    match args.command {
        IagaCommand::Stats { file } => {
            let bytes =
                std::fs::read(&file).with_context(|| format!("reading {}", file.display()))?;
            let json = stats_json(&bytes).with_context(|| file.display().to_string())?;
            println!("{json}");
        }
        IagaCommand::Compare {
            reference,
            candidate,
            pairs,
            resolution,
            reference_resolution,
            candidate_resolution,
            tolerance,
            any_station,
            no_drift,
            align_time,
        } => {
            // Two day-long 1-second files take tens of milliseconds each to read and parse:
            // both at once.
            let (reference, candidate) = std::thread::scope(|scope| {
                let reference = scope.spawn(|| read_iaga(&reference));
                let candidate = read_iaga(&candidate);
                (joined(reference), candidate)
            });
            let (reference, candidate) = (reference?, candidate?);
            let precision = Precision {
                reference_resolution: reference_resolution.or(resolution),
                candidate_resolution: candidate_resolution.or(resolution),
                tolerance,
                any_station,
                drift: !no_drift,
                align_time,
            };
            let report =
                compare_iaga_running(&reference, &candidate, &pairs, &precision, on_threads)?;
            println!("{}", comparison_json(&report)?);
            // The process ends here: giving two days of records back to the allocator page by
            // page would only delay the exit (a tenth of the run); the system takes them whole.
            std::mem::forget((reference, candidate));
        }
    }
    Ok(())
}

/// Each element compared on its own thread (the statistics of one element sort a day of
/// values twice); the outcomes in the elements' order.
fn on_threads(jobs: Vec<ElementJob<'_>>) -> Vec<ElementOutcome> {
    std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .into_iter()
            .map(|job| scope.spawn(move || job.run()))
            .collect();
        handles.into_iter().map(joined).collect()
    })
}

/// A scoped thread's result; a panic in it is carried on in this thread, as if it had run here.
fn joined<T>(handle: std::thread::ScopedJoinHandle<'_, T>) -> T {
    match handle.join() {
        Ok(value) => value,
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

fn resolution(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(value) if value.is_finite() && value >= 0.0 => Ok(value),
        _ => Err(format!(
            "'{text}' is not a resolution: give a number of at least 0 in the values' unit \
             (0.01)"
        )),
    }
}

fn tolerance(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(value) if value.is_finite() && value > 0.0 => Ok(value),
        _ => Err(format!(
            "'{text}' is not a tolerance: give |ratio − 1| as a number above 0 (5e-4 for 500 \
             ppm)"
        )),
    }
}

fn read_iaga(path: &std::path::Path) -> anyhow::Result<IagaFile> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    parse_iaga(&bytes).with_context(|| path.display().to_string())
}

/// The report as JSON, each element with its scale error and the error's standard error in
/// ppm beside the ratio.
pub fn comparison_json(report: &ComparisonReport) -> anyhow::Result<Value> {
    let mut json = serde_json::to_value(report).context("encoding the comparison")?;
    if let Some(elements) = json["elements"].as_array_mut() {
        for (element, compared) in elements.iter_mut().zip(&report.elements) {
            element["scale_error_ppm"] = Value::from(compared.stats.scale_error_ppm());
            element["scale_ratio_std_error_ppm"] =
                Value::from(compared.stats.scale_ratio_std_error * 1e6);
        }
    }
    Ok(json)
}

/// The JSON of `taratura iaga stats` for the bytes of an IAGA-2002 file.
pub fn stats_json(bytes: &[u8]) -> anyhow::Result<Value> {
    Ok(to_json(&iaga_stats(bytes)?))
}

fn iso(time: Option<DateTime<Utc>>) -> Value {
    match time {
        Some(time) => Value::from(time.to_rfc3339_opts(SecondsFormat::AutoSi, true)),
        None => Value::Null,
    }
}

fn to_json(stats: &IagaStats) -> Value {
    let per_channel: Map<String, Value> = stats
        .per_channel
        .iter()
        .map(|channel| {
            (
                channel.element.clone(),
                json!({
                    "missing": channel.missing,
                    "mean": channel.mean,
                    "min": channel.min,
                    "max": channel.max,
                }),
            )
        })
        .collect();
    json!({
        "station": stats.station,
        "records": stats.records,
        "channels": stats.channels,
        "start": iso(stats.start),
        "end": iso(stats.end),
        "cadence_s": stats.cadence_s,
        "per_channel": per_channel,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = " IAGA CODE              TST                                          |
DATE       TIME         DOY     TSTH      TSTD      TSTZ      TSTF   |
2020-01-01 00:00:00.000 001         1.00      5.00  99999.00  88888.00
2020-01-01 00:00:01.500 001         2.00     -5.00  99999.00  88888.00
";

    #[test]
    fn stats_json_layout() {
        let json = stats_json(TEXT.as_bytes()).expect("valid");
        assert_eq!(
            json,
            json!({
                "station": "TST",
                "records": 2,
                "channels": ["H", "D", "Z", "F"],
                "start": "2020-01-01T00:00:00Z",
                "end": "2020-01-01T00:00:01.500Z",
                "cadence_s": 1.5,
                "per_channel": {
                    "H": {"missing": 0, "mean": 1.5, "min": 1.0, "max": 2.0},
                    "D": {"missing": 0, "mean": 0.0, "min": -5.0, "max": 5.0},
                    "Z": {"missing": 2, "mean": null, "min": null, "max": null},
                    "F": {"missing": 2, "mean": null, "min": null, "max": null},
                }
            })
        );
    }

    #[test]
    fn errors_name_the_line() {
        let text = format!("{TEXT}2020-01-01 00:00:02.000 001 1 2 x 4\n");
        let err = stats_json(text.as_bytes()).expect_err("bad number");
        assert_eq!(
            err.to_string(),
            "line 5: bad number \"x\" for element Z (column 6)"
        );
    }
}
