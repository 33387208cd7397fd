//! The papers' models: parameter structs with the papers' defaults, `validate()`, and a
//! one-tick-at-a-time `step`.

pub mod dac;
pub mod vdp;
