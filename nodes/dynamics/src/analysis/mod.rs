//! Response analysis: step metrics, steady-state amplitudes, stability bounds, and seed 003's
//! amplitude–frequency equation.

pub mod amplitude;
pub mod amplitude_frequency;
pub mod frequency_response;
pub mod stability;
pub mod step_metrics;
pub mod vdp_threshold;

pub use amplitude::steady_state_amplitude;
pub use step_metrics::{step_metrics, step_metrics_with, StepMetrics, StepMetricsError, StepMetricsOptions};
