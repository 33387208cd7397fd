//! The state vector x of each controllable model's state message, in the order of the model's
//! state space (the order the gains K are designed in).

use fracsim_msgs::{HalfCarState, MsdState, QuarterCarState};
use fracsim_transport::ports::PortMessage;

/// Most states any controllable model has (the half-car's 8).
pub const MAX_STATES: usize = 8;

/// A state vector of up to [`MAX_STATES`] entries, without allocating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateVector {
    values: [f64; MAX_STATES],
    len: usize,
}

impl StateVector {
    /// The first `len` entries of `values` (`len` ≤ [`MAX_STATES`]).
    pub fn new(values: [f64; MAX_STATES], len: usize) -> Self {
        Self { values, len: len.min(MAX_STATES) }
    }

    /// The entries.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// A model state message the controller feeds back.
pub trait PlantState: PortMessage {
    /// x in state-space order.
    fn state_vector(&self) -> StateVector;
}

impl PlantState for MsdState {
    /// [y, ẏ].
    fn state_vector(&self) -> StateVector {
        StateVector::new([self.y, self.dy, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 2)
    }
}

impl PlantState for QuarterCarState {
    /// [z_s, z_u, ż_s, ż_u].
    fn state_vector(&self) -> StateVector {
        StateVector::new([self.z_s, self.z_u, self.dz_s, self.dz_u, 0.0, 0.0, 0.0, 0.0], 4)
    }
}

impl PlantState for HalfCarState {
    /// [y_C, φ, y₁, y₂, ẏ_C, φ̇, ẏ₁, ẏ₂].
    fn state_vector(&self) -> StateVector {
        StateVector::new([self.y_c, self.phi, self.y1, self.y2, self.dy_c, self.dphi, self.dy1, self.dy2], 8)
    }
}
