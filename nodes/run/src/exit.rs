//! How a node process ended and what that means for the run: pure functions of the exit status
//! and the state of the run, so every case is a unit test (as dora classifies its node exits).
//!
//! A node stopped by the supervisor or by a signal to the launcher handles SIGTERM / SIGINT /
//! SIGHUP and exits by itself: 0, or for the sim 128 + the signal when the run was cut short.
//! Death by a signal it could not handle (SIGKILL, a crash) is never a clean stop.

use std::fmt;
use std::os::unix::process::ExitStatusExt;
use std::process::ExitStatus;

use fracsim_scenario::NodeKind;

/// Exit code of a node for bad input (the scenario, its environment): nothing was started.
pub const EXIT_BAD_INPUT: i32 = 2;
/// SIGKILL's number.
pub const SIGKILL: i32 = 9;

/// How a process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// It exited with this code.
    Code(i32),
    /// A signal it did not handle killed it.
    Signal(i32),
}

impl Ended {
    /// From the status `wait` returned.
    pub fn of(status: ExitStatus) -> Self {
        match (status.code(), status.signal()) {
            (Some(code), _) => Self::Code(code),
            (None, Some(signal)) => Self::Signal(signal),
            (None, None) => Self::Code(-1),
        }
    }

    /// The shell's number for it: the code, or 128 + the signal.
    pub fn shell_status(self) -> i32 {
        match self {
            Self::Code(c) => c,
            Self::Signal(s) => 128 + s,
        }
    }
}

impl fmt::Display for Ended {
    /// `status 0`, or `status 137, killed by signal 9 (SIGKILL)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Code(c) => write!(f, "status {c}"),
            Self::Signal(s) => {
                write!(f, "status {}, killed by signal {s}", self.shell_status())?;
                if *s == SIGKILL {
                    f.write_str(" (SIGKILL)")?;
                }
                Ok(())
            }
        }
    }
}

/// What the end of one node means for the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// A clean exit.
    Clean,
    /// The node refused its input (exit 2).
    BadInput,
    /// A failure: the run did not do what was asked.
    Failed,
}

/// `node`'s end `ended`, in a run that a signal to the launcher interrupted (`interrupted`) or
/// not. The sim reports a run cut short by that signal with 128 + its number: expected then.
pub fn verdict(node: NodeKind, ended: Ended, interrupted: bool) -> Verdict {
    match ended {
        Ended::Code(0) => Verdict::Clean,
        Ended::Code(EXIT_BAD_INPUT) => Verdict::BadInput,
        Ended::Code(c)
            if node == NodeKind::Sim && interrupted && (129..=143).contains(&c) && c != 128 + SIGKILL =>
        {
            Verdict::Clean
        }
        Ended::Code(_) | Ended::Signal(_) => Verdict::Failed,
    }
}

/// The launcher's exit code after a signal stopped the run cleanly: 128 + its number (130 for
/// SIGINT, 143 for SIGTERM, 129 for SIGHUP), as a shell reports it.
pub fn signal_exit_code(signal: i32) -> u8 {
    u8::try_from(128 + signal).unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    use NodeKind::*;

    #[test]
    fn zero_is_clean_two_is_bad_input_anything_else_a_failure() {
        for node in [Sim, Road, Controller, Recorder, Foxglove] {
            assert_eq!(verdict(node, Ended::Code(0), false), Verdict::Clean);
            assert_eq!(verdict(node, Ended::Code(2), true), Verdict::BadInput);
            assert_eq!(verdict(node, Ended::Code(1), false), Verdict::Failed);
            assert_eq!(verdict(node, Ended::Code(101), true), Verdict::Failed, "a panic");
        }
    }

    #[test]
    fn sigkill_is_never_a_clean_stop_even_after_a_signal_to_the_launcher() {
        for node in [Sim, Road, Controller, Recorder, Foxglove] {
            assert_eq!(verdict(node, Ended::Signal(9), true), Verdict::Failed);
            assert_eq!(verdict(node, Ended::Signal(9), false), Verdict::Failed);
            assert_eq!(
                verdict(node, Ended::Code(137), true),
                Verdict::Failed,
                "{node:?} as a shell reports SIGKILL"
            );
        }
        assert_eq!(verdict(Sim, Ended::Signal(11), true), Verdict::Failed, "a crash");
    }

    #[test]
    fn the_sim_reports_a_run_cut_short_by_the_launchers_signal_with_128_plus_it() {
        for code in [129, 130, 143] {
            assert_eq!(verdict(Sim, Ended::Code(code), true), Verdict::Clean);
            // Without a signal to the launcher, a stopped sim is a run that did not finish.
            assert_eq!(verdict(Sim, Ended::Code(code), false), Verdict::Failed);
            // Only the sim says it so; the other nodes exit 0 on a signal.
            assert_eq!(verdict(Road, Ended::Code(code), true), Verdict::Failed);
        }
    }

    #[test]
    fn exits_read_as_a_shell_prints_them() {
        assert_eq!(Ended::Code(0).to_string(), "status 0");
        assert_eq!(Ended::Signal(9).to_string(), "status 137, killed by signal 9 (SIGKILL)");
        assert_eq!(Ended::Signal(15).shell_status(), 143);
        assert_eq!((signal_exit_code(2), signal_exit_code(15), signal_exit_code(1)), (130, 143, 129));
    }
}
