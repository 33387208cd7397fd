//! `fracsim-sim`: parses the command line, sets up logging to stderr and calls
//! [`fracsim_sim::run`]. Exit codes: 0 ok, 2 bad scenario, 1 runtime failure.
#![forbid(unsafe_code)]

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use fracsim_scenario::ScenarioArgs;
use fracsim_transport::ports::Transports;
use fracsim_transport::ros2::Ros2Node;
use fracsim_transport::shutdown::Shutdown;

/// The sim node: integrates the scenario's model and publishes its state, /clock and status.
#[derive(Debug, Parser)]
#[command(name = "fracsim-sim", version, about)]
struct Cli {
    #[command(flatten)]
    scenario: ScenarioArgs,
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    let cli = Cli::parse();
    let scenario = match cli.scenario.load() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("fracsim-sim: {e}");
            return ExitCode::from(2);
        }
    };
    let result = Shutdown::install().map_err(fracsim_sim::NodeError::from).and_then(|shutdown| {
        let transports = Transports::<Ros2Node>::open_node(fracsim_sim::NODE_NAME, &scenario.transport)?;
        fracsim_sim::run(&scenario, &transports, &shutdown, || {
            let mut out = std::io::stdout().lock();
            // Nothing useful to do if stdout is gone; the launcher then times out on us.
            let _ = writeln!(out, "{}", fracsim_sim::READY_LINE);
            let _ = out.flush();
        })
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
        Err(e) => {
            eprintln!("fracsim-sim: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
