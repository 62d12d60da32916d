//! The `taratura` command line: `serve` and the scripting subcommands (JSON on stdout).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod archive;
pub mod convert;
pub mod decode;
pub mod def;
pub mod iaga;
pub mod k1;
pub mod k2;
pub mod serve;
pub mod simulate;
pub mod user;
pub mod vector;

#[derive(Debug, Parser)]
#[command(
    name = "taratura",
    version,
    about = "Guided calibration of LEMI-025 fluxgate magnetometers"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the server: API, live stream and the bundled web interface.
    Serve(Box<serve::ServeArgs>),
    /// Decode a raw LEMI-025 capture or a LemiBin recording to JSON Lines (one line per sample,
    /// then one line of statistics).
    Decode(decode::DecodeArgs),
    /// A LemiBin recording, card file or 10 Hz text file as an IAGA-2002 or ImagCDF day file of
    /// filtered 1-second or 1-minute values, or as a LemiBin recording.
    Convert(convert::ConvertArgs),
    /// Vendor .def coefficient files: show as JSON, write from JSON.
    Def(def::DefArgs),
    /// IAGA-2002 files: statistics, and the comparison of two instruments (part 3).
    Iaga(iaga::IagaArgs),
    /// K1 of one axis from the parallel/antiparallel measurement (JSON on stdout).
    K1(k1::K1Args),
    /// K and the new K2 of one axis from the DAC-step measurement (JSON on stdout).
    K2(k2::K2Args),
    /// Scalar calibration: scale factors, offsets and non-orthogonality from orientations
    /// against F, and readings corrected by them (JSON).
    Vector(vector::VectorArgs),
    /// Users of the server: add, set a password, list (JSON on stdout).
    User(user::UserArgs),
    /// Simulated LEMI-025 and GSM-90 on pseudo-terminals, with an HTTP control interface.
    Simulate(simulate::SimulateArgs),
    /// The shared archive: the observatories' tokens (JSON on stdout).
    Archive(archive::ArchiveArgs),
}

/// Parses the command line, runs the subcommand, and turns an error into one line on stderr
/// and a non-zero exit status.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Serve(args) => serve::run(*args),
        Command::Convert(args) => convert::run(args),
        Command::Decode(args) => decode::run(args),
        Command::Def(args) => def::run(args),
        Command::Iaga(args) => iaga::run(args),
        Command::K1(args) => k1::run(args),
        Command::K2(args) => k2::run(args),
        Command::Vector(args) => vector::run(args),
        Command::User(args) => user::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Archive(args) => archive::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("taratura: {}", one_line(&err));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line: scripts read stderr line by line.
fn one_line(err: &anyhow::Error) -> String {
    err.chain()
        .map(|cause| cause.to_string())
        .collect::<Vec<_>>()
        .join(": ")
        .replace('\n', " ")
}
