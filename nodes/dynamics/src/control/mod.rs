//! Control design: controllability, Ackermann pole placement, reference scaling, LQR, PID.
//!
//! Matrices are `nalgebra::DMatrix<f64>` so one API serves the MSD (n = 2), quarter-car (n = 4)
//! and half-car (n = 8) plants. Design routines return [`ControlError`]; PID parameters validate
//! to [`crate::ParamError`] like every other parameter set.

pub mod controllability;
pub mod error;
pub mod lqr;
pub mod pid;
pub mod pole_placement;
pub mod reference_scaling;
pub mod state_space;

pub use controllability::{
    check_stabilisable, controllability_matrix, controllability_rank, is_controllable, DEFAULT_RANK_RTOL,
};
pub use error::ControlError;
pub use lqr::{lqr, riccati_residual, solve_lyapunov, LqrSolution};
pub use pid::{AntiWindup, DerivativeOn, Pid, PidParams};
pub use pole_placement::ackermann;
pub use reference_scaling::{reference_scaling, ReferenceScaling};
pub use state_space::{eigenvalues, StateSpace};
