//! Response analysis: step metrics, steady-state amplitudes, stability bounds, and seed 003's
//! amplitude–frequency equation.

pub mod amplitude;
pub mod amplitude_frequency;
pub mod frequency_response;

pub use amplitude::steady_state_amplitude;
