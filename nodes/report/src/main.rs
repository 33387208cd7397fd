//! `fracsim-report`: parses the command line and calls [`fracsim_report::run`].
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use fracsim_report::{Length, Options};

/// Reproduces the figures and tables of the four papers through the node graph and writes
/// DIR/README.md with PNGs, each of our numbers beside the paper's.
///
/// Every paper case runs through launch-scripts/run.sh (lockstep, pace max), so the node
/// binaries must be built (FRACSIM_BIN_DIR, else target/release or target/debug; reproduce.sh
/// builds them). One progress line per case. Exit status: 0 when the report is written, 1 when a
/// run or a file failed (the case and its log are named), 2 on invalid arguments.
#[derive(Debug, Parser)]
#[command(name = "fracsim-report", version)]
struct Cli {
    /// The report directory (README.md, PNGs, runs/ with the recordings and logs).
    #[arg(long, default_value = "recordings/report", value_name = "DIR")]
    out: PathBuf,
    /// Short runs and coarse grids (for CI): the same cases, not the published numbers.
    #[arg(long)]
    short: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let options = Options {
        out_dir: cli.out,
        length: if cli.short { Length::Short } else { Length::Full },
        repo: None,
        bin_dir: None,
    };
    match fracsim_report::run(&options, &mut std::io::stdout()) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fracsim-report: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
