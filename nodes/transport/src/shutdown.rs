//! Clean shutdown on Ctrl-C (SIGINT) and SIGTERM: a flag the node loops poll.
//!
//! iceoryx2's own signal handling is off in our nodes (see `iox`), so every node installs this
//! once at start and checks [`Shutdown::requested`] in its loop, then finalises (the recorder
//! closes its MCAP file) and exits 0.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use fracsim_msgs::{SimStatus, STATUS_FLAG_DIVERGED, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED};

use crate::TransportError;

/// Set when SIGINT or SIGTERM arrives.
#[derive(Debug, Clone)]
pub struct Shutdown {
    flag: Arc<AtomicBool>,
}

impl Shutdown {
    /// Installs the handlers for SIGINT and SIGTERM.
    pub fn install() -> Result<Self, TransportError> {
        let flag = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(signal, Arc::clone(&flag)).map_err(|e| TransportError::Open {
                topic: String::new(),
                what: "signal handler",
                detail: e.to_string(),
            })?;
        }
        Ok(Self { flag })
    }

    /// A flag that only [`Shutdown::request`] sets (tests, in-process graphs).
    pub fn manual() -> Self {
        Self { flag: Arc::new(AtomicBool::new(false)) }
    }

    /// Whether shutdown was requested.
    pub fn requested(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// Requests shutdown (as a signal would).
    pub fn request(&self) {
        self.flag.store(true, Ordering::Relaxed);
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
    /// SIGINT/SIGTERM (or [`Shutdown::request`]).
    Signal,
    /// The node's work was done and no final status came within `sim.input_timeout_ms`.
    Completed,
}

/// The stop reason a sim status carries, if any (DIVERGED wins over FAILED, FAILED over
/// FINISHED).
pub fn status_stop(status: &SimStatus) -> Option<StopReason> {
    if status.flags & STATUS_FLAG_DIVERGED != 0 {
        Some(StopReason::Diverged)
    } else if status.flags & STATUS_FLAG_FAILED != 0 {
        Some(StopReason::SimFailed)
    } else if status.flags & STATUS_FLAG_FINISHED != 0 {
        Some(StopReason::Finished)
    } else {
        None
    }
}
