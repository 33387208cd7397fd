//! `fracsim-sim`: parses the command line, sets up logging to stderr and calls
//! [`fracsim_sim::run`]. Exit codes: 0 finished, 2 bad scenario (or a real-time knob this
//! machine cannot honour), 1 runtime failure, 128 + N when signal N stopped the run before its
//! last tick (run incomplete). Stdout carries `fracsim-sim ready` once the ports are open and
//! `fracsim-sim final: ...` just before the final status goes out (the launcher reads both).
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use fracsim_scenario::ScenarioArgs;
use fracsim_transport::cli::{
    check_outcome, fail, follow_supervisor, init_tracing, print_ready, EXIT_BAD_INPUT,
};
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
    if let Err(e) = follow_supervisor() {
        return fail(PROGRAM, e.exit_code(), &e);
    }
    let scenario = match cli.scenario.load() {
        Ok(s) => s,
        Err(e) => return fail(PROGRAM, EXIT_BAD_INPUT, &e),
    };
    if cli.scenario.check {
        return check_outcome(PROGRAM, fracsim_sim::check(&scenario));
    }
    let result = Shutdown::install().map_err(fracsim_sim::NodeError::from).and_then(|shutdown| {
        let transports = Transports::<Ros2Node>::open_node(fracsim_sim::NODE_NAME, &scenario.transport)?;
        fracsim_sim::run(
            &scenario,
            &transports,
            &shutdown,
            || print_ready(fracsim_sim::READY_LINE),
            |fin, report| {
                print_ready(&report.line(PROGRAM));
                print_ready(&format!("{PROGRAM} final: {fin}"));
            },
        )
    });
    match result {
        Ok(summary) => {
            fracsim_sim::log_summary(&summary);
            match summary.final_status.exit_code() {
                0 => ExitCode::SUCCESS,
                code => fail(PROGRAM, code, &summary.final_status),
            }
        }
        Err(e) => fail(PROGRAM, e.exit_code(), &e),
    }
}
