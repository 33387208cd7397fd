//! `fracsim-run`: parses the command line and runs the scenario's graph (see the library docs).

#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use fracsim_run::launch::LaunchArgs;

fn main() -> ExitCode {
    let args = LaunchArgs::parse();
    ExitCode::from(fracsim_run::launcher::run(&args))
}
