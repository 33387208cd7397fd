//! `fracsim-controller --scenario FILE [--set k=v]... [--duration S] [--out FILE]`: parses the command
//! line, sets up tracing to stderr and calls [`fracsim_controller::run`].
//!
//! Exit codes: 0 ok; 2 bad scenario or controller design; 1 runtime failure.
#![forbid(unsafe_code)]

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use fracsim_scenario::ScenarioArgs;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;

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
            eprintln!("fracsim-controller: {e}");
            return ExitCode::from(2);
        }
    };
    // Design once before opening any port, so a bad design exits 2 without touching a transport.
    if let Err(e) = fracsim_controller::design(&scenario) {
        eprintln!("fracsim-controller: {e}");
        return ExitCode::from(e.exit_code());
    }
    let result = Shutdown::install()
        .and_then(|shutdown| Ok((shutdown, Transports::open_node("controller", &scenario.transport)?)))
        .map_err(fracsim_controller::NodeError::from)
        .and_then(|(shutdown, transports)| {
            fracsim_controller::run(&scenario, &transports, &shutdown, || {
                let mut out = std::io::stdout().lock();
                // A closed stdout only loses the readiness line; the node still runs.
                let _ = writeln!(out, "fracsim-controller ready");
                let _ = out.flush();
            })
        });
    match result {
        Ok(summary) => {
            eprintln!(
                "fracsim-controller: {} commands (last seq {:?}), K = {:?}, N_bar = {:?}, stopped: {:?}",
                summary.commands, summary.last_seq, summary.k, summary.n_bar, summary.stop
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fracsim-controller: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
