//! `taratura convert DAY.bin --to iaga2002 --cadence 1s|1min`: a LemiBin recording as an
//! IAGA-2002 day file of filtered 1-second or 1-minute values (the vendor's "Bin → IAGA").

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};
use taratura_shared::convert::Cadence;
use taratura_shared::convert_lemibin::{Site, lemibin_to_iaga};
use taratura_shared::iaga::write_iaga;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Target {
    /// IAGA-2002 text.
    Iaga2002,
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
    /// The LemiBin recording (one UT day, as the server writes them).
    pub file: PathBuf,
    /// The output format.
    #[arg(long, value_enum)]
    pub to: Target,
    /// The output cadence.
    #[arg(long, value_enum)]
    pub cadence: CadenceArg,
    /// The observatory's IAGA code (three upper-case letters or digits).
    #[arg(long, default_value = "LEM", value_name = "CODE")]
    pub station: String,
    /// The observatory's name for the header (default: the code).
    #[arg(long, value_name = "NAME")]
    pub station_name: Option<String>,
    /// The institute for the header's "Source of Data".
    #[arg(long, default_value = "Taratura (LEMI-025 LemiBin conversion)")]
    pub source: String,
    /// Geodetic latitude of the observatory, degrees north.
    #[arg(long, allow_negative_numbers = true)]
    pub latitude: Option<f64>,
    /// Geodetic longitude of the observatory, degrees east (written 0–360).
    #[arg(long, allow_negative_numbers = true)]
    pub longitude: Option<f64>,
    /// Elevation of the observatory, metres.
    #[arg(long, allow_negative_numbers = true)]
    pub elevation: Option<f64>,
    /// Seconds between a frame's GPS mark and its first sample (the vendor says 0.3); a
    /// multiple of 0.1 s, so that the readings fall on the 10 Hz grid.
    #[arg(long, default_value_t = 0.3, allow_negative_numbers = true)]
    pub time_shift: f64,
    /// Write here instead of to stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn run(args: ConvertArgs) -> anyhow::Result<()> {
    let bytes =
        std::fs::read(&args.file).with_context(|| format!("reading {}", args.file.display()))?;
    let text = convert(&bytes, &args).with_context(|| args.file.display().to_string())?;
    match &args.out {
        Some(path) => {
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?
        }
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes())
                .context("writing to stdout")?;
            out.flush().context("writing to stdout")?;
        }
    }
    Ok(())
}

/// The IAGA-2002 text for the bytes of a LemiBin file.
pub fn convert(bytes: &[u8], args: &ConvertArgs) -> anyhow::Result<String> {
    let Target::Iaga2002 = args.to;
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
        CadenceArg::OneSecond => Cadence::Second,
        CadenceArg::OneMinute => Cadence::Minute,
    };
    let converted = lemibin_to_iaga(bytes, cadence, args.time_shift, &site)?;
    Ok(write_iaga(&converted.header, &converted.records)?)
}
