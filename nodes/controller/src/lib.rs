//! The controller node (issue 5): designs its gains at start-up from the scenario's model
//! ([`design::design`]), logs K and N̄, then for every model state k it receives publishes
//! `Reference k` (r(t_k) from [`reference::ReferenceGenerator`]) and `Command k` (the feedback law
//! on state k), both stamped with the state's stamp and seq.
//!
//! Answering each state as it comes puts the controller on the sim's time base in both modes: a
//! controller started (or restarted) mid-run answers the states it sees, and the sim applies
//! Command k at its tick k.
//!
//! With ROS 2 the gain design (poles, LQR weights, PID gains) is a set of ROS 2 parameters,
//! changeable while it runs ([`parameters`]): a change applies from the next state answered on.
//!
//! It stops on SIGINT/SIGTERM/SIGHUP ([`Shutdown`]), on the sim's final [`SimStatus`] (finished,
//! stopped, diverged, failed: [`status_stop`]), or — if no final status comes —
//! `sim.input_timeout_ms` after it answered the last state N.
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod design;
pub mod parameters;
pub mod plant;
pub mod reference;

pub use design::{design, ControlLaw, Gains};
pub use plant::PlantState;
pub use reference::ReferenceGenerator;

use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;
use fracsim_dynamics::control::ControlError;
use fracsim_msgs::{
    Command, HalfCarState, Message, MsdState, ParameterChange, QuarterCarState, Reference, SimStatus,
    PARAMETER_NODE_CONTROLLER,
};
use fracsim_scenario::{graph, ControllerMode, ModelKind, Scenario, ScenarioError};
use fracsim_transport::matching::{self, MatchCount};
use fracsim_transport::ports::{FanoutPublisher, PortOpener, Transports};
use fracsim_transport::realtime_knobs;
use fracsim_transport::shutdown::Shutdown;
pub use fracsim_transport::shutdown::{status_stop, StopReason};
use fracsim_transport::{Publisher, Subscriber, TransportError};

use crate::parameters::LawChange;

/// Longest the loop blocks waiting for a state before it re-checks status and signals.
pub const POLL_MS: u64 = 5;

/// What the controller node did, with the gains it designed.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSummary {
    /// The configured mode.
    pub mode: ControllerMode,
    /// State-feedback K, row by row (empty for the other laws).
    pub k: Vec<Vec<f64>>,
    /// State-feedback N̄, one per input (empty for the other laws).
    pub n_bar: Vec<f64>,
    /// Closed-loop poles (re, im) of the state-feedback design (empty for the other laws).
    pub closed_loop_poles: Vec<(f64, f64)>,
    /// Commands published.
    pub commands: u64,
    /// Seq of the last state answered.
    pub last_seq: Option<u64>,
    /// States ignored because their seq was not newer than the last one answered.
    pub stale_states: u64,
    /// Why the node stopped.
    pub stop: StopReason,
}

/// What can make the controller node fail.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The scenario or the gain design is invalid; the message names section, field and value.
    #[error("{0}")]
    Config(#[from] ScenarioError),
    /// The law could not compute a command (non-finite state or reference).
    #[error("[controller] tick {tick}: {source}")]
    Law {
        /// The state's seq.
        tick: u64,
        /// What failed.
        source: ControlError,
    },
    /// A port failed.
    #[error("controller: {0}")]
    Transport(#[from] TransportError),
}

impl NodeError {
    /// Process exit code: 2 for configuration and design errors, 1 for runtime failures.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Config(_) | Self::Transport(TransportError::InvalidConfig { .. }) => 2,
            Self::Law { .. } | Self::Transport(_) => 1,
        }
    }
}

/// A summary holding the designed gains, before any command.
fn summary_of(scenario: &Scenario, law: &ControlLaw) -> ControllerSummary {
    let (k, n_bar, closed_loop_poles) = match law.gains() {
        Some(g) => (
            g.k.row_iter().map(|row| row.iter().copied().collect()).collect(),
            g.n_bar.clone(),
            g.closed_loop_poles.iter().map(|p| (p.re, p.im)).collect(),
        ),
        None => (Vec::new(), Vec::new(), Vec::new()),
    };
    ControllerSummary {
        mode: scenario.controller.mode,
        k,
        n_bar,
        closed_loop_poles,
        commands: 0,
        last_seq: None,
        stale_states: 0,
        stop: StopReason::Completed,
    }
}

/// What `fracsim-controller --check` does: the gain design ([`design()`]) and the transports'
/// settings and environment, opening nothing.
pub fn check(scenario: &Scenario) -> Result<(), NodeError> {
    design(scenario)?;
    fracsim_transport::preflight::check_transports(&scenario.transport)?;
    Ok(())
}

/// Runs the controller node until it stops (see the crate docs). The gains are designed before
/// any port is opened, so a bad design fails fast with [`NodeError::Config`]. `on_ready` is
/// called once every port is open (the binary prints `fracsim-controller ready` there).
pub fn run<R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    on_ready: impl FnOnce(),
) -> Result<ControllerSummary, NodeError> {
    run_with(scenario, transports, shutdown, &crossbeam_channel::never(), on_ready)
}

/// [`run`], taking the gain changes of the node's ROS 2 parameters from `changes`
/// ([`parameters::parameters`]): each is used from the next state answered on, and published
/// as a [`ParameterChange`] of that tick.
pub fn run_with<R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    changes: &Receiver<LawChange>,
    on_ready: impl FnOnce(),
) -> Result<ControllerSummary, NodeError> {
    let law = design(scenario)?;
    fracsim_transport::set_fast_lockstep_wait(scenario.runs_at_max_pace());
    let summary = summary_of(scenario, &law);
    tracing::info!(
        model = scenario.sim.model.name(),
        mode = ?scenario.controller.mode,
        method = law.gains().map_or("-", |g| g.method),
        K = ?summary.k,
        N_bar = ?summary.n_bar,
        closed_loop_poles = ?summary.closed_loop_poles,
        "controller gains"
    );
    let node = Loop {
        scenario,
        law,
        reference: ReferenceGenerator::new(&scenario.controller.reference),
        summary,
        changes,
        changed: None,
    };
    match scenario.sim.model {
        ModelKind::Msd => node.run::<MsdState, R>(transports, shutdown, on_ready),
        ModelKind::QuarterCar => node.run::<QuarterCarState, R>(transports, shutdown, on_ready),
        ModelKind::HalfCar => node.run::<HalfCarState, R>(transports, shutdown, on_ready),
        other => Err(NodeError::Config(ScenarioError::invalid(
            "controller",
            "mode",
            format!("{:?}", scenario.controller.mode),
            format!("model {} has no actuator input", other.name()),
        ))),
    }
}

/// The running node.
struct Loop<'a> {
    scenario: &'a Scenario,
    law: ControlLaw,
    reference: ReferenceGenerator,
    summary: ControllerSummary,
    changes: &'a Receiver<LawChange>,
    /// Where the changes are published (when the graph has parameters).
    changed: Option<FanoutPublisher<ParameterChange>>,
}

impl Loop<'_> {
    /// Publishes Reference k and Command k for state k; `false` for a stale state (not newer
    /// than the last one answered), which is counted and skipped.
    fn answer<M: PlantState>(
        &mut self,
        state: &M,
        references: &mut FanoutPublisher<Reference>,
        commands: &mut FanoutPublisher<Command>,
    ) -> Result<bool, NodeError> {
        if self.summary.last_seq.is_some_and(|last| state.seq() <= last) {
            self.summary.stale_states += 1;
            return Ok(false);
        }
        let (stamp, seq) = (state.stamp(), state.seq());
        // A tick boundary: changes accepted since the last state take effect with this one.
        let mut took = false;
        while let Ok(change) = self.changes.try_recv() {
            self.take(change, stamp, seq)?;
            took = true;
        }
        if took {
            self.publish_gains(stamp, seq)?;
        }
        let r = self.reference.at(stamp);
        let u = self
            .law
            .command(state.state_vector().as_slice(), r)
            .map_err(|source| NodeError::Law { tick: seq, source })?;
        references.publish(&Reference { stamp, seq, r })?;
        commands.publish(&Command { stamp, seq, u1: u[0], u2: u[1] })?;
        self.summary.commands += 1;
        self.summary.last_seq = Some(seq);
        Ok(true)
    }

    /// Uses `change`'s law from tick `seq` on and publishes what changed.
    fn take(&mut self, change: LawChange, stamp: fracsim_msgs::Time, seq: u64) -> Result<(), NodeError> {
        tracing::info!(tick = seq, parameter = %change.name, value = ?change.value, "parameter applied");
        self.law.adopt(change.built);
        let Some(changed) = self.changed.as_mut() else { return Ok(()) };
        let numbers = change.value.numbers();
        changed.publish(&ParameterChange::new(
            PARAMETER_NODE_CONTROLLER,
            &change.name,
            &numbers,
            stamp,
            seq,
        ))?;
        Ok(())
    }

    /// Publishes the state-feedback K in effect from tick `seq` (`gains`, row by row), once per
    /// tick that took changes.
    fn publish_gains(&mut self, stamp: fracsim_msgs::Time, seq: u64) -> Result<(), NodeError> {
        let (Some(changed), Some(g)) = (self.changed.as_mut(), self.law.gains()) else { return Ok(()) };
        let k: Vec<f64> = g.k.row_iter().flat_map(|row| row.iter().copied().collect::<Vec<_>>()).collect();
        changed.publish(&ParameterChange::new(PARAMETER_NODE_CONTROLLER, "gains", &k, stamp, seq))?;
        Ok(())
    }

    fn run<M: PlantState, R: PortOpener>(
        mut self,
        transports: &Transports<R>,
        shutdown: &Shutdown,
        on_ready: impl FnOnce(),
    ) -> Result<ControllerSummary, NodeError> {
        // The measured state when `[faults.state]` spoils what the sensors report.
        let mut states = transports.fastest_subscriber::<M>(graph::controller_state_topic(self.scenario))?;
        let mut status = transports.fastest_subscriber::<SimStatus>(SimStatus::TOPIC)?;
        let mut references = transports.publisher::<Reference>(Reference::TOPIC)?;
        let mut commands = transports.publisher::<Command>(Command::TOPIC)?;
        if graph::has_parameters(self.scenario) {
            self.changed = Some(transports.publisher::<ParameterChange>(ParameterChange::TOPIC)?);
        }
        on_ready();
        // Over ROS 2, the first command must not go out before the sim (and recorder) matched.
        let publishers: [(&str, &dyn MatchCount); 2] =
            [(Reference::TOPIC, &references), (Command::TOPIC, &commands)];
        let readers = |topic: &str| graph::ros2_readers(self.scenario, topic);
        let timeout = graph::match_timeout(self.scenario);
        matching::wait_for_readers(&publishers, readers, timeout, &|| shutdown.requested())?;
        // On this thread, once every other thread of ours exists (they must not inherit it).
        if graph::pins_the_loop(self.scenario) {
            if let Some((_, cpu)) = realtime_knobs::loop_cpus() {
                match realtime_knobs::pin(&[cpu]) {
                    Ok(()) => {
                        tracing::info!("closed loop at pace max: controller thread pinned to CPU {cpu}")
                    }
                    Err(e) => tracing::warn!("closed loop at pace max: controller thread not pinned: {e}"),
                }
            }
        }
        let last_tick = self.scenario.ticks();
        let grace = Duration::from_millis(self.scenario.sim.input_timeout_ms);
        // Real time: a state comes every tick, and the answer is due before the next; the
        // wait spins a tenth of a tick and sleeps a quarter tick at most between polls, with
        // the timer slack of a loop (at 10 kHz: 10 µs, 25 µs).
        let realtime = self.scenario.sim.mode == fracsim_scenario::Mode::Realtime;
        let tick = Duration::from_secs_f64(self.scenario.step_s());
        let spin = (tick / 10).min(Duration::from_micros(fracsim_transport::RECV_SPIN_US));
        let max_sleep = (tick / 4).min(Duration::from_micros(fracsim_transport::RECV_MAX_SLEEP_US));
        if realtime {
            if let Err(e) = realtime_knobs::tight_timer_slack() {
                tracing::warn!("controller loop keeps the default timer slack: {e}");
            }
            let priority = self.scenario.controller.priority;
            if priority > 0 {
                match realtime_knobs::fifo_knob("controller.priority", priority) {
                    Ok(applied) => tracing::info!("real-time knob: {applied}"),
                    Err(warning) => tracing::warn!("{warning}"),
                }
            }
        }
        let mut finished_at: Option<Instant> = None;
        let stop = loop {
            if shutdown.requested() {
                break StopReason::Signal;
            }
            let mut stop = None;
            while let Some(st) = status.try_recv()? {
                stop = stop.or(status_stop(&st));
            }
            if let Some(stop) = stop {
                // The final status can overtake the last states: answer what is queued, so the
                // recording (and a deterministic rerun) always holds the same commands.
                while let Some(state) = states.try_recv()? {
                    self.answer(&state, &mut references, &mut commands)?;
                }
                break stop;
            }
            if finished_at.is_some_and(|t| t.elapsed() >= grace) {
                break StopReason::Completed;
            }
            let wait = Duration::from_millis(POLL_MS);
            let next = if realtime {
                fracsim_transport::poll_paced(wait, spin, max_sleep, || states.try_recv())?
            } else {
                states.recv_timeout(wait)?
            };
            let Some(state) = next else { continue };
            if self.answer(&state, &mut references, &mut commands)? && state.seq() >= last_tick {
                finished_at.get_or_insert_with(Instant::now);
            }
        };
        self.summary.stop = stop;
        // The last command must not die queued with the process (ROS 2's DDS thread).
        let linger = Duration::from_millis(self.scenario.sim.linger_ms);
        if !(references.flush(linger) & commands.linger(linger)) {
            tracing::warn!(linger_ms = self.scenario.sim.linger_ms, "ROS 2 samples still queued at exit");
        }
        tracing::info!(commands = self.summary.commands, stop = ?stop, "controller stopped");
        Ok(self.summary)
    }
}
