//! `taratura convert FILE --to iaga2002|imagcdf|lemibin [--cadence 1s|1min]`: one of the
//! LEMI-025's files — a LemiBin recording, a compact-flash card file, a 10 Hz text file; the
//! format told by the content, or `--from` — as an IAGA-2002 or ImagCDF day file of filtered
//! 1-second or 1-minute values (the vendor's "Bin → IAGA"), or as a LemiBin recording.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, ValueEnum};
use taratura_shared::convert::Cadence;
use taratura_shared::convert_file::{recording_to_iaga, recording_to_imagcdf};
use taratura_shared::convert_lemibin::Site;
use taratura_shared::iaga::write_iaga;
use taratura_shared::ten_hz::{InputFormat, TenHzRecording};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Target {
    /// IAGA-2002 text.
    Iaga2002,
    /// INTERMAGNET's ImagCDF 1.3 (binary; with `--out DIR`, the standard's file name).
    Imagcdf,
    /// MagPy's LemiBin recording (the 10 Hz readings, unfiltered).
    Lemibin,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Source {
    /// A LemiBin recording (as the server writes them).
    Lemibin,
    /// The instrument's compact-flash card file (512-byte blocks).
    Card,
    /// The vendor program's 10 Hz text file.
    Text,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CadenceArg {
    /// 1-second values (Gaussian filter from 10 Hz).
    #[value(name = "1s")]
    OneSecond,
    /// 1-minute values (INTERMAGNET Gaussian filter from the 1-second values).
    #[value(name = "1min")]
    OneMinute,
}

#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// The file: a LemiBin recording, a card file or a 10 Hz text file (one UT day or less).
    pub file: PathBuf,
    /// The output format.
    #[arg(long, value_enum)]
    pub to: Target,
    /// The input format, if its content should not decide.
    #[arg(long, value_enum)]
    pub from: Option<Source>,
    /// The output cadence (for iaga2002 and imagcdf).
    #[arg(long, value_enum, required_if_eq_any([("to", "iaga2002"), ("to", "imagcdf")]))]
    pub cadence: Option<CadenceArg>,
    /// The observatory's IAGA code (three upper-case letters or digits).
    #[arg(long, default_value = "LEM", value_name = "CODE")]
    pub station: String,
    /// The observatory's name for the header (default: the code).
    #[arg(long, value_name = "NAME")]
    pub station_name: Option<String>,
    /// The institute: the IAGA-2002 "Source of Data", the ImagCDF "Institution".
    #[arg(long, default_value = "Taratura (LEMI-025 LemiBin conversion)")]
    pub source: String,
    /// Geodetic latitude of the observatory, degrees north.
    #[arg(long, allow_negative_numbers = true)]
    pub latitude: Option<f64>,
    /// Geodetic longitude of the observatory, degrees east (IAGA-2002 writes 0–360).
    #[arg(long, allow_negative_numbers = true)]
    pub longitude: Option<f64>,
    /// Elevation of the observatory, metres.
    #[arg(long, allow_negative_numbers = true)]
    pub elevation: Option<f64>,
    /// Seconds between the file's time and the reading: a frame's or card block's GPS mark
    /// and its first sample (default 0.3, the vendor's), a text file's time and the reading
    /// (default 0). A multiple of 0.1 s, so that the readings fall on the 10 Hz grid.
    #[arg(long, allow_negative_numbers = true)]
    pub time_shift: Option<f64>,
    /// The sensor id of a LemiBin output (default: the input's, else `LEMI025_<station>`).
    #[arg(long, value_name = "ID")]
    pub sensor_id: Option<String>,
    /// Write here instead of to stdout; an existing directory takes the ImagCDF standard's
    /// file name (e.g. `aqu_20261211_pt1s_1.cdf`).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// What a conversion gives: the bytes, the ImagCDF name if any, and the parts of the input
/// left out.
pub struct Output {
    pub bytes: Vec<u8>,
    pub standard_name: Option<String>,
    pub warnings: Vec<String>,
}

pub fn run(args: ConvertArgs) -> anyhow::Result<()> {
    let bytes =
        std::fs::read(&args.file).with_context(|| format!("reading {}", args.file.display()))?;
    let output = convert(&bytes, &args).with_context(|| args.file.display().to_string())?;
    for warning in &output.warnings {
        eprintln!("taratura: warning: {}: {warning}", args.file.display());
    }
    match &args.out {
        Some(path) => {
            let path = match (&output.standard_name, path.is_dir()) {
                (Some(name), true) => path.join(name),
                _ => path.clone(),
            };
            write_file(&path, &output.bytes)?;
        }
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(&output.bytes).context("writing to stdout")?;
            out.flush().context("writing to stdout")?;
        }
    }
    Ok(())
}

fn write_file(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// The output for the bytes of an input file.
pub fn convert(bytes: &[u8], args: &ConvertArgs) -> anyhow::Result<Output> {
    let recording = match args.from {
        Some(source) => {
            let format = match source {
                Source::Lemibin => InputFormat::LemiBin,
                Source::Card => InputFormat::Card,
                Source::Text => InputFormat::Text,
            };
            let shift = args.time_shift.unwrap_or(format.default_time_shift_s());
            TenHzRecording::read(bytes, format, shift)?
        }
        None => TenHzRecording::read_any(bytes, args.time_shift)?,
    };
    let mut warnings = recording.problems.clone();
    let site = Site {
        station_code: args.station.clone(),
        station_name: args
            .station_name
            .clone()
            .unwrap_or_else(|| args.station.clone()),
        source: args.source.clone(),
        latitude: args.latitude,
        longitude: args.longitude,
        elevation_m: args.elevation,
    };
    let cadence = match args.cadence {
        Some(CadenceArg::OneSecond) => Cadence::Second,
        Some(CadenceArg::OneMinute) => Cadence::Minute,
        // clap requires it for the filtered outputs.
        None => Cadence::Second,
    };
    Ok(match args.to {
        Target::Iaga2002 => {
            let converted = recording_to_iaga(&recording, cadence, &site)?;
            Output {
                bytes: write_iaga(&converted.header, &converted.records)?.into_bytes(),
                standard_name: None,
                warnings,
            }
        }
        Target::Imagcdf => {
            let (cdf, _) = recording_to_imagcdf(&recording, cadence, &site, chrono::Utc::now())?;
            Output {
                bytes: cdf.to_bytes()?,
                standard_name: Some(cdf.file_name),
                warnings,
            }
        }
        Target::Lemibin => {
            let sensor_id = args
                .sensor_id
                .clone()
                .unwrap_or_else(|| recording.sensor_id());
            // LemiBin frames carry GPS marks: the vendor's shift after their first reading.
            let shift = InputFormat::LemiBin.default_time_shift_s();
            let (bytes, left_out) = recording.to_lemibin(&sensor_id, shift)?;
            warnings.extend(left_out);
            Output {
                bytes,
                standard_name: None,
                warnings,
            }
        }
    })
}
