//! `fracsim-recorder`: parses the command line, sets up logging and calls [`fracsim_recorder::run`]
//! (`--scenario FILE ...`, the default) or [`fracsim_recorder::recover::recover`] (`recover IN OUT`).
#![forbid(unsafe_code)]

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};
use fracsim_recorder::{EXIT_CONFIG, EXIT_RUNTIME};
use fracsim_scenario::{NodeKind, ScenarioArgs};
use fracsim_transport::cli::{check_outcome, init_tracing};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;

const PROGRAM: &str = "fracsim-recorder";

/// Records every topic of a scenario's graph to MCAP (ROS 2 profile): `fracsim-recorder
/// --scenario FILE ...`; or rewrites a truncated recording: `fracsim-recorder recover IN OUT`.
#[derive(Debug, Parser)]
#[command(name = "fracsim-recorder", version, about, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Tool>,
    #[command(flatten)]
    args: Option<ScenarioArgs>,
}

#[derive(Debug, Subcommand)]
enum Tool {
    /// Rewrite a recording cut short (e.g. by SIGKILL) into a finalised MCAP file: keeps every
    /// schema, channel, metadata record and every message of every complete chunk. Given a
    /// rotated recording's bag directory, recovers each of its files into the directory OUT and
    /// writes OUT's metadata.yaml.
    Recover {
        /// The truncated recording (a file, or a bag directory of a rotated one).
        input: PathBuf,
        /// The file (or, for a bag directory, the directory) to write.
        output: PathBuf,
        /// Replace OUT if it exists.
        #[arg(long)]
        force: bool,
    },
}

fn recover(input: &std::path::Path, output: &std::path::Path, force: bool) -> ExitCode {
    let report = if input.is_dir() {
        fracsim_recorder::recover_bag::recover_bag(input, output, force).map(|r| r.to_string())
    } else {
        fracsim_recorder::recover::recover(input, output, force).map(|r| r.to_string())
    };
    match report {
        Ok(report) => {
            print!("{report}");
            let _ = std::io::stdout().flush();
            ExitCode::SUCCESS
        }
        Err(e) => fail(e.exit_code(), &e),
    }
}

fn fail(code: u8, e: &dyn std::fmt::Display) -> ExitCode {
    fracsim_transport::cli::fail(PROGRAM, code, e)
}

fn main() -> ExitCode {
    // clap exits with status 2 on usage errors and 0 for --help.
    let cli = Cli::parse();
    let args = match (cli.command, cli.args) {
        (Some(Tool::Recover { input, output, force }), _) => return recover(&input, &output, force),
        (None, Some(args)) => args,
        (None, None) => {
            let mut cmd = Cli::command();
            let e = cmd.error(
                clap::error::ErrorKind::MissingRequiredArgument,
                "give --scenario FILE or a subcommand",
            );
            e.exit()
        }
    };
    init_tracing();
    if let Err(e) = fracsim_transport::cli::follow_supervisor() {
        return fail(e.exit_code(), &e);
    }
    let scenario = match args.load() {
        Ok(s) => s,
        Err(e) => return fail(EXIT_CONFIG, &e),
    };
    if args.check {
        return check_outcome(PROGRAM, fracsim_recorder::check(&scenario));
    }
    let shutdown = match Shutdown::install() {
        Ok(s) => s,
        Err(e) => return fail(EXIT_RUNTIME, &e),
    };
    let transports = match Transports::open_node(NodeKind::Recorder.name(), &scenario.transport) {
        Ok(t) => t,
        Err(e) => {
            let e = fracsim_recorder::NodeError::from(e);
            return fail(e.exit_code(), &e);
        }
    };
    let ready = |recorder: &fracsim_recorder::Recorder| {
        tracing::info!(path = %recorder.path().display(), topics = ?recorder.topics(), "recording");
        let mut out = std::io::stdout().lock();
        // A closed stdout only loses the ready line; the launcher then times out and says so.
        let _ = writeln!(out, "fracsim-recorder ready").and_then(|()| out.flush());
    };
    match fracsim_recorder::run(&scenario, &transports, &shutdown, ready) {
        Ok(summary) => {
            print!("{summary}");
            let _ = std::io::stdout().flush();
            ExitCode::SUCCESS
        }
        Err(e) => fail(e.exit_code(), &e),
    }
}
