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
            |fin| print_ready(&format!("{PROGRAM} final: {fin}")),
        )
    });
    match result {
        Ok(summary) => {
            let i = &summary.inputs;
            tracing::info!(
                ticks = summary.ticks,
                finished = summary.finished,
                rtf = summary.rtf,
                overruns = summary.lateness.overruns,
                lateness_p99_us = summary.lateness.p99_us,
                step_cost_mean_us = summary.step_cost_mean_us,
                held_ticks = summary.stale_inputs,
                road = %format_args!("age p50/p99/max {}/{}/{}, held {}, lost {}", i.road.age_p50, i.road.age_p99, i.road.age_max, i.road.held, i.road.lost),
                command = %format_args!("age p50/p99/max {}/{}/{}, held {}, lost {}", i.command.age_p50, i.command.age_p99, i.command.age_max, i.command.held, i.command.lost),
                dropped = summary.dropped,
                "fracsim-sim done"
            );
            if !summary.dropped_by_topic.is_empty() {
                let list: Vec<String> =
                    summary.dropped_by_topic.iter().map(|(t, n)| format!("{t} {n}")).collect();
                tracing::warn!(dropped = %list.join(", "), "samples dropped by the sim's publishers, per topic");
            }
            let f = summary.faults;
            if f.any() {
                tracing::info!(road = ?f.road, command = ?f.command, state = ?f.state, "faults injected");
            }
            match summary.final_status.exit_code() {
                0 => ExitCode::SUCCESS,
                code => fail(PROGRAM, code, &summary.final_status),
            }
        }
        Err(e) => fail(PROGRAM, e.exit_code(), &e),
    }
}
