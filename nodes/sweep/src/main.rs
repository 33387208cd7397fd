//! `fracsim-sweep`: parses the command line and calls [`fracsim_sweep::run`].
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use fracsim_sweep::cli::Cli;

fn main() -> ExitCode {
    // clap exits with status 2 on usage errors and 0 for --help/--version.
    let cli = Cli::parse();
    match fracsim_sweep::run(&cli, &mut std::io::stdout().lock()) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            let code = e.exit_code();
            // Every variant's message already includes its cause.
            eprintln!("fracsim-sweep: {e}");
            ExitCode::from(code)
        }
    }
}
