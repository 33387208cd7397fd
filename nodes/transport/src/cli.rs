//! What every node binary's `main` does alike: tracing to stderr, the ready line for the
//! launcher, dying with the launcher, and failing with a message and an exit code (DESIGN §7:
//! main.rs only wires).

use std::fmt::Display;
use std::io::Write;
use std::process::ExitCode;

pub use crate::log::init_tracing;

/// Exit code of a node for bad input (scenario, configuration, recording): nothing was started.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a node for a failure at run time (a port, a lost input, a divergence).
pub const EXIT_RUNTIME: u8 = 1;

/// Parses a finite number > 0, for clap's `value_parser` (clap then reports a bad value and
/// exits 2).
pub fn positive_finite(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("must be a finite number > 0, got {v}")),
        Err(e) => Err(format!("not a number: {e}")),
    }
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

/// The end of a node's `--check`: `program: scenario ok` on stdout and exit 0, or the error on
/// stderr and [`EXIT_BAD_INPUT`] (whatever it would have cost at run time, found now it is bad
/// input: nothing was started).
pub fn check_outcome<E: Display>(program: &str, result: Result<(), E>) -> ExitCode {
    match result {
        Ok(()) => {
            print_ready(&format!("{program}: scenario ok"));
            ExitCode::SUCCESS
        }
        Err(e) => fail(program, EXIT_BAD_INPUT, &e),
    }
}

/// Environment variable the launcher (`launch-scripts/run.sh`) sets to its own pid for the nodes
/// it starts: see [`follow_supervisor`].
pub const SUPERVISOR_PID_ENV: &str = "FRACSIM_SUPERVISOR_PID";

/// Why a node cannot follow its supervisor.
#[derive(Debug, thiserror::Error)]
pub enum SupervisorError {
    /// The environment variable is not a pid.
    #[error("environment {SUPERVISOR_PID_ENV}={value:?}: not a process id (a positive integer)")]
    BadPid {
        /// The value found.
        value: String,
    },
    /// The kernel refused the parent-death signal.
    #[error("prctl(PR_SET_PDEATHSIG): {0}")]
    Prctl(nix::Error),
    /// The supervisor exited before this node could follow it.
    #[error("the launcher (pid {expected}) is already gone (parent is now pid {parent}): not starting")]
    Gone {
        /// The supervisor's pid.
        expected: u32,
        /// This process's parent now.
        parent: u32,
    },
}

impl SupervisorError {
    /// Exit code: 2 for a bad environment value (nothing started), 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::BadPid { .. } => EXIT_BAD_INPUT,
            _ => EXIT_RUNTIME,
        }
    }
}

/// When started by the launcher ([`SUPERVISOR_PID_ENV`] set), asks the kernel for SIGTERM when
/// the launcher's process ends (`PR_SET_PDEATHSIG`), so a node never outlives it — a closed
/// terminal or `kill -9` of run.sh stops every node, which then finalises as on Ctrl-C — and
/// checks the launcher is still this process's parent (it could have died before the request).
/// Without the variable (a node started by hand) it does nothing. Returns whether it follows.
pub fn follow_supervisor() -> Result<bool, SupervisorError> {
    let Ok(value) = std::env::var(SUPERVISOR_PID_ENV) else { return Ok(false) };
    let expected = match value.trim().parse::<u32>() {
        Ok(pid) if pid > 0 => pid,
        _ => return Err(SupervisorError::BadPid { value }),
    };
    nix::sys::prctl::set_pdeathsig(nix::sys::signal::Signal::SIGTERM).map_err(SupervisorError::Prctl)?;
    let parent = u32::try_from(nix::unistd::getppid().as_raw()).unwrap_or(0);
    if parent != expected {
        return Err(SupervisorError::Gone { expected, parent });
    }
    Ok(true)
}
