//! Integration tests of fracsim-replay, one test binary: each former test file is a module.

mod common;

mod cli;
mod follow_sim;
mod options_and_schedule;
mod play_every_type;
mod ros2_clock;
