//! The one interface every model of the sim implements: built from its parameters and the
//! tick, stepped from one tick's inputs, and read back as named outputs (the fields of its state
//! message, in order). The sim, the scenario and the plot know a model only through this trait
//! and the one list of models (`fracsim_scenario::for_each_model!`).

use core::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::road::RoadPoint;
use crate::fractional::soe::SoeConfig;
use crate::fractional::{build_operator, FractionalOperator, OperatorKind, OperatorParams};
use crate::ParamError;

/// Most outputs a model may have (the half-car has 13).
pub const MAX_OUTPUTS: usize = 16;

/// Everything one step k → k+1 takes from the other nodes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TickInputs {
    /// Road [front, rear] at t_k.
    pub road_start: [RoadPoint; 2],
    /// Road [front, rear] at t_{k+1}.
    pub road_end: [RoadPoint; 2],
    /// Actuator forces [u1, u2] held over the tick (N).
    pub forces: [f64; 2],
    /// Reference r of the tick (m), shown in the state of the models that report it.
    pub reference: f64,
}

/// How a model builds its fractional operators: the tick (the only step a model runs on) and
/// the scenario's operator choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildContext {
    /// The tick h = 1/rate (s).
    pub step_s: f64,
    /// The operator of the models with a fractional derivative (`sim.operator`).
    pub operator: OperatorKind,
    /// Kernel tolerance and horizon of the fast operators (`sim.soe`).
    pub soe: SoeConfig,
}

impl BuildContext {
    /// The scenario's operator for `params` (order and step).
    pub fn operator(&self, params: OperatorParams) -> Result<Box<dyn FractionalOperator>, ParamError> {
        build_operator(self.operator, params, &self.soe)
    }

    /// Whether [`BuildContext::operator`] builds a bounded-memory (sum-of-exponentials) kind.
    pub fn operator_is_fast(&self) -> bool {
        matches!(self.operator, OperatorKind::Fast | OperatorKind::FastRiemannLiouville)
    }
}

/// What a model's fractional memory is, for the start-up log.
#[derive(Debug, Clone, PartialEq)]
pub enum FractionalMemory {
    /// No fractional term.
    IntegerOrder,
    /// A fractional term of order `order` computed by `method`.
    Fractional {
        /// The order of the fractional derivative (or integral, for `integral`).
        order: f64,
        /// What computes it (an operator or a solver), as the log names it.
        method: String,
        /// Bounded memory (a sum-of-exponentials kernel), not the full history.
        bounded: bool,
        /// The kernel is that of an integral of order `order` (the commensurate solvers), not of
        /// a derivative.
        integral: bool,
    },
}

/// A model the sim integrates one tick at a time.
pub trait Model: Sized + Send + Debug + 'static {
    /// Its parameters: the `[sim.<NAME>]` section (serde; every field defaulted).
    type Params: Copy + Default + PartialEq + Debug + Serialize + DeserializeOwned + Send + Sync + 'static;
    /// Its configuration name (`sim.model = "<NAME>"`, section `[sim.<NAME>]`).
    const NAME: &'static str;
    /// Whether it takes the road inputs (the vehicle models).
    const HAS_ROAD: bool = false;
    /// How many actuator forces it takes (0: no controller can drive it).
    const INPUTS: usize = 0;
    /// The names of its outputs: the fields of its state message after `stamp` and `seq`, in
    /// order. The first [`Model::STATE_LEN`] are its state.
    const OUTPUTS: &'static [&'static str];
    /// How many of the outputs are the state (checked by the divergence guard).
    const STATE_LEN: usize;

    /// Rejects invalid parameters, naming the field (`step_s` is the tick, for the parameters
    /// that must agree with it).
    fn validate(params: &Self::Params, step_s: f64) -> Result<(), ParamError>;

    /// The model at its initial state.
    fn build(params: &Self::Params, ctx: &BuildContext) -> Result<Self, ParamError>;

    /// Steps k → k+1 with the tick's inputs.
    fn step(&mut self, inputs: &TickInputs) -> Result<(), ParamError>;

    /// Writes the outputs, in [`Model::OUTPUTS`] order, to `out[..OUTPUTS.len()]`.
    fn outputs(&self, out: &mut [f64]);

    /// What its fractional memory is, for the start-up log.
    fn memory(params: &Self::Params, ctx: &BuildContext) -> FractionalMemory;
}

/// The first state output of `model` that is non-finite or beyond `bound` in magnitude, as
/// (name, value): the divergence guard.
pub fn out_of_bound<M: Model>(model: &M, bound: f64) -> Option<(&'static str, f64)> {
    let mut out = [0.0; MAX_OUTPUTS];
    model.outputs(&mut out);
    M::OUTPUTS[..M::STATE_LEN]
        .iter()
        .zip(out)
        .find(|(_, v)| !(v.is_finite() && v.abs() <= bound))
        .map(|(n, v)| (*n, v))
}

/// The fractional memory of a model with one derivative of order `order` computed by the
/// scenario's operator.
pub fn operator_memory(order: f64, ctx: &BuildContext) -> FractionalMemory {
    FractionalMemory::Fractional {
        order,
        method: format!("operator {:?}", ctx.operator),
        bounded: ctx.operator_is_fast(),
        integral: false,
    }
}
