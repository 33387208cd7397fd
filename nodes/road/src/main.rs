//! `fracsim-road --scenario FILE [--set k=v]... [--duration S] [--out FILE]`: parses the command
//! line, sets up tracing to stderr and calls [`fracsim_road::run`].
//!
//! Exit codes: 0 ok; 2 bad scenario or road configuration; 1 runtime failure.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use fracsim_scenario::ScenarioArgs;
use fracsim_transport::cli::{
    check_outcome, fail, follow_supervisor, init_tracing, print_ready, EXIT_BAD_INPUT,
};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;

const PROGRAM: &str = "fracsim-road";

/// The road node: publishes the road inputs of the scenario's vehicle model.
#[derive(Debug, Parser)]
#[command(name = "fracsim-road", version, about)]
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
        return check_outcome(PROGRAM, fracsim_road::check(&scenario));
    }
    // The speed and the amplitude as ROS 2 parameters (with ros2 among the transports).
    let (parameters, changes) = fracsim_road::parameters::parameters(&scenario);
    let result = Shutdown::install()
        .and_then(|shutdown| {
            Ok((shutdown, Transports::open_node_with("road", &scenario.transport, Some(parameters))?))
        })
        .map_err(fracsim_road::NodeError::from)
        .and_then(|(shutdown, transports)| {
            fracsim_road::run_with(&scenario, &transports, &shutdown, &changes, || {
                print_ready("fracsim-road ready")
            })
        });
    match result {
        Ok(summary) => {
            print_ready(&summary.report(scenario.ticks()).line(PROGRAM));
            eprintln!(
                "{PROGRAM}: published {} samples (seq {:?}..={:?}, {} skipped as already past), stopped: {:?}",
                summary.published, summary.first_seq, summary.last_seq, summary.skipped, summary.stop
            );
            ExitCode::SUCCESS
        }
        Err(e) => fail(PROGRAM, e.exit_code(), &e),
    }
}
