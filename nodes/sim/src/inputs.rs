//! Inputs of the sim node: road samples, commands and the MSD's reference, read tick by tick
//! (lockstep) or held from the newest sample (realtime).

use std::time::{Duration, Instant};

use fracsim_dynamics::models::RoadPoint;
use fracsim_msgs::{Command, Message, Reference, RoadInput};
use fracsim_scenario::{ModelKind, NodeKind, Scenario};
use fracsim_transport::lockstep::LockstepInput;
use fracsim_transport::ports::{MergedSubscriber, PortOpener, Transports};
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Subscriber, TransportError};

use crate::model::{road_points, StepInputs};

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
    road: Option<MergedSubscriber<RoadInput>>,
    command: Option<MergedSubscriber<Command>>,
    reference: Option<MergedSubscriber<Reference>>,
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

/// Lockstep: every tick waits for its own samples.
pub struct LockstepInputs {
    road: Option<LockstepInput<RoadInput, MergedSubscriber<RoadInput>>>,
    command: Option<LockstepInput<Command, MergedSubscriber<Command>>>,
    reference: Option<LockstepInput<Reference, MergedSubscriber<Reference>>>,
    timeout: Duration,
    road_prev: [RoadPoint; 2],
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
        }
    }

    /// Inputs of step k → k+1: Command k (and Reference k), RoadInput k+1 (and RoadInput 0
    /// before k = 0). A missing sample is a [`TransportError::Timeout`] naming topic and tick;
    /// `None` when `shutdown` was requested while waiting.
    pub fn wait(&mut self, k: u64, shutdown: &Shutdown) -> Result<Option<StepInputs>, TransportError> {
        let mut inputs = StepInputs::default();
        let timeout = self.timeout;
        if let Some(c) = &mut self.command {
            let Some(cmd) = wait_sliced(c, k, timeout, shutdown)? else { return Ok(None) };
            inputs.forces = [cmd.u1, cmd.u2];
        }
        if let Some(r) = &mut self.reference {
            let Some(reference) = wait_sliced(r, k, timeout, shutdown)? else { return Ok(None) };
            inputs.reference = reference.r;
        }
        if let Some(road) = &mut self.road {
            if k == 0 {
                let Some(first) = wait_sliced(road, 0, timeout, shutdown)? else { return Ok(None) };
                self.road_prev = road_points(&first);
            }
            let Some(next) = wait_sliced(road, k + 1, timeout, shutdown)? else { return Ok(None) };
            let end = road_points(&next);
            inputs.road_start = self.road_prev;
            inputs.road_end = end;
            self.road_prev = end;
        }
        Ok(Some(inputs))
    }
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

/// Road samples kept for lookup by seq in realtime mode (the road node may run ahead).
pub const ROAD_HISTORY: usize = 64;

/// What one realtime tick found.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RealtimeTick {
    /// The inputs of the step.
    pub inputs: StepInputs,
    /// Some input's newest sample is older than the tick (or none has arrived yet).
    pub stale: bool,
    /// No command for `command_timeout`: the forces are 0.
    pub command_timeout: bool,
}

/// Realtime: inputs are drained every tick and held from their newest sample.
pub struct RealtimeInputs {
    ports: InputPorts,
    road_history: [Option<RoadInput>; ROAD_HISTORY],
    road_newest: Option<RoadInput>,
    road_prev: [RoadPoint; 2],
    command: Option<Command>,
    command_at: Option<Duration>,
    reference: Option<Reference>,
    command_timeout: Duration,
}

impl RealtimeInputs {
    /// Wraps the ports; after `command_timeout` without a command the forces go to 0.
    pub fn new(ports: InputPorts, command_timeout: Duration) -> Self {
        Self {
            ports,
            road_history: [None; ROAD_HISTORY],
            road_newest: None,
            road_prev: [RoadPoint::default(); 2],
            command: None,
            command_at: None,
            reference: None,
            command_timeout,
        }
    }

    /// Drains every subscriber and builds the inputs of step k → k+1 at time `now` (on the
    /// loop's clock, whose epoch is the start of the run).
    pub fn poll(&mut self, k: u64, now: Duration) -> Result<RealtimeTick, TransportError> {
        let mut stale = false;
        if let Some(sub) = &mut self.ports.road {
            while let Some(s) = sub.try_recv()? {
                self.road_history[(s.seq % ROAD_HISTORY as u64) as usize] = Some(s);
                if self.road_newest.is_none_or(|n| s.seq >= n.seq) {
                    self.road_newest = Some(s);
                }
            }
            stale |= self.road_newest.is_none_or(|n| n.seq < k);
        }
        if let Some(sub) = &mut self.ports.command {
            while let Some(c) = sub.try_recv()? {
                self.command = Some(c);
                self.command_at = Some(now);
            }
            stale |= self.command.is_none_or(|c| c.seq < k);
        }
        if let Some(sub) = &mut self.ports.reference {
            while let Some(r) = sub.try_recv()? {
                self.reference = Some(r);
            }
            stale |= self.reference.is_none_or(|r| r.seq < k);
        }
        let mut tick = RealtimeTick { stale, ..RealtimeTick::default() };
        if self.ports.command.is_some() {
            let since = now.saturating_sub(self.command_at.unwrap_or(Duration::ZERO));
            tick.command_timeout = since > self.command_timeout;
            if let (false, Some(c)) = (tick.command_timeout, self.command) {
                tick.inputs.forces = [c.u1, c.u2];
            }
        }
        tick.inputs.reference = self.reference.map_or(0.0, |r| r.r);
        if self.ports.road.is_some() {
            let end = self.road_at(k + 1).or(self.road_newest).map(|s| road_points(&s));
            let start = self.road_at(k).map(|s| road_points(&s)).unwrap_or(self.road_prev);
            let end = end.unwrap_or(start);
            tick.inputs.road_start = start;
            tick.inputs.road_end = end;
            self.road_prev = end;
        }
        Ok(tick)
    }

    fn road_at(&self, seq: u64) -> Option<RoadInput> {
        self.road_history[(seq % ROAD_HISTORY as u64) as usize].filter(|s| s.seq == seq)
    }
}
