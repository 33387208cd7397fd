//! `fracsim-plot`: parses the command line and calls [`fracsim_plot::run`].
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use fracsim_plot::cli::Cli;

fn main() -> ExitCode {
    // clap exits with status 2 on usage errors and 0 for --help/--version.
    let cli = Cli::parse();
    match fracsim_plot::run(&cli, &mut std::io::stdout().lock()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fracsim-plot: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
