//! The fixed-rate tick clock's settings (the clock itself is `fracsim_transport::clock`).

use serde::{Deserialize, Serialize};

/// Default spin margin (µs): the loop sleeps until this long before a deadline, then spins.
/// Sleep wake-ups on our shared VM land ≈60–100 µs late, so 200 µs keeps the spin phase (not the
/// scheduler) in charge of the last stretch. At 10 kHz (100 µs period) this means the loop spins
/// all the time, which is what a 10 kHz loop needs anyway.
pub const DEFAULT_SPIN_MARGIN_US: u64 = 200;

/// What to do when a tick's deadline has already passed (like ros2_control's
/// `overruns.manage`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OverrunPolicy {
    /// Run the late ticks back to back until the loop is on time again (no tick is lost;
    /// simulation time catches up with wall time).
    #[default]
    CatchUp,
    /// Drop every deadline already passed and wait for the next one (the skipped ticks are
    /// counted; the loop re-aligns to the original grid `start + k·period`).
    Skip,
}
