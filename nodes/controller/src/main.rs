//! `fracsim-controller --scenario FILE [--set k=v]... [--duration S] [--out FILE]`: parses the command
//! line, sets up tracing to stderr and calls [`fracsim_controller::run`].
//!
//! Exit codes: 0 ok; 2 bad scenario or controller design; 1 runtime failure.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use fracsim_scenario::ScenarioArgs;
use fracsim_transport::cli::{
    check_outcome, fail, follow_supervisor, init_tracing, print_ready, EXIT_BAD_INPUT,
};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;

const PROGRAM: &str = "fracsim-controller";

/// The controller node: designs its gains and closes the loop around the sim.
#[derive(Debug, Parser)]
#[command(name = "fracsim-controller", version, about)]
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
        Err(e) => return fail(PROGRAM, EXIT_BAD_INPUT, &e),
    };
    if cli.scenario.check {
        return check_outcome(PROGRAM, fracsim_controller::check(&scenario));
    }
    // Design once before opening any port, so a bad design exits 2 without touching a transport.
    if let Err(e) = fracsim_controller::design(&scenario) {
        return fail(PROGRAM, e.exit_code(), &e);
    }
    // The gain design as ROS 2 parameters (with ros2 among the transports).
    let (parameters, changes) = fracsim_controller::parameters::parameters(&scenario);
    let result = Shutdown::install()
        .and_then(|shutdown| {
            Ok((shutdown, Transports::open_node_with("controller", &scenario.transport, Some(parameters))?))
        })
        .map_err(fracsim_controller::NodeError::from)
        .and_then(|(shutdown, transports)| {
            fracsim_controller::run_with(&scenario, &transports, &shutdown, &changes, || {
                print_ready("fracsim-controller ready")
            })
        });
    match result {
        Ok(summary) => {
            eprintln!(
                "{PROGRAM}: {} commands (last seq {:?}), K = {:?}, N_bar = {:?}, stopped: {:?}",
                summary.commands, summary.last_seq, summary.k, summary.n_bar, summary.stop
            );
            ExitCode::SUCCESS
        }
        Err(e) => fail(PROGRAM, e.exit_code(), &e),
    }
}
