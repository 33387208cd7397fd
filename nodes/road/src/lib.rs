//! The road node: publishes the road inputs `RoadInput {u1, u2, du1, du2}` for ticks
//! j = 0..=N (N = `scenario.ticks()`), stamped with the simulation time t_j = j·h.
//!
//! In both modes the road follows the sim's time base, its model state stream: sample j is
//! published once a state with seq ≥ j − `road.lookahead_ticks` has been seen, so every sample
//! is computed from its own tick's time and reaches the sim `lookahead_ticks` ahead of need.
//! Nothing is published before a state arrives — topics are volatile, so samples sent before
//! the sim subscribed would be lost — then up to lookahead at once and one sample per state.
//!
//! - **lockstep**: the run starts at sample 0 (the sim waits for it).
//! - **realtime**: the road starts at the first state it sees (a road started, or restarted,
//!   mid-run picks up at the sim's current tick) and never sends a sample whose tick the sim has
//!   already stepped past (after a stall it skips ahead, counting the samples skipped).
//!
//! With ROS 2 the speed and the profile's amplitude are ROS 2 parameters, changeable while it
//! runs ([`parameters`]): a change applies from the next sample published on.
//!
//! The node stops on SIGINT/SIGTERM/SIGHUP ([`Shutdown`]), on a final [`SimStatus`] (finished,
//! stopped, diverged, failed), or — if no final status comes — once it has published every
//! sample and `sim.input_timeout_ms` has passed without one.
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod parameters;
pub mod profile;

pub use profile::RoadSource;

use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;
use fracsim_msgs::{
    HalfCarState, Message, ParameterChange, QuarterCarState, RoadInput, SimStatus, Time, PARAMETER_NODE_ROAD,
};
use fracsim_scenario::{graph, Mode, ModelKind, Scenario, ScenarioError};
use fracsim_transport::matching::{self, MatchCount};
use fracsim_transport::ports::{FanoutPublisher, MergedSubscriber, PortMessage, PortOpener, Transports};
use fracsim_transport::shutdown::Shutdown;
pub use fracsim_transport::shutdown::{status_stop, StopReason};
use fracsim_transport::{Publisher, Subscriber, TransportError};

use crate::parameters::{RoadChange, RoadClock};

/// Longest the loop blocks waiting for a state before it re-checks status and signals.
pub const POLL_MS: u64 = 5;
/// Real time: the pause between looks at the state stream (µs). The road runs
/// `road.lookahead_ticks` ahead, so it need not wake on every state: a sleep of half a tick
/// instead of a busy poll leaves the CPU to the sim's tick (on a 2-core machine the busy poll
/// cost the sim's deadlines measurably).
pub const REALTIME_POLL_US: u64 = 500;

/// What the road node did.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSummary {
    /// Samples published.
    pub published: u64,
    /// Seq of the last sample published.
    pub last_seq: Option<u64>,
    /// The largest j − last_seen over the published samples (last_seen = −1 before any state);
    /// never above `road.lookahead_ticks`.
    pub max_lead_ticks: i64,
    /// Realtime: samples not sent because the sim had already stepped past their tick.
    pub skipped: u64,
    /// Seq of the first sample published (0 in lockstep; the sim's tick at start in realtime).
    pub first_seq: Option<u64>,
    /// Model states received.
    pub states_seen: u64,
    /// Samples its publisher dropped on the way to slow consumers.
    pub dropped: u64,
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
            Self::Config(_)
            | Self::NotAVehicle { .. }
            | Self::Transport(TransportError::InvalidConfig { .. }) => 2,
            Self::Transport(_) => 1,
        }
    }
}

/// What `fracsim-road --check` does: the road built from `[road]` for the scenario's model
/// ([`RoadSource::from_scenario`]: every profile limit) and the transports' settings and
/// environment, opening nothing.
pub fn check(scenario: &Scenario) -> Result<(), NodeError> {
    RoadSource::from_scenario(scenario)?;
    fracsim_transport::preflight::check_transports(&scenario.transport)?;
    Ok(())
}

/// Runs the road node until it stops (see the crate docs). `on_ready` is called once every port
/// is open (the binary prints `fracsim-road ready` there).
pub fn run<R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    on_ready: impl FnOnce(),
) -> Result<RoadSummary, NodeError> {
    run_with(scenario, transports, shutdown, &crossbeam_channel::never(), on_ready)
}

/// [`run`], taking the changes of the node's ROS 2 parameters from `changes`
/// ([`parameters::parameters`]): each from the next sample published on, recorded as a
/// [`ParameterChange`] of that tick.
pub fn run_with<R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    changes: &Receiver<RoadChange>,
    on_ready: impl FnOnce(),
) -> Result<RoadSummary, NodeError> {
    let source = RoadSource::from_scenario(scenario)?;
    let run = Run { scenario, transports, shutdown, changes };
    fracsim_transport::set_fast_lockstep_wait(scenario.runs_at_max_pace());
    match scenario.sim.model {
        ModelKind::HalfCar => run_for::<HalfCarState, R>(run, source, on_ready),
        ModelKind::QuarterCar => run_for::<QuarterCarState, R>(run, source, on_ready),
        other => Err(NodeError::NotAVehicle { model: other.name() }),
    }
}

/// What a run is given.
struct Run<'a, R: PortOpener> {
    scenario: &'a Scenario,
    transports: &'a Transports<R>,
    shutdown: &'a Shutdown,
    changes: &'a Receiver<RoadChange>,
}

/// The node's ports and progress.
struct RoadNode<'a> {
    road: RoadClock,
    changes: &'a Receiver<RoadChange>,
    /// Where the parameter changes are published (when the graph has parameters).
    changed: Option<FanoutPublisher<ParameterChange>>,
    publisher: FanoutPublisher<RoadInput>,
    status: MergedSubscriber<SimStatus>,
    step_s: f64,
    step_ns: u64,
    last_tick: u64,
    grace: Duration,
    summary: RoadSummary,
}

impl RoadNode<'_> {
    fn publish(&mut self, j: u64) -> Result<(), NodeError> {
        // A sample boundary: changes accepted since the last sample take effect with this one.
        while let Ok(change) = self.changes.try_recv() {
            let stamp = Time::from_tick(j, self.step_ns);
            tracing::info!(tick = j, parameter = %change.name, value = ?change.value, "parameter applied");
            let (name, numbers) = (change.name.clone(), change.value.numbers());
            self.road.take(change.built, j, self.step_s);
            if let Some(changed) = self.changed.as_mut() {
                changed.publish(&ParameterChange::new(PARAMETER_NODE_ROAD, &name, &numbers, stamp, j))?;
            }
        }
        let s = self.road.sample(j, self.step_s);
        let msg = RoadInput {
            stamp: Time::from_tick(j, self.step_ns),
            seq: j,
            u1: s.u1,
            u2: s.u2,
            du1: s.du1,
            du2: s.du2,
        };
        self.publisher.publish(&msg)?;
        self.summary.first_seq.get_or_insert(j);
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

fn run_for<M: PortMessage, R: PortOpener>(
    run: Run<'_, R>,
    source: RoadSource,
    on_ready: impl FnOnce(),
) -> Result<RoadSummary, NodeError> {
    let Run { scenario, transports, shutdown, changes } = run;
    let mut states = transports.fastest_subscriber::<M>(M::TOPIC)?;
    let status = transports.fastest_subscriber::<SimStatus>(SimStatus::TOPIC)?;
    let publisher = transports.publisher::<RoadInput>(RoadInput::TOPIC)?;
    let changed = if graph::has_parameters(scenario) {
        Some(transports.publisher::<ParameterChange>(ParameterChange::TOPIC)?)
    } else {
        None
    };
    let mut node = RoadNode {
        road: RoadClock::new(source, scenario.road.speed_m_s()),
        changes,
        changed,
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
            skipped: 0,
            first_seq: None,
            states_seen: 0,
            dropped: 0,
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
    // Over ROS 2, the first sample must not go out before the sim (and recorder) matched.
    let publishers: [(&str, &dyn MatchCount); 1] = [(RoadInput::TOPIC, &node.publisher)];
    let readers = |topic: &str| graph::ros2_readers(scenario, topic);
    matching::wait_for_readers(&publishers, readers, graph::match_timeout(scenario), &|| {
        shutdown.requested()
    })?;
    let stop = follow(&mut node, &mut states, scenario.road.lookahead_ticks, scenario.sim.mode, shutdown)?;
    node.summary.stop = stop;
    node.summary.dropped = node.publisher.dropped();
    tracing::info!(published = node.summary.published, stop = ?stop, "road node stopped");
    Ok(node.summary)
}

impl RoadSummary {
    /// The report line's counts for the supervisor: samples published, dropped by the
    /// publisher, and not published — skipped as already past, or before the road started —
    /// of the run's `ticks` + 1.
    pub fn report(&self, ticks: u64) -> fracsim_transport::report::NodeReport {
        let before = self.first_seq.unwrap_or(ticks + 1);
        fracsim_transport::report::NodeReport {
            topics: vec![fracsim_transport::report::TopicReport {
                topic: RoadInput::TOPIC.to_string(),
                published: self.published,
                dropped: self.dropped,
                decimated: 0,
                skipped: self.skipped + before,
            }],
        }
    }
}

/// The loop of both modes: j is published while j ≤ last_seen + lookahead, once a state was
/// seen; in real time from the first state seen on, skipping ticks already past.
fn follow<M: Message>(
    node: &mut RoadNode<'_>,
    states: &mut MergedSubscriber<M>,
    lookahead: u64,
    mode: Mode,
    shutdown: &Shutdown,
) -> Result<StopReason, NodeError> {
    let mut last_seen: Option<u64> = None;
    let mut next_j: u64 = 0;
    loop {
        if let Some(seen) = last_seen {
            // Real time: state `seen` is out, so the sim's next step needs road seen + 1; the
            // samples before are past (road 0 only starts step 0). A road that starts late
            // begins there; one that stalled skips ahead, counting what it skipped.
            let from = if seen == 0 { 0 } else { seen + 1 };
            if mode == Mode::Realtime && next_j < from {
                if node.summary.published > 0 {
                    node.summary.skipped += from - next_j;
                }
                next_j = from;
            }
            while next_j <= node.last_tick && next_j <= seen.saturating_add(lookahead) {
                node.publish(next_j)?;
                let lead =
                    i64::try_from(next_j).unwrap_or(i64::MAX) - i64::try_from(seen).unwrap_or(i64::MAX);
                node.summary.max_lead_ticks = node.summary.max_lead_ticks.max(lead);
                next_j += 1;
            }
        }
        if let Some(stop) = node.stop_requested(shutdown)? {
            return Ok(stop);
        }
        if next_j > node.last_tick {
            return node.wait_for_end(shutdown);
        }
        let first = match mode {
            Mode::Lockstep => states.recv_timeout(Duration::from_millis(POLL_MS))?,
            Mode::Realtime => match states.try_recv()? {
                Some(state) => Some(state),
                None => {
                    std::thread::sleep(Duration::from_micros(REALTIME_POLL_US));
                    states.try_recv()?
                }
            },
        };
        if let Some(state) = first {
            node.summary.states_seen += 1;
            let mut seen = state.seq();
            while let Some(state) = states.try_recv()? {
                node.summary.states_seen += 1;
                seen = seen.max(state.seq());
            }
            last_seen = Some(last_seen.map_or(seen, |l| l.max(seen)));
        }
    }
}
