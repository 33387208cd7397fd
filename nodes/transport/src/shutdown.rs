//! Clean shutdown on Ctrl-C (SIGINT) and SIGTERM: a flag the node loops poll.
//!
//! iceoryx2's own signal handling is off in our nodes (see `iox`), so every node installs this
//! once at start and checks [`Shutdown::requested`] in its loop, then finalises (the recorder
//! closes its MCAP file) and exits 0.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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
