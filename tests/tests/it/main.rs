//! Integration tests of fracsim-tests (end-to-end, across processes), one test binary: each former test file is a module.

mod damaged_recordings;
mod fuzz_mcap;
mod fuzz_smoke;
mod graph_clock;
mod graph_determinism;
mod graph_divergence;
mod graph_guard;
mod graph_half_car;
mod graph_mixed_runs;
mod graph_msd;
mod graph_preflight;
mod graph_realtime_ros2;
mod graph_realtime_time_base;
mod graph_replay;
mod graph_restart;
mod graph_shutdown;
mod graph_supervision;
mod graph_vdp;
mod iox_kill_restart;
mod mcap_readers;
mod recorder_clock_readers;
mod recorder_crash;
mod recorder_full_disk;
mod ros2_cyclone_interop;
mod ros2_rust_ports;
mod scenario_extremes;
