//! Command line of `fracsim-plot`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Reads fracsim MCAP recordings: the run's summary, a PNG of the model's signals.
#[derive(Debug, Parser)]
#[command(name = "fracsim-plot", version)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// An optional scenario, for the summary's reference values.
#[derive(Debug, Clone, Args)]
pub struct OptionalScenario {
    /// The scenario the recording was made from (adds frequency response and paper values).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Overrides the run used, e.g. `--set road.speed_kmh=25` (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub overrides: Vec<String>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Prints a recording's per-topic counts, the model's metrics and the sim's last status with
    /// its per-input ages. A recording whose last status is not a FINISHED final status (the
    /// run stopped early, diverged, failed, or was cut) is a run incomplete: the summary says so
    /// instead of printing metrics and exits 3.
    Summary {
        /// The MCAP recording.
        recording: PathBuf,
        /// The scenario it was recorded from (optional).
        #[command(flatten)]
        scenario: OptionalScenario,
    },
    /// Writes a PNG of the recorded model's signals over time (half-car: y_C and φ).
    Png {
        /// The MCAP recording.
        recording: PathBuf,
        /// The PNG to write.
        out: PathBuf,
    },
}
