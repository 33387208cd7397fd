//! Integration tests of fracsim-transport, one test binary: each former test file is a module.

mod conformance;

mod conformance_crossbeam;
mod conformance_iox;
mod conformance_ros2;
mod fixed_rate_clock;
mod iox_backpressure;
mod local_backpressure;
mod no_alloc;
mod ports_facade;
