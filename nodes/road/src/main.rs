//! `fracsim-road --scenario FILE [--set k=v]... [--duration S] [--out FILE]`: parses the command
//! line, sets up tracing to stderr and calls [`fracsim_road::run`].
//!
//! Exit codes: 0 ok; 2 bad scenario or road configuration; 1 runtime failure.
#![forbid(unsafe_code)]

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use fracsim_scenario::ScenarioArgs;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;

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
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    let scenario = match cli.scenario.load() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("fracsim-road: {e}");
            return ExitCode::from(2);
        }
    };
    let result = Shutdown::install()
        .and_then(|shutdown| Ok((shutdown, Transports::open_node("road", &scenario.transport)?)))
        .map_err(fracsim_road::NodeError::from)
        .and_then(|(shutdown, transports)| {
            fracsim_road::run(&scenario, &transports, &shutdown, || {
                let mut out = std::io::stdout().lock();
                // A closed stdout only loses the readiness line; the node still runs.
                let _ = writeln!(out, "fracsim-road ready");
                let _ = out.flush();
            })
        });
    match result {
        Ok(summary) => {
            eprintln!(
                "fracsim-road: published {} samples (last seq {:?}), stopped: {:?}",
                summary.published, summary.last_seq, summary.stop
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fracsim-road: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
