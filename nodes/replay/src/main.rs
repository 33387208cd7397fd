//! `fracsim-replay`: parses the command line, sets up logging to stderr and calls
//! [`fracsim_replay::run`]. Exit codes: 0 ok, 2 bad input, 1 runtime failure.
#![forbid(unsafe_code)]

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use fracsim_replay::{parse_topics, Rate, ReplayError, ReplayOptions, EXIT_INPUT, EXIT_RUNTIME};
use fracsim_transport::cli as node_cli;
use fracsim_transport::ports::Transports;
use fracsim_transport::ros2::Ros2Node;
use fracsim_transport::shutdown::Shutdown;

/// Plays an MCAP recording back onto the same iceoryx2 and ROS 2 topics at the recorded rate,
/// publishing /clock from the recorded stamps (unless the recording has its own /clock).
///
/// Messages go out in file order at `logTime` differences divided by --rate, on absolute
/// deadlines from the first message. Only channels with schema `fracsim_msgs/msg/*` or
/// `rosgraph_msgs/msg/Clock` and encoding `cdr` can be played. Prints `fracsim-replay ready`
/// once its ports are open and a summary at the end; SIGINT/SIGTERM stop it cleanly.
#[derive(Debug, Parser)]
#[command(name = "fracsim-replay", version, about, long_about)]
struct Cli {
    /// The recording to play (MCAP, ROS 2 profile, e.g. from fracsim-recorder).
    #[arg(value_name = "IN.mcap")]
    input: PathBuf,
    /// Speed factor: recorded seconds per wall second (2 = twice as fast); 0 or `max` = as fast
    /// as possible.
    #[arg(long, value_name = "F", default_value = "1.0", value_parser = parse_rate, allow_negative_numbers = true)]
    rate: Rate,
    /// As fast as possible (same as --rate 0).
    #[arg(long, conflicts_with = "rate")]
    max: bool,
    /// Start over after the last message, until SIGINT/SIGTERM.
    #[arg(long = "loop", conflicts_with = "follow_sim")]
    looping: bool,
    /// Feed a running sim on its time base instead of the recorded pace: each recorded input
    /// sample (road, command, reference; only these are played) goes out once the sim's states
    /// have reached its tick minus --lookahead, samples of ticks already past are skipped, and
    /// the replay ends with the sim's final status. /clock is left to the sim.
    #[arg(long, conflicts_with_all = ["rate", "max"])]
    follow_sim: bool,
    /// With --follow-sim: ticks ahead of the sim's states (1..=63).
    #[arg(long, value_name = "TICKS", default_value_t = fracsim_replay::follow::DEFAULT_LOOKAHEAD_TICKS,
          requires = "follow_sim",
          value_parser = clap::value_parser!(u64).range(1..=fracsim_replay::follow::MAX_LOOKAHEAD_TICKS))]
    lookahead: u64,
    /// Play only these topics, comma-separated (e.g. /fracsim/road,/fracsim/command).
    #[arg(long, value_name = "/a,/b")]
    topics: Option<String>,
    /// Scenario file whose [transport] section to use (the rest of it is only validated).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Override a scenario key, e.g. `--set transport.transports=["iceoryx2"]` (repeatable). The
    /// whole scenario is validated with them, so a run's join line passes as it is; only its
    /// [transport] section is used.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    overrides: Vec<String>,
}

fn parse_rate(text: &str) -> Result<Rate, String> {
    // clap names the option and the text; the reason is ours.
    Rate::parse(text).map_err(|e| e.reason.to_string())
}

/// Prints `fracsim-replay: error` on stderr and returns exit code `code`.
fn fail(code: u8, e: &dyn std::fmt::Display) -> ExitCode {
    node_cli::fail("fracsim-replay", code, e)
}

fn options(cli: &Cli) -> Result<ReplayOptions, ReplayError> {
    let topics = cli.topics.as_deref().map(parse_topics).transpose()?.unwrap_or_default();
    let rate = if cli.max { Rate::Max } else { cli.rate };
    Ok(ReplayOptions { rate, looping: cli.looping, topics, follow: cli.follow_sim.then_some(cli.lookahead) })
}

fn main() -> ExitCode {
    // clap exits with status 2 on usage errors (a bad --rate among them) and 0 for --help.
    let cli = Cli::parse();
    node_cli::init_tracing();
    if let Err(e) = node_cli::follow_supervisor() {
        return fail(e.exit_code(), &e);
    }
    let options = match options(&cli) {
        Ok(o) => o,
        Err(e) => return fail(e.exit_code(), &e),
    };
    let transport = match fracsim_replay::transport_config(cli.scenario.as_deref(), &cli.overrides) {
        Ok(t) => t,
        Err(e) => return fail(e.exit_code(), &e),
    };
    let shutdown = match Shutdown::install() {
        Ok(s) => s,
        Err(e) => return fail(EXIT_RUNTIME, &e),
    };
    // Read and check the recording before any port exists: bad input exits 2 with nothing opened.
    let recording = match fracsim_replay::Recording::open(&cli.input) {
        Ok(r) => r,
        Err(e) => return fail(EXIT_INPUT, &e),
    };
    if let Err(e) = fracsim_replay::check_reaches_other_processes(&transport) {
        return fail(e.exit_code(), &e);
    }
    let transports = match Transports::<Ros2Node>::open_node(fracsim_replay::NODE_NAME, &transport) {
        Ok(t) => t,
        Err(e) => {
            let e = ReplayError::from(e);
            return fail(e.exit_code(), &e);
        }
    };
    let replay = match fracsim_replay::Replay::from_recording(recording, options, &transports) {
        Ok(r) => r,
        Err(e) => return fail(e.exit_code(), &e),
    };
    tracing::info!(
        path = %cli.input.display(),
        topics = ?replay.topics(),
        messages = replay.recording().messages,
        span_s = replay.recording().span_s(),
        "replaying"
    );
    node_cli::print_ready(fracsim_replay::READY_LINE);
    match replay.run(&shutdown) {
        Ok(summary) => {
            print!("{summary}");
            let _ = std::io::stdout().flush();
            ExitCode::SUCCESS
        }
        Err(e) => fail(e.exit_code(), &e),
    }
}
