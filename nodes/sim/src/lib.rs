//! fracsim sim node: integrates the scenario's model one tick at a time and publishes its state
//! (every transport), `/clock` (ROS 2) and `SimStatus`; lockstep or realtime (DESIGN §3, issue 5).
//!
//! Tick k ↔ stamp `Time::from_tick(k, step_ns)`, seq k. State 0 is published first; step
//! k → k+1 then uses Command k (+ Reference k for the MSD) and RoadInput k, k+1, and state k+1
//! is published. After tick N (`scenario.ticks()`) a final status with `STATUS_FLAG_FINISHED`;
//! a run stopped by divergence or an error ends with one flagged `STATUS_FLAG_DIVERGED` or
//! `STATUS_FLAG_FAILED`, so the other nodes and the recorder stop with it.
//! The loop allocates nothing and never blocks on DDS (ROS 2 ports are fed through bounded
//! queues by their own threads).
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod inputs;
pub mod model;
pub mod status;

use std::time::{Duration, Instant};

use fracsim_dynamics::ParamError;
use fracsim_msgs::{
    Clock, Message, SimStatus, Time, STATUS_FLAG_COMMAND_TIMEOUT, STATUS_FLAG_DIVERGED, STATUS_FLAG_FAILED,
    STATUS_FLAG_FINISHED,
};
use fracsim_scenario::{Mode, Pace, Scenario, ScenarioError, SimSection};
use fracsim_transport::clock::{FixedRateClock, LatenessSummary, MonotonicClock, SystemClock};
use fracsim_transport::ports::{FanoutPublisher, PortOpener, Transports};
use fracsim_transport::ros2::{open_clock, ClockOpener, Ros2Publisher};
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Publisher, TransportError};

use crate::inputs::{InputPorts, InputSet, LockstepInputs, RealtimeInputs};
use crate::model::{BuildError, SimModel};
use crate::status::StatusAccount;

/// The node's name (`fracsim-sim`, ROS 2 node `fracsim_sim`).
pub const NODE_NAME: &str = "sim";
/// The line printed on stdout once every port is open.
pub const READY_LINE: &str = "fracsim-sim ready";
/// Pause (ms) between opening the ports (and saying ready) and the first publish: subscribers
/// that opened before our publishers existed (the recorder, started first) attach on their next
/// receive — the recorder polls every 0.5 ms; DESIGN §8 measured VM stalls of up to 28 ms — and
/// until they have, iceoryx2 cannot hold a publisher back for them (back-pressure needs an
/// attached receiver), so a fast lockstep start could overflow their queues.
pub const SUBSCRIBER_ATTACH_GRACE_MS: u64 = 100;

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The scenario is invalid (exit code 2).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A transport failed, or a lockstep input did not come in time (exit code 1).
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The divergence guard stopped the run (exit code 1).
    #[error("diverged at tick {tick}: {field} = {value} is non-finite or beyond sim.state_bound = {bound}")]
    Diverged {
        /// The first tick whose state is out of bound.
        tick: u64,
        /// The state component.
        field: &'static str,
        /// Its value.
        value: f64,
        /// `sim.state_bound`.
        bound: f64,
    },
    /// An input sample was unusable (exit code 1).
    #[error("tick {tick}: bad input {}.{} = {}: {}", .source.owner, .source.field, .source.value, .source.reason)]
    Input {
        /// The tick it was for.
        tick: u64,
        /// What is wrong.
        source: ParamError,
    },
}

impl NodeError {
    /// Process exit code: 2 for a bad scenario, 1 for runtime failures.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Scenario(_) => 2,
            _ => 1,
        }
    }
}

impl From<BuildError> for NodeError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::Scenario(e) => Self::Scenario(e),
            BuildError::Transport(e) => Self::Transport(e),
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Steps taken (the last state published is this tick).
    pub ticks: u64,
    /// Simulated time reached (s).
    pub sim_time_s: f64,
    /// Wall time of the loop (s).
    pub wall_s: f64,
    /// Real-time factor, sim_time_s / wall_s.
    pub rtf: f64,
    /// The run reached `scenario.ticks()` (false when stopped by a signal).
    pub finished: bool,
    /// Lateness of the paced ticks (zeros at pace max).
    pub lateness: LatenessSummary,
    /// Mean model step cost (µs).
    pub step_cost_mean_us: f64,
    /// Largest model step cost (µs).
    pub step_cost_max_us: f64,
    /// Realtime ticks that used an input older than the tick.
    pub stale_inputs: u64,
    /// Realtime ticks run with the safe force 0 after the command timeout.
    pub command_timeout_ticks: u64,
    /// Samples dropped by our publishers.
    pub dropped: u64,
}

/// Keeps the ports open `sim.linger_ms` after the final status (see [`SimSection::linger_ms`]).
fn linger(sim: &SimSection) {
    std::thread::sleep(Duration::from_millis(sim.linger_ms));
}

/// The loop's publishers: state (+ DAC), status and `/clock`.
struct Outputs {
    model: SimModel,
    status: FanoutPublisher<SimStatus>,
    clock: Option<Ros2Publisher<Clock>>,
    step_ns: u64,
}

impl Outputs {
    fn publish_state(&mut self, k: u64) -> Result<(), TransportError> {
        let stamp = Time::from_tick(k, self.step_ns);
        self.model.publish(k, stamp)?;
        if let Some(clock) = &self.clock {
            clock.offer(&Clock { clock: stamp })?;
        }
        Ok(())
    }

    fn dropped(&self) -> u64 {
        self.model.dropped() + self.status.dropped() + self.clock.as_ref().map_or(0, Ros2Publisher::lost)
    }

    fn publish_status(
        &mut self,
        account: &mut StatusAccount,
        k: u64,
        lateness: &LatenessSummary,
        mut flags: u32,
    ) -> Result<(), TransportError> {
        if account.command_timeout() {
            flags |= STATUS_FLAG_COMMAND_TIMEOUT;
        }
        let dropped = self.dropped();
        let msg = account.status(k, Time::from_tick(k, self.step_ns), lateness, dropped, flags);
        self.status.publish(&msg)
    }
}

/// The input side of the loop per mode (both hold their ports and buffers; boxed, they are built once at start).
enum ModeInputs {
    Lockstep(Box<LockstepInputs>),
    Realtime(Box<RealtimeInputs>),
}

/// Runs the sim node until tick N, a signal (`shutdown`), divergence or a failure. `on_ready`
/// is called once every port is open, just before state 0 is published (the binary prints
/// [`READY_LINE`]).
pub fn run<R: PortOpener + ClockOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    on_ready: impl FnOnce(),
) -> Result<Summary, NodeError> {
    let sim = &scenario.sim;
    let (n, h) = (scenario.ticks(), scenario.step_s());
    let model = SimModel::build(scenario, transports)?;
    let status = transports.publisher::<SimStatus>(SimStatus::TOPIC)?;
    let clock = open_clock(transports)?;
    let mut out = Outputs { model, status, clock, step_ns: scenario.step_ns() };
    let ports = InputPorts::open(InputSet::of(scenario), transports)?;
    let mut inputs = match sim.mode {
        Mode::Lockstep => ModeInputs::Lockstep(Box::new(LockstepInputs::new(
            ports,
            Duration::from_millis(sim.input_timeout_ms),
        ))),
        Mode::Realtime => ModeInputs::Realtime(Box::new(RealtimeInputs::new(
            ports,
            Duration::from_millis(sim.command_timeout_ms),
        ))),
    };
    let status_every = sim.status_every_ticks();
    let paced = sim.mode == Mode::Realtime || sim.pace == Pace::Wall;
    tracing::info!(memory = %model::fractional_memory(scenario), "fracsim-sim fractional memory");
    on_ready();
    // Subscribers that opened before our publishers existed (the recorder) attach on their next
    // receive; until then a full queue cannot block us and drops. Give them that receive.
    std::thread::sleep(Duration::from_millis(SUBSCRIBER_ATTACH_GRACE_MS));

    let mut pacer = if paced {
        let margin = Duration::from_micros(sim.spin_margin_us);
        Some(FixedRateClock::with_rate(SystemClock::new(), sim.rate_hz, margin, sim.overrun_policy)?)
    } else {
        None
    };
    let lateness = |p: &Option<FixedRateClock<SystemClock>>| p.as_ref().map(|c| c.stats().summary());
    let mut account = StatusAccount::new(h);
    let mut k = 0;
    let outcome = (|| -> Result<(), NodeError> {
        if let Some(c) = &mut pacer {
            c.wait();
        }
        out.publish_state(0)?;
        while k < n && !shutdown.requested() {
            let step_inputs = match &mut inputs {
                ModeInputs::Lockstep(li) => {
                    let i = li.wait(k, shutdown)?;
                    if let Some(c) = &mut pacer {
                        c.wait();
                    }
                    match i {
                        Some(i) => i,
                        None => break,
                    }
                }
                ModeInputs::Realtime(ri) => {
                    let now = match &mut pacer {
                        Some(c) => {
                            c.wait();
                            c.clock().now()
                        }
                        None => Duration::ZERO,
                    };
                    let tick = ri.poll(k, now)?;
                    account.record_inputs(tick.stale, tick.command_timeout);
                    tick.inputs
                }
            };
            let t0 = Instant::now();
            out.model.step(&step_inputs).map_err(|source| NodeError::Input { tick: k, source })?;
            account.record_step(t0.elapsed());
            k += 1;
            out.publish_state(k)?;
            if let Some((field, value)) = out.model.out_of_bound(sim.state_bound) {
                return Err(NodeError::Diverged { tick: k, field, value, bound: sim.state_bound });
            }
            // The last tick's status is the final one below (one status per seq).
            if k % status_every == 0 && k != n {
                let late = lateness(&pacer).unwrap_or_default();
                out.publish_status(&mut account, k, &late, 0)?;
            }
        }
        Ok(())
    })();
    let late = lateness(&pacer).unwrap_or_default();
    if let Err(e) = outcome {
        // Every stop gets a final status, so the other nodes and the recorder stop too.
        let flag =
            if matches!(e, NodeError::Diverged { .. }) { STATUS_FLAG_DIVERGED } else { STATUS_FLAG_FAILED };
        // Best effort: the error that stopped the run is the one to report.
        let _ = out.publish_status(&mut account, k, &late, flag);
        linger(sim);
        return Err(e);
    }
    let finished = k == n;
    out.publish_status(&mut account, k, &late, if finished { STATUS_FLAG_FINISHED } else { 0 })?;
    linger(sim);
    Ok(Summary {
        ticks: k,
        sim_time_s: k as f64 * h,
        wall_s: account.wall_s(),
        rtf: account.rtf(),
        finished,
        lateness: late,
        step_cost_mean_us: account.mean_cost_us(),
        step_cost_max_us: account.max_cost_us(),
        stale_inputs: account.stale_inputs(),
        command_timeout_ticks: account.timeout_ticks(),
        dropped: out.dropped(),
    })
}
