//! Every model of [`fracsim_scenario::for_each_model`] as one [`Plant`]: the model
//! ([`fracsim_dynamics::models::Model`]) with the publisher of its state message, built from its
//! outputs by position ([`fracsim_msgs::StateMessage`]), the measured state for the models a
//! controller drives (when `[faults.state]` sets a fault), and the DAC output of the VdP.

use core::ops::{Deref, DerefMut};

use fracsim_dynamics::fractional::soe::SoeKernel;
use fracsim_dynamics::models::dac::Dac;
use fracsim_dynamics::models::{BuildContext, FractionalMemory, Model, RoadPoint, MAX_OUTPUTS};
use fracsim_dynamics::ParamError;
use fracsim_msgs::{ControlledState, DacOutput, Message, RoadInput, StateMessage, Time};
use fracsim_scenario::{graph, ModelKind, Scenario, ScenarioError};
use fracsim_transport::matching::MatchCount;
use fracsim_transport::ports::{FanoutPublisher, PortMessage, PortOpener, Transports};
use fracsim_transport::{Publisher, TransportError};

use crate::faults::FaultCounts;
use crate::measured::MeasuredState;
use crate::status::SimPort;

/// Everything one step k → k+1 needs from the other nodes.
pub type StepInputs = fracsim_dynamics::models::TickInputs;

/// Road points [front, rear] of a road sample.
pub fn road_points(sample: &RoadInput) -> [RoadPoint; 2] {
    [RoadPoint { u: sample.u1, du: sample.du1 }, RoadPoint { u: sample.u2, du: sample.du2 }]
}

/// A model with its publishers: what the tick loop does with it.
pub trait Plant: Send {
    /// Steps k → k+1. A non-finite command is an error naming the field.
    fn step(&mut self, inputs: &StepInputs) -> Result<(), ParamError>;
    /// Divergence guard: the first state component that is non-finite or beyond `bound` in
    /// magnitude, as (field name, value).
    fn out_of_bound(&self, bound: f64) -> Option<(&'static str, f64)>;
    /// Publishes the state of tick `seq` (then the measured state, or the DAC output).
    fn publish(&mut self, seq: u64, stamp: Time) -> Result<(), TransportError>;
    /// Calls `f(port, topic, dropped, decimated)` for each publisher (without allocating: the
    /// status sums the drops every period).
    fn each_port(&self, f: &mut dyn FnMut(SimPort, &'static str, u64, u64));
    /// What the state's faults did so far (none without `[faults.state]`).
    fn measured_counts(&self) -> FaultCounts;
    /// The publishers with their topics (for the wait for matched subscribers).
    fn publishers(&self) -> Vec<(&'static str, &dyn MatchCount)>;
    /// Hands the state (and measured state) published last to subscribers that opened since
    /// ([`fracsim_transport::Publisher::update_connections`]).
    fn update_connections(&self) -> Result<(), TransportError>;
}

/// The scenario's model as a [`Plant`].
pub struct SimModel(Box<dyn Plant>);

impl Deref for SimModel {
    type Target = dyn Plant;
    fn deref(&self) -> &Self::Target {
        &*self.0
    }
}

impl DerefMut for SimModel {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut *self.0
    }
}

/// Why the model could not be built (a configuration problem: exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// A parameter was rejected.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The state publisher could not be opened.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// The measured-state publisher, whatever the length of the controlled state.
trait MeasuredPort<S>: Send {
    fn publish(&mut self, truth: &S) -> Result<(), TransportError>;
    fn counts(&self) -> FaultCounts;
    fn dropped(&self) -> u64;
    fn decimated(&self) -> u64;
    fn port(&self) -> (&'static str, &dyn MatchCount);
    fn update_connections(&self) -> Result<(), TransportError>;
}

impl<S: PortMessage + ControlledState<N>, const N: usize> MeasuredPort<S> for MeasuredState<S, N> {
    fn publish(&mut self, truth: &S) -> Result<(), TransportError> {
        MeasuredState::publish(self, truth)
    }
    fn counts(&self) -> FaultCounts {
        MeasuredState::counts(self)
    }
    fn dropped(&self) -> u64 {
        MeasuredState::dropped(self)
    }
    fn decimated(&self) -> u64 {
        MeasuredState::port(self).1.decimated()
    }
    fn port(&self) -> (&'static str, &dyn MatchCount) {
        let (topic, port) = MeasuredState::port(self);
        (topic, port)
    }
    fn update_connections(&self) -> Result<(), TransportError> {
        MeasuredState::port(self).1.update_connections()
    }
}

/// The VdP's DAC and the publisher of its output.
struct DacStage {
    dac: Dac,
    port: FanoutPublisher<DacOutput>,
}

/// One model with its publishers.
struct ModelPlant<M: Model, S: PortMessage + StateMessage> {
    model: M,
    port: FanoutPublisher<S>,
    measured: Option<Box<dyn MeasuredPort<S>>>,
    dac: Option<DacStage>,
}

impl<M: Model, S: PortMessage + StateMessage> Plant for ModelPlant<M, S> {
    fn step(&mut self, inputs: &StepInputs) -> Result<(), ParamError> {
        for (field, v) in [("u1", inputs.forces[0]), ("u2", inputs.forces[1])] {
            if !v.is_finite() {
                return Err(ParamError::new("command", field, v, "must be finite"));
            }
        }
        self.model.step(inputs)
    }

    fn out_of_bound(&self, bound: f64) -> Option<(&'static str, f64)> {
        fracsim_dynamics::models::model::out_of_bound(&self.model, bound)
    }

    fn publish(&mut self, seq: u64, stamp: Time) -> Result<(), TransportError> {
        let mut outputs = [0.0; MAX_OUTPUTS];
        self.model.outputs(&mut outputs);
        let state = S::from_fields(stamp, seq, &outputs[..M::OUTPUTS.len()]);
        self.port.publish(&state)?;
        if let Some(m) = &mut self.measured {
            m.publish(&state)?;
        }
        if let Some(DacStage { dac, port }) = &mut self.dac {
            let frame = dac.convert(outputs[0], outputs[1]);
            port.publish(&DacOutput {
                stamp,
                seq,
                code_x: frame.code_x,
                code_y: frame.code_y,
                volts_x: frame.volts_x,
                volts_y: frame.volts_y,
                clipped: dac.clipped_samples(),
            })?;
        }
        Ok(())
    }

    fn each_port(&self, f: &mut dyn FnMut(SimPort, &'static str, u64, u64)) {
        f(SimPort::State, S::TOPIC, self.port.dropped(), self.port.decimated());
        if let Some(m) = &self.measured {
            f(SimPort::MeasuredState, m.port().0, m.dropped(), m.decimated());
        }
        if let Some(d) = &self.dac {
            f(SimPort::Dac, DacOutput::TOPIC, d.port.dropped(), d.port.decimated());
        }
    }

    fn measured_counts(&self) -> FaultCounts {
        self.measured.as_ref().map_or_else(FaultCounts::default, |m| m.counts())
    }

    fn publishers(&self) -> Vec<(&'static str, &dyn MatchCount)> {
        let mut ports: Vec<(&'static str, &dyn MatchCount)> = vec![(S::TOPIC, &self.port)];
        ports.extend(self.measured.as_ref().map(|m| m.port()));
        ports.extend(self.dac.as_ref().map(|d| (DacOutput::TOPIC, &d.port as &dyn MatchCount)));
        ports
    }

    fn update_connections(&self) -> Result<(), TransportError> {
        self.port.update_connections()?;
        self.measured.as_ref().map_or(Ok(()), |m| m.update_connections())
    }
}

/// The build context of the scenario: the tick and the operator choice.
pub fn build_context(scenario: &Scenario) -> BuildContext {
    BuildContext { step_s: scenario.step_s(), operator: scenario.sim.operator, soe: scenario.sim.soe }
}

/// Builds `M` from its section and opens its publishers; `measured` is the measured-state
/// publisher when the model has one.
fn plant<M: Model, S: PortMessage + StateMessage, R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    params: &M::Params,
    measured: Option<Box<dyn MeasuredPort<S>>>,
) -> Result<SimModel, BuildError> {
    let section = format!("sim.{}", M::NAME);
    let model =
        M::build(params, &build_context(scenario)).map_err(|e| ScenarioError::from_param(&section, e))?;
    let dac = if scenario.sim.model == ModelKind::Vdp {
        let dac = Dac::new(scenario.sim.dac).map_err(|e| ScenarioError::from_param("sim.dac", e))?;
        Some(DacStage { dac, port: transports.publisher(DacOutput::TOPIC)? })
    } else {
        None
    };
    let port = transports.publisher(S::TOPIC)?;
    Ok(SimModel(Box::new(ModelPlant { model, port, measured, dac })))
}

/// The measured state of the scenario's model, when `[faults.state]` sets a fault.
fn measured<S: PortMessage + ControlledState<N>, const N: usize, R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
) -> Result<Option<Box<dyn MeasuredPort<S>>>, TransportError> {
    let Some(topic) = graph::measured_state_topic(scenario) else { return Ok(None) };
    let f = &scenario.faults;
    let port = MeasuredState::<S, N>::open(transports, topic, f.state, scenario.step_s(), f.seed)?;
    Ok(Some(Box::new(port)))
}

/// The measured-state publisher of an entry of the model list: none for a controlled state of
/// length 0.
macro_rules! measured_of {
    (0, $state:ty, $scenario:expr, $transports:expr) => {
        None
    };
    ($n:tt, $state:ty, $scenario:expr, $transports:expr) => {
        measured::<$state, $n, R>($scenario, $transports)?
    };
}

/// [`SimModel::build`] and [`fractional_memory`] over the model list.
macro_rules! sim_models {
    ($(($kind:ident, $name:ident, $model:ty, $state:ty, $controlled:tt, $doc:literal)),+ $(,)?) => {
        impl SimModel {
            /// Builds the scenario's model (operator from `sim.operator` / `sim.soe`) and opens
            /// its publisher(s) on every configured transport.
            pub fn build<R: PortOpener>(scenario: &Scenario, transports: &Transports<R>) -> Result<Self, BuildError> {
                let sim = &scenario.sim;
                match sim.model {
                    $(ModelKind::$kind => plant::<$model, $state, R>(
                        scenario,
                        transports,
                        &sim.$name,
                        measured_of!($controlled, $state, scenario, transports),
                    ),)+
                }
            }
        }

        /// The scenario's model's fractional memory.
        fn memory_of(scenario: &Scenario) -> FractionalMemory {
            let ctx = build_context(scenario);
            match scenario.sim.model {
                $(ModelKind::$kind => <$model as Model>::memory(&scenario.sim.$name, &ctx),)+
            }
        }
    };
}
fracsim_scenario::for_each_model!(sim_models);

/// What the scenario's fractional memory is, for the start-up log: the operator (or VdP
/// solver) and, for the bounded-memory ones, the sum-of-exponentials size N_exp chosen for
/// the model's order at the tick h with `sim.soe`'s tolerance and horizon.
pub fn fractional_memory(scenario: &Scenario) -> String {
    let FractionalMemory::Fractional { order, method, bounded, integral } = memory_of(scenario) else {
        return "integer order (no fractional memory)".to_string();
    };
    if !bounded {
        return format!("{method}, order {order}: full memory, O(n) per step");
    }
    let (h, soe) = (scenario.step_s(), scenario.sim.soe);
    let kernel = if integral {
        SoeKernel::integral_kernel("sim.soe", order, h, soe)
    } else {
        SoeKernel::derivative_kernel("sim.soe", order, h, soe)
    };
    match kernel {
        Ok(k) => format!(
            "{method}, order {order}: bounded memory, N_exp = {} exponentials (epsilon {:e}, t_max {} s, h {} s)",
            k.n_exp(),
            soe.epsilon,
            soe.t_max_s,
            h
        ),
        Err(e) => format!("{method}, order {order}: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each model's outputs are its state message's fields, by name and in order.
    macro_rules! outputs_are_fields {
        ($(($kind:ident, $name:ident, $model:ty, $state:ty, $controlled:tt, $doc:literal)),+ $(,)?) => {
            $(
                assert_eq!(<$model as Model>::OUTPUTS, <$state as StateMessage>::FIELDS, stringify!($kind));
                assert_eq!(<$model as Model>::NAME, stringify!($name), stringify!($kind));
                assert!(<$model as Model>::OUTPUTS.len() <= MAX_OUTPUTS);
                assert!(<$model as Model>::STATE_LEN <= <$model as Model>::OUTPUTS.len());
                assert_eq!(ModelKind::$kind.state_topic(), <$state as Message>::TOPIC);
            )+
        };
    }

    #[test]
    fn every_models_outputs_are_its_messages_fields() {
        fracsim_scenario::for_each_model!(outputs_are_fields);
    }
}
