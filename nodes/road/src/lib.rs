//! The road node (issue 5): publishes the road inputs `RoadInput {u1, u2, du1, du2}` for ticks
//! j = 0..=N (N = `scenario.ticks()`), stamped with the simulation time t_j = j·h.
//!
//! - **lockstep**: sample j is published only while j ≤ last_seen + `road.lookahead_ticks`,
//!   where last_seen is the newest model state seq received. Nothing is published before the
//!   sim's state 0 arrives — topics are volatile, so samples sent before the sim subscribed would
//!   be lost and the sim would wait for road 0 forever — then 0..=lookahead at once and one sample
//!   per state the sim publishes.
//! - **realtime**: one sample per tick of the node's own [`FixedRateClock`] at `sim.rate_hz`
//!   (j = tick index; with the `skip` overrun policy skipped ticks are not published).
//!
//! The node stops on SIGINT/SIGTERM ([`Shutdown`]), on a [`SimStatus`] with
//! [`STATUS_FLAG_FINISHED`] or [`STATUS_FLAG_DIVERGED`], or — if no final status comes — once it
//! has published every sample and `sim.input_timeout_ms` has passed without one.
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod profile;

pub use profile::RoadSource;

use std::time::{Duration, Instant};

use fracsim_msgs::{HalfCarState, Message, QuarterCarState, RoadInput, SimStatus, Time};
use fracsim_scenario::{Mode, ModelKind, Scenario, ScenarioError};
use fracsim_transport::clock::{FixedRateClock, SystemClock};
use fracsim_transport::ports::{FanoutPublisher, MergedSubscriber, PortOpener, Transports};
use fracsim_transport::shutdown::Shutdown;
pub use fracsim_transport::shutdown::{status_stop, StopReason};
use fracsim_transport::{Publisher, Subscriber, TransportError};

/// Longest the lockstep loop blocks waiting for a state before it re-checks status and signals.
pub const POLL_MS: u64 = 5;

/// What the road node did.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSummary {
    /// Samples published.
    pub published: u64,
    /// Seq of the last sample published.
    pub last_seq: Option<u64>,
    /// Lockstep: the largest j − last_seen over the published samples (last_seen = −1 before
    /// any state); never above `road.lookahead_ticks`. 0 in realtime mode.
    pub max_lead_ticks: i64,
    /// Model states received.
    pub states_seen: u64,
    /// Why the node stopped.
    pub stop: StopReason,
}

/// What can make the road node fail.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The scenario (or a road setting) is invalid; the message names section, field and value.
    #[error("{0}")]
    Config(#[from] ScenarioError),
    /// The scenario's model has no road input.
    #[error("[sim] model = {model}: the road node needs a vehicle model (half_car or quarter_car)")]
    NotAVehicle {
        /// The configured model.
        model: &'static str,
    },
    /// A port failed.
    #[error("road: {0}")]
    Transport(#[from] TransportError),
}

impl NodeError {
    /// Process exit code: 2 for configuration errors, 1 for runtime failures.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Config(_) | Self::NotAVehicle { .. } => 2,
            Self::Transport(_) => 1,
        }
    }
}

/// Runs the road node until it stops (see the crate docs). `on_ready` is called once every port
/// is open (the binary prints `fracsim-road ready` there).
pub fn run<R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    on_ready: impl FnOnce(),
) -> Result<RoadSummary, NodeError> {
    let source = RoadSource::from_scenario(scenario)?;
    match scenario.sim.model {
        ModelKind::HalfCar => run_for::<HalfCarState, R>(scenario, transports, shutdown, source, on_ready),
        ModelKind::QuarterCar => {
            run_for::<QuarterCarState, R>(scenario, transports, shutdown, source, on_ready)
        }
        other => Err(NodeError::NotAVehicle { model: other.name() }),
    }
}

/// The node's ports and progress.
struct RoadNode {
    source: RoadSource,
    publisher: FanoutPublisher<RoadInput>,
    status: MergedSubscriber<SimStatus>,
    step_s: f64,
    step_ns: u64,
    last_tick: u64,
    grace: Duration,
    summary: RoadSummary,
}

impl RoadNode {
    fn publish(&mut self, j: u64) -> Result<(), NodeError> {
        let s = self.source.sample(j, self.step_s);
        let msg = RoadInput {
            stamp: Time::from_tick(j, self.step_ns),
            seq: j,
            u1: s.u1,
            u2: s.u2,
            du1: s.du1,
            du2: s.du2,
        };
        self.publisher.publish(&msg)?;
        self.summary.published += 1;
        self.summary.last_seq = Some(j);
        Ok(())
    }

    /// A stop requested by a signal or a final status.
    fn stop_requested(&mut self, shutdown: &Shutdown) -> Result<Option<StopReason>, NodeError> {
        if shutdown.requested() {
            return Ok(Some(StopReason::Signal));
        }
        while let Some(st) = self.status.try_recv()? {
            if let Some(stop) = status_stop(&st) {
                return Ok(Some(stop));
            }
        }
        Ok(None)
    }

    /// After the last sample: waits for the final status (or a signal) at most `grace`.
    fn wait_for_end(&mut self, shutdown: &Shutdown) -> Result<StopReason, NodeError> {
        let start = Instant::now();
        loop {
            if let Some(stop) = self.stop_requested(shutdown)? {
                return Ok(stop);
            }
            if start.elapsed() >= self.grace {
                return Ok(StopReason::Completed);
            }
            if let Some(st) = self.status.recv_timeout(Duration::from_millis(POLL_MS))? {
                if let Some(stop) = status_stop(&st) {
                    return Ok(stop);
                }
            }
        }
    }
}

fn run_for<M: Message, R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    source: RoadSource,
    on_ready: impl FnOnce(),
) -> Result<RoadSummary, NodeError> {
    let mut states = transports.fastest_subscriber::<M>(M::TOPIC)?;
    let status = transports.fastest_subscriber::<SimStatus>(SimStatus::TOPIC)?;
    let publisher = transports.publisher::<RoadInput>(RoadInput::TOPIC)?;
    let mut node = RoadNode {
        source,
        publisher,
        status,
        step_s: scenario.step_s(),
        step_ns: scenario.step_ns(),
        last_tick: scenario.ticks(),
        grace: Duration::from_millis(scenario.sim.input_timeout_ms),
        summary: RoadSummary {
            published: 0,
            last_seq: None,
            max_lead_ticks: 0,
            states_seen: 0,
            stop: StopReason::Completed,
        },
    };
    tracing::info!(
        model = scenario.sim.model.name(),
        profile = ?scenario.road.profile,
        speed_kmh = scenario.road.speed_kmh,
        mode = ?scenario.sim.mode,
        ticks = node.last_tick,
        "road node ready"
    );
    on_ready();
    let stop = match scenario.sim.mode {
        Mode::Lockstep => lockstep(&mut node, &mut states, scenario.road.lookahead_ticks, shutdown)?,
        Mode::Realtime => realtime(&mut node, scenario, shutdown)?,
    };
    node.summary.stop = stop;
    tracing::info!(published = node.summary.published, stop = ?stop, "road node stopped");
    Ok(node.summary)
}

/// The lockstep loop: j is published while j ≤ last_seen + lookahead, once a state was seen.
fn lockstep<M: Message>(
    node: &mut RoadNode,
    states: &mut MergedSubscriber<M>,
    lookahead: u64,
    shutdown: &Shutdown,
) -> Result<StopReason, NodeError> {
    let lookahead = i64::try_from(lookahead).unwrap_or(i64::MAX);
    let mut last_seen: i64 = -1;
    let mut next_j: u64 = 0;
    let mut lead = i64::MIN;
    loop {
        while next_j <= node.last_tick {
            let j = i64::try_from(next_j).unwrap_or(i64::MAX);
            if last_seen < 0 || j > last_seen.saturating_add(lookahead) {
                break;
            }
            node.publish(next_j)?;
            lead = lead.max(j - last_seen);
            next_j += 1;
        }
        node.summary.max_lead_ticks = lead.max(0);
        if let Some(stop) = node.stop_requested(shutdown)? {
            return Ok(stop);
        }
        if next_j > node.last_tick {
            return node.wait_for_end(shutdown);
        }
        if let Some(state) = states.recv_timeout(Duration::from_millis(POLL_MS))? {
            node.summary.states_seen += 1;
            last_seen = last_seen.max(i64::try_from(state.seq()).unwrap_or(i64::MAX));
            while let Some(state) = states.try_recv()? {
                node.summary.states_seen += 1;
                last_seen = last_seen.max(i64::try_from(state.seq()).unwrap_or(i64::MAX));
            }
        }
    }
}

/// The realtime loop: one sample per tick of the node's own clock.
fn realtime(node: &mut RoadNode, scenario: &Scenario, shutdown: &Shutdown) -> Result<StopReason, NodeError> {
    let mut clock = FixedRateClock::with_rate(
        SystemClock::new(),
        scenario.sim.rate_hz,
        Duration::from_micros(scenario.sim.spin_margin_us),
        scenario.sim.overrun_policy,
    )?;
    loop {
        let tick = clock.wait();
        if tick.index > node.last_tick {
            break;
        }
        node.publish(tick.index)?;
        if let Some(stop) = node.stop_requested(shutdown)? {
            return Ok(stop);
        }
    }
    let stats = clock.stats().summary();
    tracing::info!(?stats, "road clock");
    node.wait_for_end(shutdown)
}
