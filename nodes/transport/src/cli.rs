//! What every node binary's `main` does alike: tracing to stderr, the ready line for the
//! launcher, and failing with a message and an exit code (DESIGN §7: main.rs only wires).

use std::fmt::Display;
use std::io::Write;
use std::process::ExitCode;

use tracing_subscriber::EnvFilter;

/// Exit code of a node for bad input (scenario, configuration, recording): nothing was started.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a node for a failure at run time (a port, a lost input, a divergence).
pub const EXIT_RUNTIME: u8 = 1;
/// The tracing filter when `RUST_LOG` is unset or invalid.
pub const DEFAULT_LOG_FILTER: &str = "info";

/// Parses a finite number > 0, for clap's `value_parser` (clap then reports a bad value and
/// exits 2).
pub fn positive_finite(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("must be a finite number > 0, got {v}")),
        Err(e) => Err(format!("not a number: {e}")),
    }
}

/// Logs to stderr, filtered by `RUST_LOG` (default [`DEFAULT_LOG_FILTER`]); stdout stays for
/// the ready line and summaries. Call once, first thing in `main`.
pub fn init_tracing() {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(DEFAULT_LOG_FILTER)),
        )
        .init();
}

/// Prints `line` (e.g. `fracsim-road ready`) on stdout and flushes, for the launcher that waits
/// for it. A closed stdout only loses the line (the launcher then times out and says so).
pub fn print_ready(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}").and_then(|()| out.flush());
}

/// Prints `program: error` on stderr and returns exit code `code`.
pub fn fail(program: &str, code: u8, error: &dyn Display) -> ExitCode {
    eprintln!("{program}: {error}");
    ExitCode::from(code)
}
