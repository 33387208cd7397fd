//! fracsim sim node: integrates the scenario's model one tick at a time and publishes its state
//! (every transport), `/clock` (ROS 2) and `SimStatus`; lockstep or realtime (DESIGN §3).
//!
//! Tick k ↔ stamp `Time::from_tick(k, step_ns)`, seq k. State 0 is published first; step
//! k → k+1 then uses Command k (+ Reference k for the MSD) and RoadInput k, k+1, and state k+1
//! is published. Every other node works on this time base: the controller answers state k with
//! Command k, the road node publishes sample j once it has seen state j − lookahead. In real time
//! the sim applies each input's sample of its tick when it has arrived and holds the newest
//! earlier one otherwise, counting per input (ages, held ticks, late samples, losses:
//! [`realtime_inputs`]); its deadline grid starts once tick 0's inputs are in.
//!
//! After tick N (`scenario.ticks()`) a final status with `STATUS_FLAG_FINISHED`; a run stopped
//! early ends with `STATUS_FLAG_STOPPED` (a signal), `STATUS_FLAG_DIVERGED` or
//! `STATUS_FLAG_FAILED`, so the other nodes and the recorder stop with it.
//! The loop allocates nothing and never blocks on DDS (ROS 2 ports are fed through bounded
//! queues by their own threads) or logging (input events go to a logger thread).
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod budget;
pub mod faults;
pub mod held_input;
pub mod input_account;
pub mod inputs;
pub mod measured;
pub mod model;
pub mod status;
pub mod tick_loop;

use std::fmt;
use std::time::Duration;

use fracsim_dynamics::ParamError;
use fracsim_scenario::{graph, Scenario, ScenarioError};
use fracsim_transport::clock::{LatenessSummary, SystemClock};
use fracsim_transport::config::{TransportConfig, TransportKind};
use fracsim_transport::ports::{PortOpener, Transports};
use fracsim_transport::preflight;
use fracsim_transport::realtime_knobs::{self, KnobError, RealtimeKnobs};
use fracsim_transport::ros2::ClockOpener;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::TransportError;

pub use crate::inputs::InputSummaries;
use crate::model::BuildError;
pub use crate::tick_loop::SimLoop;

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
    /// A real-time knob asked for what this machine lacks (exit code 2).
    #[error("[sim] {0}")]
    Knob(#[from] KnobError),
    /// Tick 0's inputs did not all come within `sim.start_timeout_ms` (exit code 1).
    #[error(
        "no {missing} sample for tick 0 within sim.start_timeout_ms = {waited_ms}: the run did not \
         start (is the node that publishes it running, with this run's transport.namespace and \
         transport.iceoryx2.file_prefix?)"
    )]
    StartTimeout {
        /// The inputs that did not come, by topic.
        missing: String,
        /// How long the sim waited (ms).
        waited_ms: u64,
    },
    /// The run broke its budget of missed deadlines or held inputs under `sim.overload =
    /// "fail"` (exit code 1).
    #[error(transparent)]
    Budget(#[from] budget::Breach),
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
            Self::Scenario(_) | Self::Knob(_) | Self::Transport(TransportError::InvalidConfig { .. }) => 2,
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

/// How a run ended, as the final status says it (and the binary prints it on stdout, before
/// the status goes out: `fracsim-sim final: ...`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FinalStatus {
    /// The last tick was reached.
    Finished {
        /// The last tick.
        tick: u64,
    },
    /// A signal stopped the run before its last tick: incomplete.
    Stopped {
        /// The tick reached.
        tick: u64,
        /// The last tick of the scenario.
        of: u64,
        /// The signal (SIGINT 2, SIGTERM 15, SIGHUP 1), if one.
        signal: Option<i32>,
    },
    /// The divergence guard stopped the run.
    Diverged {
        /// The tick reached.
        tick: u64,
    },
    /// An error stopped the run.
    Failed {
        /// The tick reached.
        tick: u64,
    },
}

impl FinalStatus {
    /// The process exit code that goes with it when no error is reported: 0 when finished,
    /// 128 + the signal (1 without one) when stopped early.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Finished { .. } => 0,
            Self::Stopped { signal: Some(s), .. } => u8::try_from(128 + s).unwrap_or(1),
            _ => 1,
        }
    }
}

impl fmt::Display for FinalStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Finished { tick } => write!(f, "finished at tick {tick}"),
            Self::Stopped { tick, of, signal: Some(s) } => {
                write!(f, "stopped by signal {s} at tick {tick} of {of}: run incomplete")
            }
            Self::Stopped { tick, of, signal: None } => {
                write!(f, "stopped at tick {tick} of {of}: run incomplete")
            }
            Self::Diverged { tick } => write!(f, "diverged at tick {tick}"),
            Self::Failed { tick } => write!(f, "failed at tick {tick}"),
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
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
    /// What the final status said.
    pub final_status: FinalStatus,
    /// Lateness of the paced ticks (zeros at pace max).
    pub lateness: LatenessSummary,
    /// Mean model step cost (µs).
    pub step_cost_mean_us: f64,
    /// Largest model step cost (µs).
    pub step_cost_max_us: f64,
    /// Realtime ticks at which some input's own sample had not arrived (held).
    pub stale_inputs: u64,
    /// Realtime ticks run with the safe force 0 after the command timeout.
    pub command_timeout_ticks: u64,
    /// Per-input ages, held ticks, late samples, losses.
    pub inputs: InputSummaries,
    /// Samples dropped by our publishers.
    pub dropped: u64,
    /// The publishers that dropped samples: (topic, count), `/clock` included.
    pub dropped_by_topic: Vec<(&'static str, u64)>,
    /// What the injected faults (`[faults]`) did.
    pub faults: faults::FaultTotals,
    /// The first breach of the run's budget under `sim.overload = "count"` (the run went on).
    pub breach: Option<budget::Breach>,
    /// Per publisher: published, dropped, decimated (the report line for the supervisor).
    pub report: fracsim_transport::report::NodeReport,
}

/// Logs what a run did (`fracsim-sim done`: ticks, real-time factor, lateness, input ages,
/// drops), the publishers that dropped samples, per topic, and the faults injected.
pub fn log_summary(summary: &Summary) {
    let i = &summary.inputs;
    tracing::info!(
        ticks = summary.ticks,
        finished = summary.finished,
        rtf = summary.rtf,
        overruns = summary.lateness.overruns,
        lateness_p99_us = summary.lateness.p99_us,
        step_cost_mean_us = summary.step_cost_mean_us,
        held_ticks = summary.stale_inputs,
        road = %format_args!("age p50/p99/max {}/{}/{}, held {}, lost {}", i.road.age_p50, i.road.age_p99, i.road.age_max, i.road.held, i.road.lost),
        command = %format_args!("age p50/p99/max {}/{}/{}, held {}, lost {}", i.command.age_p50, i.command.age_p99, i.command.age_max, i.command.held, i.command.lost),
        dropped = summary.dropped,
        "fracsim-sim done"
    );
    if !summary.dropped_by_topic.is_empty() {
        let list: Vec<String> = summary.dropped_by_topic.iter().map(|(t, n)| format!("{t} {n}")).collect();
        tracing::warn!(dropped = %list.join(", "), "samples dropped by the sim's publishers, per topic");
    }
    let decimated: Vec<String> = summary
        .report
        .topics
        .iter()
        .filter(|t| t.decimated > 0)
        .map(|t| format!("{} {} of {}", t.topic, t.decimated, t.published))
        .collect();
    if !decimated.is_empty() {
        tracing::info!(
            decimated = %decimated.join(", "),
            "ROS 2 mirror decimated to transport.ros2.mirror_rate_hz (the recording has every sample)"
        );
    }
    if let Some(b) = &summary.breach {
        tracing::warn!("{b} (sim.overload = \"count\": the run went on; its statuses are flagged)");
    }
    let f = summary.faults;
    if f.any() {
        tracing::info!(road = ?f.road, command = ?f.command, state = ?f.state, "faults injected");
    }
}

/// The real-time knobs of the scenario's `[sim]` section.
pub fn knobs_of(scenario: &Scenario) -> RealtimeKnobs {
    RealtimeKnobs {
        cpu_affinity: scenario.sim.cpu_affinity.clone(),
        priority: scenario.sim.priority,
        lock_memory: scenario.sim.lock_memory,
    }
}

/// What `fracsim-sim --check` does: everything [`run`] checks before its first tick — the
/// real-time knobs against this machine, the transports' settings and environment, the model
/// and operator built, the inputs and the clock set up — on in-process ports, so nothing is
/// opened outside this process.
pub fn check(scenario: &Scenario) -> Result<(), NodeError> {
    realtime_knobs::check(&knobs_of(scenario))?;
    preflight::check_transports(&scenario.transport)?;
    let in_process =
        TransportConfig { transports: vec![TransportKind::Crossbeam], ..scenario.transport.clone() };
    let transports = Transports::open(NODE_NAME, &in_process, None)?;
    SimLoop::open(scenario, &transports, SystemClock::new()).map(drop)
}

/// Runs the sim node until tick N, a signal (`shutdown`), divergence or a failure. `on_ready`
/// is called once every port is open, just before state 0 is published (the binary prints
/// [`READY_LINE`]); `on_final` just before the final status goes out, with what the
/// publishers did (the binary prints both for its supervisor).
pub fn run<R: PortOpener + ClockOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    on_ready: impl FnOnce(),
    on_final: impl FnOnce(&FinalStatus, &fracsim_transport::report::NodeReport),
) -> Result<Summary, NodeError> {
    let mut knobs = knobs_of(scenario);
    // A CPU this machine lacks is refused before any port opens.
    realtime_knobs::check(&knobs)?;
    if graph::pins_the_loop(scenario) {
        if let Some((cpu, _)) = realtime_knobs::loop_cpus() {
            knobs.cpu_affinity = vec![cpu];
        }
    }
    let mut sim = SimLoop::open(scenario, transports, SystemClock::new())?;
    fracsim_transport::set_fast_lockstep_wait(scenario.runs_at_max_pace());
    tracing::info!(memory = %model::fractional_memory(scenario), "fracsim-sim fractional memory");
    // On the tick thread, once every other thread of ours exists (they must not inherit it).
    let report = realtime_knobs::apply(&knobs)?;
    for line in &report.applied {
        tracing::info!("real-time knob: {line}");
    }
    for line in &report.warnings {
        tracing::warn!("{line}");
    }
    // A paced loop sleeps until shortly before each deadline: its sleeps must end on time.
    if scenario.sim.mode == fracsim_scenario::Mode::Realtime
        || scenario.sim.pace == fracsim_scenario::Pace::Wall
    {
        if let Err(e) = realtime_knobs::tight_timer_slack() {
            tracing::warn!("tick thread keeps the default timer slack: {e}");
        }
    }
    on_ready();
    // Subscribers that opened before our publishers existed (the recorder) attach on their next
    // receive; until then a full queue cannot block us and drops. Give them that receive.
    std::thread::sleep(Duration::from_millis(SUBSCRIBER_ATTACH_GRACE_MS));
    let outcome = (|| -> Result<(), NodeError> {
        let waited = sim.wait_for_subscribers(scenario, shutdown)?;
        if !waited.is_zero() {
            tracing::info!(waited_ms = waited.as_millis() as u64, "ROS 2 subscribers of the graph matched");
        }
        if !sim.start(shutdown)? {
            return Ok(());
        }
        while !sim.done() && !shutdown.requested() {
            if !sim.tick(shutdown)? {
                break;
            }
        }
        Ok(())
    })();
    sim.finish(outcome, shutdown.signal(), Duration::from_millis(scenario.sim.linger_ms), on_final)
}
