//! `fracsim-plot`: reads fracsim MCAP recordings — per-topic summary, the model's headline
//! numbers beside the papers' and the frequency response, PNG plots — and lists the nodes a
//! scenario runs (for `launch-scripts/run.sh`).
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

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

use fracsim_scenario::{NodeKind, Scenario, ScenarioArgs, ScenarioError};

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

/// Loads a scenario as the launcher runs it, each node its own process
/// ([`ScenarioArgs::load`]), naming the node on error.
pub fn load_graph_scenario(args: &ScenarioArgs) -> Result<Scenario, PlotError> {
    args.load().map_err(|source| PlotError::Scenario { node: node_of_error(&source).to_string(), source })
}

/// The scenario's nodes in the order the launcher starts them: the live view (whose port may
/// be taken) first, then the recorder, the sim last.
pub fn start_order(scenario: &Scenario) -> Vec<NodeKind> {
    let mut nodes = scenario.nodes();
    nodes.sort_by_key(|n| match n {
        NodeKind::Foxglove => 0,
        NodeKind::Recorder => 1,
        NodeKind::Controller => 2,
        NodeKind::Road => 3,
        NodeKind::Sim => 4,
    });
    nodes
}

fn optional_scenario(s: &OptionalScenario) -> Result<Option<Scenario>, PlotError> {
    s.scenario.as_deref().map(|p| load_scenario(p, &s.overrides)).transpose()
}

/// Runs one subcommand, writing its output to `out`.
pub fn run(cli: &Cli, out: &mut impl Write) -> Result<(), PlotError> {
    match &cli.command {
        Command::Nodes { scenario } => {
            let sc = load_graph_scenario(scenario)?;
            for n in start_order(&sc) {
                writeln!(out, "{}", n.name())?;
            }
        }
        Command::Plan { scenario } => {
            let sc = load_graph_scenario(scenario)?;
            let nodes: Vec<&str> = start_order(&sc).iter().map(|n| n.name()).collect();
            writeln!(out, "name={}", sc.scenario.name)?;
            writeln!(out, "model={}", sc.sim.model.name())?;
            writeln!(out, "mode={:?}", sc.sim.mode)?;
            writeln!(out, "pace={:?}", sc.sim.pace)?;
            writeln!(out, "duration_s={}", sc.scenario.duration_s)?;
            writeln!(
                out,
                "out={}",
                sc.recorder.out.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
            )?;
            writeln!(out, "nodes={}", nodes.join(" "))?;
            writeln!(out, "namespace={}", sc.transport.namespace)?;
        }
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
