//! `fracsim-recorder`: parses the command line, sets up logging and calls [`fracsim_recorder::run`].
#![forbid(unsafe_code)]

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use fracsim_recorder::{EXIT_CONFIG, EXIT_RUNTIME};
use fracsim_scenario::{NodeKind, ScenarioArgs};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use tracing_subscriber::EnvFilter;

/// Records every topic of a scenario's graph to MCAP (ROS 2 profile).
#[derive(Debug, Parser)]
#[command(name = "fracsim-recorder", version, about)]
struct Cli {
    #[command(flatten)]
    args: ScenarioArgs,
}

fn fail(code: u8, e: &dyn std::fmt::Display) -> ExitCode {
    eprintln!("fracsim-recorder: {e}");
    ExitCode::from(code)
}

fn main() -> ExitCode {
    // clap exits with status 2 on usage errors and 0 for --help.
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info")))
        .init();
    let scenario = match cli.args.load() {
        Ok(s) => s,
        Err(e) => return fail(EXIT_CONFIG, &e),
    };
    let shutdown = match Shutdown::install() {
        Ok(s) => s,
        Err(e) => return fail(EXIT_RUNTIME, &e),
    };
    let transports = match Transports::open_node(NodeKind::Recorder.name(), &scenario.transport) {
        Ok(t) => t,
        Err(e) => return fail(EXIT_RUNTIME, &e),
    };
    let ready = |recorder: &fracsim_recorder::Recorder| {
        tracing::info!(path = %recorder.path().display(), topics = ?recorder.topics(), "recording");
        let mut out = std::io::stdout().lock();
        // A closed stdout only loses the ready line; the launcher then times out and says so.
        let _ = writeln!(out, "fracsim-recorder ready").and_then(|()| out.flush());
    };
    match fracsim_recorder::run(&scenario, &transports, &shutdown, ready) {
        Ok(summary) => {
            print!("{summary}");
            let _ = std::io::stdout().flush();
            ExitCode::SUCCESS
        }
        Err(e) => fail(e.exit_code(), &e),
    }
}
