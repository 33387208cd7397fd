//! Clean shutdown on Ctrl-C (SIGINT), SIGTERM and SIGHUP (a closed terminal): a flag the node
//! loops poll.
//!
//! iceoryx2's own signal handling is off in our nodes (see `iox`), so every node installs this
//! once at start and checks [`Shutdown::requested`] in its loop, then finalises (the recorder
//! closes its MCAP file) and exits 0.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use fracsim_msgs::{
    SimStatus, STATUS_FLAG_DIVERGED, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED, STATUS_FLAG_STOPPED,
};

use crate::TransportError;

/// The signal [`Shutdown::request`] stands for (SIGTERM).
pub const REQUEST_SIGNAL: i32 = signal_hook::consts::SIGTERM;
/// The signal the supervisor stops the nodes with when the sim is gone without a final status
/// (SIGUSR1): a stop like SIGTERM's, and word that no final status is coming, so the recorder
/// finalises at once instead of waiting for it.
pub const SIM_GONE_SIGNAL: i32 = signal_hook::consts::SIGUSR1;

/// Set when SIGINT, SIGTERM or SIGHUP arrives; remembers which.
#[derive(Debug, Clone)]
pub struct Shutdown {
    signal: Arc<AtomicUsize>,
}

impl Shutdown {
    /// Installs the handlers for SIGINT, SIGTERM and SIGHUP (whose default action would kill the
    /// node before it finalises: a recorder in a closed terminal would leave a cut file).
    pub fn install() -> Result<Self, TransportError> {
        let signal = Arc::new(AtomicUsize::new(0));
        for sig in [
            signal_hook::consts::SIGINT,
            signal_hook::consts::SIGTERM,
            signal_hook::consts::SIGHUP,
            SIM_GONE_SIGNAL,
        ] {
            let value = usize::try_from(sig).unwrap_or(usize::MAX);
            signal_hook::flag::register_usize(sig, Arc::clone(&signal), value).map_err(|e| {
                TransportError::Open { topic: String::new(), what: "signal handler", detail: e.to_string() }
            })?;
        }
        Ok(Self { signal })
    }

    /// A flag that only [`Shutdown::request`] sets (tests, in-process graphs).
    pub fn manual() -> Self {
        Self { signal: Arc::new(AtomicUsize::new(0)) }
    }

    /// Whether shutdown was requested.
    pub fn requested(&self) -> bool {
        self.signal.load(Ordering::Relaxed) != 0
    }

    /// The signal that requested shutdown ([`REQUEST_SIGNAL`] for [`Shutdown::request`]).
    pub fn signal(&self) -> Option<i32> {
        match self.signal.load(Ordering::Relaxed) {
            0 => None,
            n => Some(i32::try_from(n).unwrap_or(i32::MAX)),
        }
    }

    /// Whether the stop came with word that the sim is gone ([`SIM_GONE_SIGNAL`]).
    pub fn sim_gone(&self) -> bool {
        self.signal() == Some(SIM_GONE_SIGNAL)
    }

    /// Requests shutdown (as SIGTERM would).
    pub fn request(&self) {
        let value = usize::try_from(REQUEST_SIGNAL).unwrap_or(usize::MAX);
        let _ = self.signal.compare_exchange(0, value, Ordering::Relaxed, Ordering::Relaxed);
    }
}

/// Why a node that follows the sim (road, controller) stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// A SimStatus with the FINISHED flag arrived.
    Finished,
    /// A SimStatus with the DIVERGED flag arrived.
    Diverged,
    /// A SimStatus with the FAILED flag arrived (the sim stopped on an error).
    SimFailed,
    /// A SimStatus with the STOPPED flag arrived (the sim was stopped by a signal before its
    /// last tick).
    SimStopped,
    /// SIGINT/SIGTERM (or [`Shutdown::request`]).
    Signal,
    /// The node's work was done and no final status came within `sim.input_timeout_ms`.
    Completed,
}

/// The stop reason a sim status carries, if any (DIVERGED wins over FAILED, FAILED over
/// STOPPED, STOPPED over FINISHED).
pub fn status_stop(status: &SimStatus) -> Option<StopReason> {
    if status.flags & STATUS_FLAG_DIVERGED != 0 {
        Some(StopReason::Diverged)
    } else if status.flags & STATUS_FLAG_FAILED != 0 {
        Some(StopReason::SimFailed)
    } else if status.flags & STATUS_FLAG_STOPPED != 0 {
        Some(StopReason::SimStopped)
    } else if status.flags & STATUS_FLAG_FINISHED != 0 {
        Some(StopReason::Finished)
    } else {
        None
    }
}
