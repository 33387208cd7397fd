//! The state vector x of each controllable model's state message, in the order of the model's
//! state space (the order the gains K are designed in).

use fracsim_msgs::{ControlledState, HalfCarState, MsdState, QuarterCarState};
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

impl StateVector {
    /// x of a controlled state message (N ≤ [`MAX_STATES`]).
    pub fn of<const N: usize>(x: [f64; N]) -> Self {
        let mut values = [0.0; MAX_STATES];
        let n = N.min(MAX_STATES);
        values[..n].copy_from_slice(&x[..n]);
        Self::new(values, n)
    }
}

/// The controllable models' state messages, x from [`ControlledState`].
macro_rules! plant_states {
    ($($t:ty),*) => {$(
        impl PlantState for $t {
            fn state_vector(&self) -> StateVector {
                StateVector::of(self.x())
            }
        }
    )*};
}

plant_states!(MsdState, QuarterCarState, HalfCarState);
