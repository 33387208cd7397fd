//! `fracsim-run`: one scenario's whole graph in this process (see the library docs).

#![forbid(unsafe_code)]

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use fracsim_scenario::{Scenario, ScenarioArgs, ScenarioError};
use fracsim_transport::cli::{
    check_outcome, fail, follow_supervisor, init_tracing, print_ready, EXIT_BAD_INPUT,
};
use fracsim_transport::shutdown::Shutdown;

const PROGRAM: &str = "fracsim-run";

/// Runs one scenario's graph — sim, road, controller, recorder — as threads of this process,
/// over crossbeam channels: the recording a multi-process run over iceoryx2 makes, without the
/// process hops (no ROS 2, no /clock, no live view). `launch-scripts/run.sh SCENARIO
/// --in-process` runs it and prints the recording's summary.
#[derive(Debug, Parser)]
#[command(name = "fracsim-run", version, about, long_about = None)]
struct Cli {
    #[command(flatten)]
    scenario: ScenarioArgs,
}

fn load(args: &ScenarioArgs) -> Result<Scenario, ScenarioError> {
    let scenario = Scenario::load(&args.scenario, &args.all_overrides())?;
    fracsim_run::in_process_scenario(&scenario)
        .map_err(|e| ScenarioError::InFile { path: args.scenario.clone(), source: Box::new(e) })
}

/// Every node's `--check` of the in-process scenario.
fn check(scenario: &Scenario) -> Result<(), String> {
    fracsim_sim::check(scenario).map_err(|e| format!("sim: {e}"))?;
    let nodes = scenario.nodes();
    if nodes.contains(&fracsim_scenario::NodeKind::Road) {
        fracsim_road::check(scenario).map_err(|e| format!("road: {e}"))?;
    }
    if nodes.contains(&fracsim_scenario::NodeKind::Controller) {
        fracsim_controller::check(scenario).map_err(|e| format!("controller: {e}"))?;
    }
    fracsim_recorder::check(scenario).map_err(|e| format!("recorder: {e}"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing();
    if let Err(e) = follow_supervisor() {
        return fail(PROGRAM, e.exit_code(), &e);
    }
    let scenario = match load(&cli.scenario) {
        Ok(s) => s,
        Err(e) => return fail(PROGRAM, EXIT_BAD_INPUT, &e),
    };
    if let Err(e) = check(&scenario) {
        return fail(PROGRAM, EXIT_BAD_INPUT, &e);
    }
    if cli.scenario.check {
        return check_outcome(PROGRAM, Ok::<(), String>(()));
    }
    let shutdown = match Shutdown::install() {
        Ok(s) => s,
        Err(e) => return fail(PROGRAM, 1, &e),
    };
    let result =
        fracsim_run::run(&scenario, &shutdown, |fin| print_ready(&format!("fracsim-sim final: {fin}")));
    match result {
        Ok(summary) => {
            fracsim_sim::log_summary(&summary.sim);
            if let Some(c) = &summary.controller {
                eprintln!(
                    "{PROGRAM}: controller: {} commands (last seq {:?}), K = {:?}, N_bar = {:?}, stopped: {:?}",
                    c.commands, c.last_seq, c.k, c.n_bar, c.stop
                );
            }
            if let Some(r) = &summary.road {
                eprintln!("{PROGRAM}: road: {} samples (last seq {:?})", r.published, r.last_seq);
            }
            print!("{}", summary.recording);
            let _ = std::io::stdout().flush();
            match summary.sim.final_status.exit_code() {
                0 => ExitCode::SUCCESS,
                code => fail(PROGRAM, code, &summary.sim.final_status),
            }
        }
        Err(e) => fail(PROGRAM, e.exit_code(), &e),
    }
}
