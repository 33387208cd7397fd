//! Response analysis: step metrics, steady-state amplitudes, stability bounds, and seed 003's
//! amplitude–frequency equation.

pub mod amplitude;
pub mod stability;

pub use amplitude::steady_state_amplitude;
