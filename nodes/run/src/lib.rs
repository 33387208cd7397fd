//! fracsim's launcher and supervisor (`fracsim-run`, and `launch-scripts/run.sh`, which calls
//! it): one scenario's whole graph, either as node processes it starts in order, supervises and
//! stops in order ([`supervise`]), or as threads of this one process over crossbeam
//! ([`in_process`]); then the recording's summary ([`report`]). What it is given is settled and
//! checked before anything starts ([`launch`]); how each node ended is judged by the pure
//! functions of [`exit`].
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod exit;
pub mod in_process;
pub mod launch;
pub mod launcher;
pub mod protocol;
pub mod report;
pub mod supervise;

pub use in_process::{in_process_scenario, run, GraphError, GraphSummary};
