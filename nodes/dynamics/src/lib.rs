//! fracsim's pure maths: fractional operators, integrators, the papers' models, control design
//! and response analysis. No I/O, no threads, no transport: everything steps one tick at a time
//! and is driven by the nodes.
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod analysis;
pub mod control;
pub mod error;
pub mod fractional;
pub mod integrators;
pub mod models;
pub mod ranges;
pub mod road;
pub mod special;

pub use error::ParamError;
