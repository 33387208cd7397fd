//! `fracsim-rtbench [--duration S] [--rate-hz N] [--scenario NAME]... [--json FILE]`: runs the real-time
//! benchmark ([`fracsim_rtbench::run`]), prints the markdown table and writes the JSON. Exit 0
//! when every case met its targets, 1 when one did not (the numbers are still written), 2 for
//! bad arguments.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use fracsim_transport::cli::positive_finite;
use fracsim_transport::clock::DEFAULT_SPIN_MARGIN_US;

/// Real-time benchmark: the whole graph against a bare absolute-deadline loop at the same rate.
#[derive(Debug, Parser)]
#[command(name = "fracsim-rtbench", version, about)]
struct Cli {
    /// Seconds per loop (control and graph each).
    #[arg(long, default_value_t = 60.0, value_parser = positive_finite, value_name = "SECONDS")]
    duration: f64,
    /// Tick rate of both loops, the bare one and the graph's (`sim.rate_hz`).
    #[arg(long, default_value_t = 1000.0, value_parser = positive_finite, value_name = "HZ")]
    rate_hz: f64,
    /// Scenario to run (repeatable; default quarter-car-active and half-car).
    #[arg(long = "scenario", value_name = "NAME")]
    scenarios: Vec<String>,
    /// Where the fracsim-* binaries are (default: next to this one).
    #[arg(long, value_name = "DIR")]
    bin_dir: Option<PathBuf>,
    /// Spin margin of both loops (µs): each sleeps until this long before its deadline, then
    /// spins (the sim's `sim.spin_margin_us`).
    #[arg(long, default_value_t = DEFAULT_SPIN_MARGIN_US, value_name = "MICROSECONDS")]
    spin_margin_us: u64,
    /// SCHED_FIFO priority of the bare loop (0: none): the control of a graph run with
    /// `--set sim.priority=N`.
    #[arg(long, default_value_t = 0, value_name = "PRIORITY")]
    control_priority: u8,
    /// Extra `--set section.key=value` for the graph runs (e.g. `sim.priority=80`; repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    sets: Vec<String>,
    /// Directory for the recordings.
    #[arg(long, default_value = "recordings/bench", value_name = "DIR")]
    out_dir: PathBuf,
    /// The JSON report.
    #[arg(long, default_value = "recordings/bench/realtime.json", value_name = "FILE")]
    json: PathBuf,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let bin_dir = cli.bin_dir.unwrap_or_else(|| {
        std::env::current_exe()
            .ok()
            .and_then(|e| e.parent().map(PathBuf::from))
            .unwrap_or_else(|| repo.join("target/release"))
    });
    let scenarios = if cli.scenarios.is_empty() {
        vec!["quarter-car-active".to_string(), "half-car".to_string()]
    } else {
        cli.scenarios
    };
    let opts = fracsim_rtbench::Options {
        scenarios,
        duration_s: cli.duration,
        rate_hz: cli.rate_hz,
        spin_margin_us: cli.spin_margin_us,
        control_priority: cli.control_priority,
        sets: cli.sets,
        repo,
        bin_dir,
        out_dir: cli.out_dir,
        label: cli.json.file_stem().map_or("realtime".to_string(), |s| s.to_string_lossy().into_owned()),
    };
    let report = match fracsim_rtbench::run(&opts) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("fracsim-rtbench: {e:#}");
            return ExitCode::FAILURE;
        }
    };
    print!("{}", report.markdown());
    let json = match serde_json::to_string_pretty(&report) {
        Ok(j) => j,
        Err(e) => {
            eprintln!("fracsim-rtbench: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = std::fs::write(&cli.json, json + "\n") {
        eprintln!("fracsim-rtbench: writing {}: {e}", cli.json.display());
        return ExitCode::FAILURE;
    }
    eprintln!("fracsim-rtbench: wrote {}", cli.json.display());
    if report.meets_targets() {
        ExitCode::SUCCESS
    } else {
        eprintln!("fracsim-rtbench: a target was missed (see the table)");
        ExitCode::FAILURE
    }
}
