//! Integration tests of fracsim-dynamics, one test binary: each former test file is a module.

mod common;
mod vdp_support;

mod bagley_torvik_response;
mod cfe_operator;
mod control_lqr;
mod control_pid;
mod control_pole_placement;
mod fast_half_car;
mod fast_l1_operator;
mod fast_l1_solver;
mod fractional_convergence;
mod fractional_exact;
mod fractional_kind;
mod fractional_relaxation;
mod half_car_actuator;
mod half_car_harmonic_road;
mod half_car_params;
mod half_car_viscous_limit;
mod msd_model;
mod msd_step_response;
mod quarter_car_road;
mod road_bump;
mod road_iso8608;
mod road_iso8608_ticker;
mod road_step;
mod road_validation;
mod third_order_resonance;
mod vdp_dac;
mod vdp_params;
mod vdp_reference_solver;
mod vdp_solver_convergence;
mod vdp_solvers;
mod vdp_stability;
