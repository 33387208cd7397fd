//! The five models behind one enum: built from the scenario, stepped with one tick's inputs,
//! checked by the divergence guard, and published as their state message.

use fracsim_dynamics::fractional::soe::SoeKernel;
use fracsim_dynamics::fractional::{build_operator, OperatorKind, OperatorParams};
use fracsim_dynamics::models::dac::Dac;
use fracsim_dynamics::models::vdp::{Vdp, VdpSolverKind};
use fracsim_dynamics::models::{HalfCar, Msd, QuarterCar, RoadPoint, ThirdOrder};
use fracsim_dynamics::ParamError;
use fracsim_msgs::{
    ControlledState, DacOutput, HalfCarState, Message, MsdState, QuarterCarState, RoadInput, ThirdOrderState,
    Time, VdpState,
};
use fracsim_scenario::{graph, ModelKind, Scenario, ScenarioError};
use fracsim_transport::matching::MatchCount;
use fracsim_transport::ports::{FanoutPublisher, PortMessage, PortOpener, Transports};

use crate::faults::FaultCounts;
use crate::measured::MeasuredState;
use fracsim_transport::{Publisher, TransportError};

/// Everything one step k → k+1 needs from the other nodes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepInputs {
    /// Road [front, rear] at t_k.
    pub road_start: [RoadPoint; 2],
    /// Road [front, rear] at t_{k+1}.
    pub road_end: [RoadPoint; 2],
    /// Actuator forces [u1, u2] held over the tick (N).
    pub forces: [f64; 2],
    /// Reference r of the tick (m), shown in the MSD state.
    pub reference: f64,
}

/// Road points [front, rear] of a road sample.
pub fn road_points(sample: &RoadInput) -> [RoadPoint; 2] {
    [RoadPoint { u: sample.u1, du: sample.du1 }, RoadPoint { u: sample.u2, du: sample.du2 }]
}

/// The measured state of a controlled model, when `[faults.state]` sets a fault (boxed: built
/// once at start, and it keeps the delay window).
type Measured<M, const N: usize> = Option<Box<MeasuredState<M, N>>>;

/// A model with the publisher(s) of its state topic (and, for the models a controller reads,
/// of the measured state).
pub enum SimModel {
    /// Half-car (seed 000).
    HalfCar(HalfCar, FanoutPublisher<HalfCarState>, Measured<HalfCarState, 8>),
    /// Quarter-car.
    QuarterCar(QuarterCar, FanoutPublisher<QuarterCarState>, Measured<QuarterCarState, 4>),
    /// Mass–spring–damper (seed 001); the last reference is kept for the state message.
    Msd(Msd, FanoutPublisher<MsdState>, Measured<MsdState, 2>, f64),
    /// Fractional Van der Pol (seed 002) with its DAC output.
    Vdp(Vdp, FanoutPublisher<VdpState>, Dac, FanoutPublisher<DacOutput>),
    /// Third-order parametric oscillator (seed 003).
    ThirdOrder(ThirdOrder, FanoutPublisher<ThirdOrderState>),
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

fn param(model: ModelKind) -> impl Fn(ParamError) -> ScenarioError {
    move |e| ScenarioError::from_param(&format!("sim.{}", model.name()), e)
}

impl SimModel {
    /// Builds the scenario's model (operator from `sim.operator` / `sim.soe`) and opens its
    /// state publisher(s) on every configured transport, with the measured state's when
    /// `[faults.state]` sets a fault.
    pub fn build<R: PortOpener>(scenario: &Scenario, transports: &Transports<R>) -> Result<Self, BuildError> {
        let sim = &scenario.sim;
        let h = scenario.step_s();
        let (kind, soe) = (sim.operator, sim.soe);
        let op = move |p: OperatorParams| build_operator(kind, p, &soe);
        let e = param(sim.model);
        Ok(match sim.model {
            ModelKind::HalfCar => Self::HalfCar(
                HalfCar::new(sim.half_car, h, op).map_err(e)?,
                transports.publisher(HalfCarState::TOPIC)?,
                measured(scenario, transports)?,
            ),
            ModelKind::QuarterCar => Self::QuarterCar(
                QuarterCar::new(sim.quarter_car, h, op).map_err(e)?,
                transports.publisher(QuarterCarState::TOPIC)?,
                measured(scenario, transports)?,
            ),
            ModelKind::Msd => Self::Msd(
                Msd::new(sim.msd, h).map_err(e)?,
                transports.publisher(MsdState::TOPIC)?,
                measured(scenario, transports)?,
                0.0,
            ),
            ModelKind::Vdp => Self::Vdp(
                Vdp::with_soe(sim.vdp, &sim.soe).map_err(e)?,
                transports.publisher(VdpState::TOPIC)?,
                Dac::new(sim.dac).map_err(param_dac)?,
                transports.publisher(DacOutput::TOPIC)?,
            ),
            ModelKind::ThirdOrder => Self::ThirdOrder(
                ThirdOrder::new(sim.third_order, h, sim.third_order_x0, op).map_err(e)?,
                transports.publisher(ThirdOrderState::TOPIC)?,
            ),
        })
    }

    /// The topic of the state message.
    pub fn state_topic(&self) -> &'static str {
        match self {
            Self::HalfCar(..) => HalfCarState::TOPIC,
            Self::QuarterCar(..) => QuarterCarState::TOPIC,
            Self::Msd(..) => MsdState::TOPIC,
            Self::Vdp(..) => VdpState::TOPIC,
            Self::ThirdOrder(..) => ThirdOrderState::TOPIC,
        }
    }

    /// Steps k → k+1. A non-finite command is an error naming the field.
    pub fn step(&mut self, inputs: &StepInputs) -> Result<(), ParamError> {
        for (field, v) in [("u1", inputs.forces[0]), ("u2", inputs.forces[1])] {
            if !v.is_finite() {
                return Err(ParamError::new("command", field, v, "must be finite"));
            }
        }
        match self {
            Self::HalfCar(m, ..) => m.step(inputs.road_start, inputs.road_end, inputs.forces),
            Self::QuarterCar(m, ..) => m.step(inputs.road_start[0], inputs.road_end[0], inputs.forces[0]),
            Self::Msd(m, _, _, r) => {
                m.step(inputs.forces[0])?;
                *r = inputs.reference;
            }
            Self::Vdp(m, ..) => m.step(),
            Self::ThirdOrder(m, _) => m.step(),
        }
        Ok(())
    }

    /// Divergence guard: the first state component that is non-finite or beyond `bound` in
    /// magnitude, as (field name, value).
    pub fn out_of_bound(&self, bound: f64) -> Option<(&'static str, f64)> {
        let check = |names: &[&'static str], values: &[f64]| {
            names
                .iter()
                .zip(values)
                .find(|(_, v)| !(v.is_finite() && v.abs() <= bound))
                .map(|(n, v)| (*n, *v))
        };
        match self {
            Self::HalfCar(m, ..) => {
                check(&["y_c", "phi", "y1", "y2", "dy_c", "dphi", "dy1", "dy2"], &m.state())
            }
            Self::QuarterCar(m, ..) => check(&["z_s", "z_u", "dz_s", "dz_u"], &m.state()),
            Self::Msd(m, ..) => check(&["y", "dy"], &m.state()),
            Self::Vdp(m, ..) => check(&["x", "y"], &m.state()),
            Self::ThirdOrder(m, _) => check(&["x", "dx", "ddx"], &m.state()),
        }
    }

    /// Publishes the state of tick `seq` (then the measured state, or the DAC output of the
    /// VdP).
    pub fn publish(&mut self, seq: u64, stamp: Time) -> Result<(), TransportError> {
        match self {
            Self::HalfCar(m, p, measured) => {
                let [y_c, phi, y1, y2, dy_c, dphi, dy1, dy2] = m.state();
                let [front, rear] = m.road();
                let [f1, f2] = m.forces();
                let state = HalfCarState {
                    stamp,
                    seq,
                    y_c,
                    phi,
                    y1,
                    y2,
                    dy_c,
                    dphi,
                    dy1,
                    dy2,
                    ddy_c: m.body_accel(),
                    u1: front.u,
                    u2: rear.u,
                    f1,
                    f2,
                };
                publish_with_measured(p, measured, &state)
            }
            Self::QuarterCar(m, p, measured) => {
                let [z_s, z_u, dz_s, dz_u] = m.state();
                let state = QuarterCarState {
                    stamp,
                    seq,
                    z_s,
                    z_u,
                    dz_s,
                    dz_u,
                    ddz_s: m.sprung_accel(),
                    u: m.road().u,
                    f: m.force(),
                };
                publish_with_measured(p, measured, &state)
            }
            Self::Msd(m, p, measured, r) => {
                let state = MsdState { stamp, seq, y: m.y(), dy: m.dy(), u: m.input(), r: *r };
                publish_with_measured(p, measured, &state)
            }
            Self::Vdp(m, p, dac, dac_pub) => {
                let [x, y] = m.state();
                p.publish(&VdpState { stamp, seq, x, y })?;
                let frame = dac.convert(x, y);
                dac_pub.publish(&DacOutput {
                    stamp,
                    seq,
                    code_x: frame.code_x,
                    code_y: frame.code_y,
                    volts_x: frame.volts_x,
                    volts_y: frame.volts_y,
                    clipped: dac.clipped_samples(),
                })
            }
            Self::ThirdOrder(m, p) => {
                let [x, dx, ddx] = m.state();
                p.publish(&ThirdOrderState { stamp, seq, x, dx, ddx })
            }
        }
    }

    /// Calls `f(topic, dropped)` for each publisher of the model: the state, and the measured
    /// state or the DAC output (without allocating: the status sums it every period).
    pub fn each_dropped(&self, f: &mut dyn FnMut(&'static str, u64)) {
        let topic = self.state_topic();
        match self {
            Self::HalfCar(_, p, s) => {
                f(topic, p.dropped());
                s.iter().for_each(|m| f(m.port().0, m.dropped()));
            }
            Self::QuarterCar(_, p, s) => {
                f(topic, p.dropped());
                s.iter().for_each(|m| f(m.port().0, m.dropped()));
            }
            Self::Msd(_, p, s, _) => {
                f(topic, p.dropped());
                s.iter().for_each(|m| f(m.port().0, m.dropped()));
            }
            Self::Vdp(_, p, _, d) => {
                f(topic, p.dropped());
                f(DacOutput::TOPIC, d.dropped());
            }
            Self::ThirdOrder(_, p) => f(topic, p.dropped()),
        }
    }
}

impl SimModel {
    /// What the state's faults did so far (none without `[faults.state]`).
    pub fn measured_counts(&self) -> FaultCounts {
        match self {
            Self::HalfCar(_, _, Some(s)) => s.counts(),
            Self::QuarterCar(_, _, Some(s)) => s.counts(),
            Self::Msd(_, _, Some(s), _) => s.counts(),
            _ => FaultCounts::default(),
        }
    }

    /// The state publisher(s) with their topics (for the wait for matched subscribers).
    pub fn publishers(&self) -> Vec<(&'static str, &dyn MatchCount)> {
        let topic = self.state_topic();
        let mut ports: Vec<(&'static str, &dyn MatchCount)> = match self {
            Self::HalfCar(_, p, _) => vec![(topic, p)],
            Self::QuarterCar(_, p, _) => vec![(topic, p)],
            Self::Msd(_, p, ..) => vec![(topic, p)],
            Self::Vdp(_, p, _, d) => vec![(topic, p), (DacOutput::TOPIC, d)],
            Self::ThirdOrder(_, p) => vec![(topic, p)],
        };
        ports.extend(match self {
            Self::HalfCar(_, _, Some(s)) => Some(port_of(s.port())),
            Self::QuarterCar(_, _, Some(s)) => Some(port_of(s.port())),
            Self::Msd(_, _, Some(s), _) => Some(port_of(s.port())),
            _ => None,
        });
        ports
    }
}

fn port_of<'a, M: PortMessage>(
    (topic, port): (&'static str, &'a FanoutPublisher<M>),
) -> (&'static str, &'a dyn MatchCount) {
    (topic, port)
}

/// The measured state of the scenario's model, when `[faults.state]` sets a fault.
fn measured<M: PortMessage + ControlledState<N>, const N: usize, R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
) -> Result<Measured<M, N>, TransportError> {
    let Some(topic) = graph::measured_state_topic(scenario) else { return Ok(None) };
    let f = &scenario.faults;
    Ok(Some(Box::new(MeasuredState::open(transports, topic, f.state, scenario.step_s(), f.seed)?)))
}

/// Publishes `state`, then its measured state when there is one.
fn publish_with_measured<M: PortMessage + ControlledState<N>, const N: usize>(
    port: &mut FanoutPublisher<M>,
    measured: &mut Measured<M, N>,
    state: &M,
) -> Result<(), TransportError> {
    port.publish(state)?;
    measured.as_mut().map_or(Ok(()), |m| m.publish(state))
}

fn param_dac(e: ParamError) -> ScenarioError {
    ScenarioError::from_param("sim.dac", e)
}

/// What the scenario's fractional memory is, for the start-up log: the operator (or VdP
/// solver) and, for the bounded-memory ones, the sum-of-exponentials size N_exp chosen for
/// the model's order at the tick h with `sim.soe`'s tolerance and horizon.
pub fn fractional_memory(scenario: &Scenario) -> String {
    let sim = &scenario.sim;
    let h = scenario.step_s();
    let soe = sim.soe;
    let (order, fast, name) = match sim.model {
        ModelKind::Msd => return "integer order (no fractional memory)".to_string(),
        ModelKind::Vdp => {
            let fast = sim.vdp.solver == VdpSolverKind::FastL1;
            (sim.vdp.gamma, fast, format!("vdp solver {:?}", sim.vdp.solver))
        }
        ModelKind::HalfCar | ModelKind::QuarterCar | ModelKind::ThirdOrder => {
            let alpha = match sim.model {
                ModelKind::HalfCar => sim.half_car.alpha,
                ModelKind::QuarterCar => sim.quarter_car.alpha,
                _ => sim.third_order.alpha,
            };
            let fast = matches!(sim.operator, OperatorKind::Fast | OperatorKind::FastRiemannLiouville);
            (alpha, fast, format!("operator {:?}", sim.operator))
        }
    };
    if !fast {
        return format!("{name}, order {order}: full memory, O(n) per step");
    }
    let kernel = if sim.model == ModelKind::Vdp {
        SoeKernel::integral_kernel("sim.soe", order, h, soe)
    } else {
        SoeKernel::derivative_kernel("sim.soe", order, h, soe)
    };
    match kernel {
        Ok(k) => format!(
            "{name}, order {order}: bounded memory, N_exp = {} exponentials (epsilon {:e}, t_max {} s, h {} s)",
            k.n_exp(),
            soe.epsilon,
            soe.t_max_s,
            h
        ),
        Err(e) => format!("{name}, order {order}: {e}"),
    }
}
