//! `fracsim-sim`: parses the command line, sets up logging to stderr and calls
//! [`fracsim_sim::run`]. Exit codes: 0 ok, 2 bad scenario, 1 runtime failure.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use fracsim_scenario::ScenarioArgs;
use fracsim_transport::cli::{fail, init_tracing, print_ready, EXIT_BAD_INPUT};
use fracsim_transport::ports::Transports;
use fracsim_transport::ros2::Ros2Node;
use fracsim_transport::shutdown::Shutdown;

const PROGRAM: &str = "fracsim-sim";

/// The sim node: integrates the scenario's model and publishes its state, /clock and status.
#[derive(Debug, Parser)]
#[command(name = "fracsim-sim", version, about)]
struct Cli {
    #[command(flatten)]
    scenario: ScenarioArgs,
}

fn main() -> ExitCode {
    init_tracing();
    let cli = Cli::parse();
    let scenario = match cli.scenario.load() {
        Ok(s) => s,
        Err(e) => return fail(PROGRAM, EXIT_BAD_INPUT, &e),
    };
    let result = Shutdown::install().map_err(fracsim_sim::NodeError::from).and_then(|shutdown| {
        let transports = Transports::<Ros2Node>::open_node(fracsim_sim::NODE_NAME, &scenario.transport)?;
        fracsim_sim::run(&scenario, &transports, &shutdown, || print_ready(fracsim_sim::READY_LINE))
    });
    match result {
        Ok(summary) => {
            tracing::info!(
                ticks = summary.ticks,
                finished = summary.finished,
                rtf = summary.rtf,
                overruns = summary.lateness.overruns,
                lateness_p99_us = summary.lateness.p99_us,
                step_cost_mean_us = summary.step_cost_mean_us,
                stale_inputs = summary.stale_inputs,
                dropped = summary.dropped,
                "fracsim-sim done"
            );
            ExitCode::SUCCESS
        }
        Err(e) => fail(PROGRAM, e.exit_code(), &e),
    }
}
