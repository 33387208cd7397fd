//! Integration tests of fracsim-sim, one test binary: each former test file is a module.

mod common;

mod cli;
mod lockstep_half_car;
mod lockstep_msd;
mod no_alloc_tick;
mod realtime;
mod realtime_time_base;
mod vdp_dac_and_guard;
