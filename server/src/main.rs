//! `taratura`: the server and the scripting command line.

use std::process::ExitCode;

fn main() -> ExitCode {
    taratura_server::cli::main()
}
