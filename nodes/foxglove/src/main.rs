//! `fracsim-foxglove --scenario FILE [--set k=v]... [--duration S] [--out FILE]`: parses the
//! command line, sets up tracing to stderr and calls [`fracsim_foxglove::run`].
//!
//! Exit codes: 0 ok; 2 bad scenario, bad `[foxglove]` section or no free port; 1 runtime failure.
#![forbid(unsafe_code)]

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use fracsim_foxglove::{EXIT_CONFIG, EXIT_RUNTIME};
use fracsim_scenario::{NodeKind, ScenarioArgs};
use fracsim_transport::cli::{check_outcome, fail, follow_supervisor, init_tracing};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;

const PROGRAM: &str = "fracsim-foxglove";

/// The live view: serves every topic of the scenario's graph to Foxglove over WebSocket
/// (`[foxglove]`: host, port, port_retries, backlog; on by default in real time).
#[derive(Debug, Parser)]
#[command(name = "fracsim-foxglove", version, about)]
struct Cli {
    /// The scenario and its overrides.
    #[command(flatten)]
    scenario: ScenarioArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing();
    if let Err(e) = follow_supervisor() {
        return fail(PROGRAM, e.exit_code(), &e);
    }
    let scenario = match cli.scenario.load() {
        Ok(s) => s,
        Err(e) => return fail(PROGRAM, EXIT_CONFIG, &e),
    };
    if cli.scenario.check {
        return check_outcome(PROGRAM, fracsim_foxglove::check(&scenario));
    }
    let shutdown = match Shutdown::install() {
        Ok(s) => s,
        Err(e) => return fail(PROGRAM, EXIT_RUNTIME, &e),
    };
    let transports = match Transports::open_node(NodeKind::Foxglove.name(), &scenario.transport) {
        Ok(t) => t,
        Err(e) => {
            let e = fracsim_foxglove::NodeError::from(e);
            return fail(PROGRAM, e.exit_code(), &e);
        }
    };
    let ready = |view: &fracsim_foxglove::LiveView| {
        tracing::info!(topics = ?view.topics(), "serving");
        let mut out = std::io::stdout().lock();
        // A closed stdout only loses these lines; the launcher then times out and says so.
        let _ = writeln!(out, "{PROGRAM}: live view at {}", view.url())
            .and_then(|()| writeln!(out, "fracsim-foxglove ready"))
            .and_then(|()| out.flush());
    };
    match fracsim_foxglove::run(&scenario, &transports, &shutdown, ready) {
        Ok(summary) => {
            print!("{summary}");
            let _ = std::io::stdout().flush();
            ExitCode::SUCCESS
        }
        Err(e) => fail(PROGRAM, e.exit_code(), &e),
    }
}
