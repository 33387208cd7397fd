//! `fracsim-plot`: reads fracsim MCAP recordings — per-topic summary, the model's headline
//! numbers beside the papers' and the frequency response, PNG plots.
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod accounting;
pub mod cli;
pub mod metrics;
pub mod metrics_pass;
pub mod png;
pub mod recording;
pub mod scan;
pub mod seq_runs;
pub mod series;
pub mod summary;

use std::io::Write;

use fracsim_scenario::{NodeKind, Scenario, ScenarioError};

use crate::cli::{Cli, Command, OptionalScenario};
use crate::recording::RecordingError;

/// Exit code for a bad scenario or bad arguments.
pub const EXIT_BAD_SCENARIO: u8 = 2;
/// Exit code for a runtime failure (unreadable recording, plotting error).
pub const EXIT_FAILURE: u8 = 1;
/// Exit code of `summary` for a recording of an incomplete run (stopped, diverged, failed, or
/// without a final status): the summary is printed, without metrics.
pub const EXIT_INCOMPLETE: u8 = 3;

/// What `fracsim-plot` can fail with.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The scenario is invalid; `node` is the node whose section holds the error.
    #[error("bad scenario (node: {node}): {source}")]
    Scenario {
        /// `sim`, `road`, `controller`, `recorder` or `every node`.
        node: String,
        /// The scenario error (file, section, field, value).
        source: ScenarioError,
    },
    /// The recording could not be read.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// The summary could not be computed.
    #[error(transparent)]
    Summary(#[from] summary::SummaryError),
    /// The PNG could not be written.
    #[error(transparent)]
    Png(#[from] png::PngError),
    /// The recording has no model state to plot.
    #[error("{0}: no model state topic in the recording")]
    NoModel(String),
    /// Writing to stdout failed.
    #[error("writing output: {0}")]
    Io(#[from] std::io::Error),
    /// The recording does not hold a complete run (the summary was printed).
    #[error("{path}: run incomplete: {why}")]
    Incomplete {
        /// The recording.
        path: String,
        /// Why.
        why: String,
    },
}

impl PlotError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Scenario { .. } => EXIT_BAD_SCENARIO,
            Self::Incomplete { .. } => EXIT_INCOMPLETE,
            _ => EXIT_FAILURE,
        }
    }
}

/// The node that reads the section an error is in (`every node` for `[scenario]`,
/// `[transport]` and file-level errors: every node loads the whole file).
pub fn node_of_error(e: &ScenarioError) -> &'static str {
    match e {
        ScenarioError::InFile { source, .. } => node_of_error(source),
        ScenarioError::Invalid { section, .. } => match section.split('.').next().unwrap_or_default() {
            "sim" => NodeKind::Sim.name(),
            "road" => NodeKind::Road.name(),
            "controller" => NodeKind::Controller.name(),
            "recorder" => NodeKind::Recorder.name(),
            "foxglove" => NodeKind::Foxglove.name(),
            _ => "every node",
        },
        _ => "every node",
    }
}

/// Loads a scenario, naming the node on error.
pub fn load_scenario(path: &std::path::Path, overrides: &[String]) -> Result<Scenario, PlotError> {
    Scenario::load(path, overrides)
        .map_err(|source| PlotError::Scenario { node: node_of_error(&source).to_string(), source })
}

fn optional_scenario(s: &OptionalScenario) -> Result<Option<Scenario>, PlotError> {
    s.scenario.as_deref().map(|p| load_scenario(p, &s.overrides)).transpose()
}

/// Runs one subcommand, writing its output to `out`.
pub fn run(cli: &Cli, out: &mut impl Write) -> Result<(), PlotError> {
    match &cli.command {
        Command::Summary { recording, scenario } => {
            let sc = optional_scenario(scenario)?;
            let summary = summary::summarize(recording, sc.as_ref())?;
            write!(out, "{summary}")?;
            if let Some(why) = summary.incomplete {
                return Err(PlotError::Incomplete { path: recording.display().to_string(), why });
            }
        }
        Command::Png { recording, out: png_path } => {
            let (_, scan) = scan::scan(recording, false)?;
            let model = scan.model.ok_or_else(|| PlotError::NoModel(recording.display().to_string()))?;
            let (states, references) = scan::decimated(recording, &scan, png::WIDTH_PX as usize)?;
            let panels = series::panels(model, &states, &references);
            let title = recording.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
            png::write_png(&panels, &title, png_path)?;
            writeln!(out, "wrote {}", png_path.display())?;
        }
    }
    Ok(())
}
