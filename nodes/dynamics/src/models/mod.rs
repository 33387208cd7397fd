//! The papers' models: parameter structs with the papers' defaults, `validate()`, and a
//! one-tick-at-a-time `step`.

pub mod msd;

pub use msd::{Msd, MsdParams};
pub mod dac;
pub mod vdp;
