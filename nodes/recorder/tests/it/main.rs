//! Integration tests of fracsim-recorder, one test binary: each former test file is a module.

mod common;

mod config_and_bin;
mod record_roundtrip;
mod recover_truncated;
mod ros2_clock;
mod rotation;
