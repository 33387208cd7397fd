//! `fracsim-soak [--duration S] [--restart-every S] [--rotate S] [--seed N] [--json FILE]`:
//! the real-time soak ([`fracsim_rtbench::soak`]). Prints each restart as it happens, then the
//! report (markdown) and writes the JSON. Exit 0 when the soak held, 1 when it did not (the
//! numbers are still written), 2 for bad arguments.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

/// The soak: a real-time closed loop whose road and controller are killed and started again
/// about once a minute, with live-view clients coming and going and the recording rotating.
#[derive(Debug, Parser)]
#[command(name = "fracsim-soak", version, about)]
struct Cli {
    /// Seconds of simulated (and wall) time.
    #[arg(long, default_value_t = 3600, value_name = "SECONDS")]
    duration: u64,
    /// Mean seconds between restarts (each drawn from 0.5–1.5 times it).
    #[arg(long, default_value_t = 60, value_name = "SECONDS")]
    restart_every: u64,
    /// Seconds between live-view clients.
    #[arg(long, default_value_t = 45, value_name = "SECONDS")]
    client_every: u64,
    /// The recording rotates every this many seconds.
    #[arg(long, default_value_t = 600, value_name = "SECONDS")]
    rotate: u64,
    /// Seed of the restart draws.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where the fracsim-* binaries are (default: next to this one).
    #[arg(long, value_name = "DIR")]
    bin_dir: Option<PathBuf>,
    /// Directory for the recording and the logs.
    #[arg(long, default_value = "recordings/soak", value_name = "DIR")]
    out_dir: PathBuf,
    /// The JSON report.
    #[arg(long, default_value = "recordings/soak/soak.json", value_name = "FILE")]
    json: PathBuf,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let repo = std::env::var_os("FRACSIM_REPO")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.."), PathBuf::from);
    let bin_dir = cli.bin_dir.unwrap_or_else(|| {
        std::env::current_exe().ok().and_then(|e| e.parent().map(PathBuf::from)).unwrap_or_default()
    });
    let stamp = chrono::Utc::now().format("%Y%m%d-%H%M%S");
    let opts = fracsim_rtbench::soak::SoakOptions {
        duration_s: cli.duration,
        restart_every_s: cli.restart_every.max(1),
        client_every_s: cli.client_every.max(1),
        rotate_s: cli.rotate.max(1),
        seed: cli.seed,
        repo,
        bin_dir,
        out: cli.out_dir.join(format!("soak-{stamp}.mcap")),
        log_dir: cli.out_dir.join(format!("logs-{stamp}")),
    };
    let report = match fracsim_rtbench::soak::run(&opts, &mut |line| eprintln!("{line}")) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("fracsim-soak: {e:#}");
            return ExitCode::FAILURE;
        }
    };
    print!("{}", report.markdown());
    match serde_json::to_string_pretty(&report) {
        Ok(json) => {
            if let Err(e) = std::fs::write(&cli.json, json + "\n") {
                eprintln!("fracsim-soak: writing {}: {e}", cli.json.display());
                return ExitCode::FAILURE;
            }
            eprintln!("fracsim-soak: wrote {}", cli.json.display());
        }
        Err(e) => {
            eprintln!("fracsim-soak: {e}");
            return ExitCode::FAILURE;
        }
    }
    if report.holds() {
        ExitCode::SUCCESS
    } else {
        eprintln!("fracsim-soak: the soak did not hold (see the report)");
        ExitCode::FAILURE
    }
}
