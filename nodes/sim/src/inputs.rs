//! Inputs of the sim node: road samples, commands and the MSD's reference. Lockstep reads them
//! tick by tick (here); realtime holds what is late ([`crate::realtime_inputs`]). Both account
//! per input for the status ([`InputSummaries`]).

use std::time::{Duration, Instant};

use fracsim_dynamics::models::RoadPoint;
use fracsim_msgs::{Command, Message, Reference, RoadInput};
use fracsim_scenario::{ModelKind, NodeKind, Scenario};
use fracsim_transport::lockstep::LockstepInput;
use fracsim_transport::ports::{MergedSubscriber, PortOpener, Transports};
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::TransportError;

use crate::faults::Faults;
use crate::input_account::{InputAccount, InputSummary};
use crate::model::{road_points, StepInputs};

/// The accounting of every input (zeros for an input the graph does not have).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct InputSummaries {
    /// `/fracsim/road`.
    pub road: InputSummary,
    /// `/fracsim/command`.
    pub command: InputSummary,
    /// `/fracsim/reference`.
    pub reference: InputSummary,
}

/// Which inputs the scenario's graph provides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputSet {
    /// The road node runs (vehicle models).
    pub road: bool,
    /// The controller node runs.
    pub command: bool,
    /// The controller also publishes the reference (MSD).
    pub reference: bool,
}

impl InputSet {
    /// The inputs of `scenario`'s graph.
    pub fn of(scenario: &Scenario) -> Self {
        let nodes = scenario.nodes();
        let command = nodes.contains(&NodeKind::Controller);
        Self {
            road: nodes.contains(&NodeKind::Road),
            command,
            reference: command && scenario.sim.model == ModelKind::Msd,
        }
    }
}

/// The subscribers of the inputs in use (node-to-node: the fastest transport).
pub struct InputPorts {
    /// Road samples (vehicle models).
    pub road: Option<MergedSubscriber<RoadInput>>,
    /// Commands (with a controller).
    pub command: Option<MergedSubscriber<Command>>,
    /// References (MSD with a controller).
    pub reference: Option<MergedSubscriber<Reference>>,
}

impl InputPorts {
    /// Opens a subscriber for each input of `set`.
    pub fn open<R: PortOpener>(set: InputSet, transports: &Transports<R>) -> Result<Self, TransportError> {
        Ok(Self {
            road: set.road.then(|| transports.fastest_subscriber(RoadInput::TOPIC)).transpose()?,
            command: set.command.then(|| transports.fastest_subscriber(Command::TOPIC)).transpose()?,
            reference: set.reference.then(|| transports.fastest_subscriber(Reference::TOPIC)).transpose()?,
        })
    }
}

/// Lockstep: every tick waits for its own samples (so every age is 0).
pub struct LockstepInputs {
    road: Option<LockstepInput<RoadInput, MergedSubscriber<RoadInput>>>,
    command: Option<LockstepInput<Command, MergedSubscriber<Command>>>,
    reference: Option<LockstepInput<Reference, MergedSubscriber<Reference>>>,
    timeout: Duration,
    road_prev: [RoadPoint; 2],
    accounts: [InputAccount; 3],
    /// Whether the last step applied an earlier sample on some input (a fault held it).
    held: bool,
}

impl LockstepInputs {
    /// Wraps the ports; each wait fails after `timeout`.
    pub fn new(ports: InputPorts, timeout: Duration) -> Self {
        Self {
            road: ports.road.map(|s| LockstepInput::new(RoadInput::TOPIC, s)),
            command: ports.command.map(|s| LockstepInput::new(Command::TOPIC, s)),
            reference: ports.reference.map(|s| LockstepInput::new(Reference::TOPIC, s)),
            timeout,
            road_prev: [RoadPoint::default(); 2],
            accounts: [InputAccount::new(), InputAccount::new(), InputAccount::new()],
            held: false,
        }
    }

    /// Whether the last step applied an earlier sample on some input (injected faults).
    pub fn held(&self) -> bool {
        self.held
    }

    /// Per-input accounting so far.
    pub fn summaries(&self) -> InputSummaries {
        let [road, command, reference] = &self.accounts;
        InputSummaries { road: road.summary(), command: command.summary(), reference: reference.summary() }
    }

    /// Inputs of step k → k+1: Command k (and Reference k), RoadInput k+1 (and RoadInput 0
    /// before k = 0), through `faults`. A missing sample is a [`TransportError::Timeout`]
    /// naming topic and tick; `None` when `shutdown` was requested while waiting.
    pub fn wait(
        &mut self,
        k: u64,
        shutdown: &Shutdown,
        faults: &mut Faults,
    ) -> Result<Option<StepInputs>, TransportError> {
        let mut inputs = StepInputs::default();
        let timeout = self.timeout;
        self.held = false;
        if let Some(c) = &mut self.command {
            let Some(cmd) = wait_sliced(c, k, timeout, shutdown)? else { return Ok(None) };
            let applied = faults.command.apply(k, [cmd.u1, cmd.u2]);
            inputs.forces = applied.value;
            self.accounts[1].record(applied.age, applied.age > 0);
            self.held |= applied.age > 0;
        }
        if let Some(r) = &mut self.reference {
            let Some(reference) = wait_sliced(r, k, timeout, shutdown)? else { return Ok(None) };
            inputs.reference = reference.r;
            self.accounts[2].record(0, false);
        }
        if let Some(road) = &mut self.road {
            if k == 0 {
                let Some(first) = wait_sliced(road, 0, timeout, shutdown)? else { return Ok(None) };
                self.road_prev = faulted_road(faults, 0, &first).0;
            }
            let Some(next) = wait_sliced(road, k + 1, timeout, shutdown)? else { return Ok(None) };
            let (end, age) = faulted_road(faults, k + 1, &next);
            inputs.road_start = self.road_prev;
            inputs.road_end = end;
            self.road_prev = end;
            self.accounts[0].record(age, age > 0);
            self.held |= age > 0;
        }
        Ok(Some(inputs))
    }
}

/// The road points the plant gets at `tick` from `sample` after the faults, with their age.
pub fn faulted_road(faults: &mut Faults, tick: u64, sample: &RoadInput) -> ([RoadPoint; 2], i64) {
    let [front, rear] = road_points(sample);
    let a = faults.road.apply(tick, [front.u, front.du, rear.u, rear.du]);
    let [u1, du1, u2, du2] = a.value;
    ([RoadPoint { u: u1, du: du1 }, RoadPoint { u: u2, du: du2 }], a.age)
}

/// Lockstep waits look at the shutdown flag this often (ms).
pub const SHUTDOWN_POLL_MS: u64 = 50;

/// Waits for the sample of `tick` in slices of [`SHUTDOWN_POLL_MS`], so a signal ends the wait
/// (`None`); the timeout error names the whole `timeout`.
fn wait_sliced<M: Message>(
    input: &mut LockstepInput<M, MergedSubscriber<M>>,
    tick: u64,
    timeout: Duration,
    shutdown: &Shutdown,
) -> Result<Option<M>, TransportError> {
    let start = Instant::now();
    let slice = Duration::from_millis(SHUTDOWN_POLL_MS);
    loop {
        let left = timeout.saturating_sub(start.elapsed());
        match input.wait_for(tick, left.min(slice)) {
            Ok(msg) => return Ok(Some(msg)),
            Err(TransportError::Timeout { .. }) if !left.is_zero() && left > slice => {
                if shutdown.requested() {
                    return Ok(None);
                }
            }
            Err(TransportError::Timeout { topic, tick, .. }) => {
                let timeout_ms = u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX);
                return Err(TransportError::Timeout { topic, tick, timeout_ms });
            }
            Err(e) => return Err(e),
        }
    }
}
