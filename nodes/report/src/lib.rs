//! `fracsim-report`: reproduces the figures and tables of the four papers through the running
//! system and writes `recordings/report/README.md` with PNGs, each of our numbers beside the
//! paper's, the relative difference and a one-line reason where they differ.
//!
//! Every paper case runs through the real node graph (`launch-scripts/run.sh`, lockstep, pace
//! max); the parameter sweeps of seed 003 and the exact references (frequency responses, the
//! accurate VdP solver, closed forms) are computed in this process. `main.rs` only parses the
//! command line and calls [`run`].
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod chart;
pub mod errata;
pub mod graph;
pub mod seed000;
pub mod seed001;
pub mod seed002;
pub mod seed003;
pub mod signals;
pub mod table;

use std::fs;
use std::io::{self, Write};
use std::path::PathBuf;
use std::time::Instant;

use crate::graph::GraphRunner;
use crate::table::Comparison;

/// Exit status when the report could not be made.
pub const EXIT_FAILURE: u8 = 1;
/// Exit status for invalid arguments.
pub const EXIT_USAGE: u8 = 2;

/// Why the report failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A graph run did not exit 0.
    #[error("the run '{case}' failed ({status}); its log: {}", log.display())]
    Run {
        /// The case.
        case: String,
        /// How run.sh exited.
        status: String,
        /// The run's log.
        log: PathBuf,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// A recording could not be read or lacks what the section needs.
    #[error("{}: {message}", path.display())]
    Recording {
        /// The recording.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A parameter was out of range.
    #[error(transparent)]
    Param(#[from] fracsim_dynamics::ParamError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Chart(#[from] chart::ChartError),
    /// The repository (launch-scripts/run.sh) was not found.
    #[error("cannot find launch-scripts/run.sh above the current directory or the executable; run from the repository")]
    NoRepository,
}

impl ReportError {
    /// The process exit status for this error.
    pub fn exit_code(&self) -> u8 {
        EXIT_FAILURE
    }
}

/// How long the runs are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Length {
    /// The report as published: long enough for every steady state (minutes in all).
    Full,
    /// Short runs for CI: the same cases, shorter and on coarser grids.
    Short,
}

/// What a section produced.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Section {
    /// The heading.
    pub title: String,
    /// Markdown body (tables, text, figure links).
    pub markdown: String,
    /// Every comparison row of its tables, for tests and the summary.
    pub rows: Vec<Comparison>,
    /// PNG files written (names relative to the report directory).
    pub figures: Vec<String>,
}

/// Everything a section needs.
pub struct Context<'a> {
    /// The report directory.
    pub out_dir: PathBuf,
    /// Runs the graph.
    pub runner: GraphRunner,
    /// Run length.
    pub length: Length,
    /// Progress lines go here.
    pub progress: &'a mut dyn Write,
}

impl Context<'_> {
    /// `full` or `short` by the run length.
    pub fn pick<T>(&self, full: T, short: T) -> T {
        match self.length {
            Length::Full => full,
            Length::Short => short,
        }
    }

    /// The path of a figure in the report directory.
    pub fn figure_path(&self, name: &str) -> PathBuf {
        self.out_dir.join(name)
    }
}

/// The report's options.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The report directory (created; its README.md and PNGs are replaced).
    pub out_dir: PathBuf,
    /// Run length.
    pub length: Length,
    /// The repository (None: found from the current directory).
    pub repo: Option<PathBuf>,
    /// The node binaries (None: `FRACSIM_BIN_DIR`, else run.sh's default).
    pub bin_dir: Option<PathBuf>,
}

/// The finished report.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The sections in order.
    pub sections: Vec<Section>,
    /// The README written.
    pub readme: PathBuf,
    /// Wall time of the whole report (s).
    pub wall_s: f64,
}

impl Report {
    /// Every row whose quantity contains `needle`.
    pub fn rows_matching(&self, needle: &str) -> Vec<&Comparison> {
        self.sections.iter().flat_map(|s| &s.rows).filter(|r| r.quantity.contains(needle)).collect()
    }
}

/// Graph runs each section makes, for the progress count.
const GRAPH_RUNS: usize = seed000::GRAPH_RUNS
    + seed001::GRAPH_RUNS
    + seed002::GRAPH_RUNS
    + seed003::GRAPH_RUNS
    + errata::GRAPH_RUNS;

/// Makes the whole report.
pub fn run(options: &Options, progress: &mut dyn Write) -> Result<Report, ReportError> {
    let start = Instant::now();
    let repo = match &options.repo {
        Some(r) => r.clone(),
        None => graph::find_repo().ok_or(ReportError::NoRepository)?,
    };
    let runs_dir = options.out_dir.join("runs");
    fs::create_dir_all(&runs_dir).map_err(|source| ReportError::Io { path: runs_dir.clone(), source })?;
    let runner = GraphRunner { repo, runs_dir, bin_dir: options.bin_dir.clone(), done: 0, total: GRAPH_RUNS };
    let mut ctx = Context { out_dir: options.out_dir.clone(), runner, length: options.length, progress };
    let mut sections = Vec::new();
    for make in [seed000::section, seed001::section, seed002::section, seed003::section] {
        let section = make(&mut ctx)?;
        sections.push(section);
    }
    let errata = errata::section(&mut ctx, &sections)?;
    sections.push(errata);
    let wall_s = start.elapsed().as_secs_f64();
    let readme = options.out_dir.join("README.md");
    let text = readme_text(&sections, options.length, wall_s);
    fs::write(&readme, text).map_err(|source| ReportError::Io { path: readme.clone(), source })?;
    let _ = writeln!(ctx.progress, "report: {} ({wall_s:.0} s)", readme.display());
    Ok(Report { sections, readme, wall_s })
}

fn readme_text(sections: &[Section], length: Length, wall_s: f64) -> String {
    let mut out = String::from("# The four papers, reproduced by fracsim\n\n");
    out.push_str(&format!(
        "Made by `./launch-scripts/reproduce.sh`{} in {wall_s:.0} s. Every paper case ran through the node \
         graph (road, sim, controller, recorder processes in lockstep; recordings and logs in `runs/`). \
         \"exact\" is a frequency response, a closed form or an accurate solver, computed here; \"paper\" \
         is the number the paper prints (or reads off its figure, where DESIGN.md §4 says so).\n\n",
        if length == Length::Short {
            " --short (short runs, coarse grids: not the published numbers)"
        } else {
            ""
        }
    ));
    for s in sections {
        out.push_str(&format!("- [{}](#{})\n", s.title, anchor(&s.title)));
    }
    for s in sections {
        out.push_str(&format!("\n## {}\n\n{}", s.title, s.markdown));
    }
    out
}

/// The GitHub anchor of a heading.
fn anchor(title: &str) -> String {
    title
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}
