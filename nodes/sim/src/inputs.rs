//! The sim's inputs — road samples, commands and the MSD's reference — through one pipeline in
//! both modes. Each input is an [`InputPort`]: its subscriber and its samples kept by the tick
//! they are for ([`HeldInput`], which also holds the input's account). Every tick, each input's
//! sample for the tick is picked, goes through the faults ([`Faults`]), and what the plant got
//! is recorded: its *age* — the tick minus the seq of the sample its values came from (0: the
//! tick's own sample) — and whether it was *held* (age ≠ 0: the tick's own sample had not
//! arrived, or a fault held an earlier one). The modes differ only in the policy
//! ([`InputPolicy`]): lockstep waits for each tick's own sample, so only faults age it; real
//! time applies what has arrived and holds the newest earlier sample otherwise.
//!
//! Step k → k+1 applies Command k and Reference k, and the road from the end point of the step
//! before (road 0 for step 0) to road k+1. Input events (lost, resumed, a new stream) go to a
//! logger thread through a bounded channel: the tick never blocks on logging, and a full channel
//! drops the event (counted).

use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TrySendError};
use fracsim_dynamics::models::RoadPoint;
use fracsim_msgs::{Command, Message, Reference, RoadInput};
use fracsim_scenario::{Mode, ModelKind, NodeKind, Scenario};
use fracsim_transport::clock::MonotonicClock;
use fracsim_transport::ports::{MergedSubscriber, PortMessage, PortOpener, Transports};
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Subscriber, TransportError};

use crate::faults::Faults;
use crate::held_input::{HeldInput, InputEvent};
use crate::input_account::InputSummary;
use crate::model::StepInputs;

/// Input events queued for the logger thread before new ones are dropped.
pub const EVENT_QUEUE: usize = 64;
/// Lockstep waits look at the shutdown flag this often (ms).
pub const SHUTDOWN_POLL_MS: u64 = 50;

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

impl InputSummaries {
    /// The input whose own sample was missing at the most ticks, with that count (`None`
    /// when none was ever missing).
    pub fn most_missing(&self) -> Option<(&'static str, u64)> {
        [(RoadInput::TOPIC, self.road), (Command::TOPIC, self.command), (Reference::TOPIC, self.reference)]
            .into_iter()
            .map(|(topic, s)| (topic, s.missing))
            .filter(|(_, n)| *n > 0)
            .max_by_key(|(_, n)| *n)
    }

    /// Whether some input went silent at some point.
    pub fn any_lost(&self) -> bool {
        self.road.lost + self.command.lost + self.reference.lost > 0
    }
}

/// How the inputs of a tick are taken: the only difference between the modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputPolicy {
    /// Lockstep: every tick waits for its own samples, at most `timeout` each.
    Wait {
        /// How long one tick's sample may take.
        timeout: Duration,
    },
    /// Real time: what has arrived is applied, the newest earlier sample held otherwise; an
    /// input silent for `lost_after` is lost; no command for `command_timeout` means 0 N.
    Hold {
        /// `sim.input_lost_ms`.
        lost_after: Duration,
        /// `sim.command_timeout_ms`.
        command_timeout: Duration,
    },
}

impl InputPolicy {
    /// The policy of `scenario`'s mode.
    pub fn of(scenario: &Scenario) -> Self {
        let sim = &scenario.sim;
        match sim.mode {
            Mode::Lockstep => Self::Wait { timeout: Duration::from_millis(sim.input_timeout_ms) },
            Mode::Realtime => Self::Hold {
                lost_after: Duration::from_millis(sim.input_lost_ms),
                command_timeout: Duration::from_millis(sim.command_timeout_ms),
            },
        }
    }

    fn lost_after(self) -> Option<Duration> {
        match self {
            Self::Wait { .. } => None,
            Self::Hold { lost_after, .. } => Some(lost_after),
        }
    }
}

/// What the inputs of one step are.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TickInputs {
    /// The values the plant gets.
    pub step: StepInputs,
    /// Some input's values are not its own sample of the tick (held).
    pub held: bool,
    /// Real time: no command for `sim.command_timeout_ms`, so the forces are 0 N.
    pub command_timeout: bool,
}

/// The sending side of the event log.
struct EventLog {
    tx: Sender<InputEvent>,
    dropped: u64,
}

impl EventLog {
    fn send(&mut self, e: InputEvent) {
        if let Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) = self.tx.try_send(e) {
            self.dropped += 1;
        }
    }
}

fn log_events(rx: Receiver<InputEvent>) {
    for e in rx {
        match e {
            InputEvent::Lost { topic, tick, last_seq } => tracing::warn!(
                topic,
                tick,
                ?last_seq,
                "input lost: no sample within sim.input_lost_ms; holding the last one"
            ),
            InputEvent::Resumed { topic, tick, seq } => {
                tracing::warn!(topic, tick, seq, "input resumed");
            }
            InputEvent::NewStream { topic, tick, from, to } => tracing::warn!(
                topic,
                tick,
                from,
                to,
                "input seq jumped back: a new stream; its samples are applied only at the ticks they name"
            ),
        }
    }
}

/// One input: its subscriber and its samples by tick, with their account.
pub struct InputPort<M: Message> {
    sub: MergedSubscriber<M>,
    samples: HeldInput<M>,
}

impl<M: PortMessage> InputPort<M> {
    /// The port of `M`'s topic, when the graph has it (`wanted`).
    fn open<R: PortOpener>(
        wanted: bool,
        transports: &Transports<R>,
        policy: InputPolicy,
    ) -> Result<Option<Self>, TransportError> {
        if !wanted {
            return Ok(None);
        }
        let sub = transports.fastest_subscriber(M::TOPIC)?;
        Ok(Some(Self { sub, samples: HeldInput::new(M::TOPIC, policy.lost_after()) }))
    }
}

impl<M: Message> InputPort<M> {
    /// Takes every sample received so far, while tick `due` is the next to apply.
    fn drain(&mut self, due: u64, now: Duration, events: &mut EventLog) -> Result<(), TransportError> {
        while let Some(s) = self.sub.try_recv()? {
            self.samples.receive(s, due, now, &mut |e| events.send(e));
        }
        Ok(())
    }

    /// Receives until the sample of `due` is in: `false` if `shutdown` came first, a
    /// [`TransportError::Timeout`] naming the topic and tick after `timeout`.
    fn wait(
        &mut self,
        due: u64,
        timeout: Duration,
        clock: &dyn MonotonicClock,
        shutdown: &Shutdown,
        events: &mut EventLog,
    ) -> Result<bool, TransportError> {
        let start = clock.now();
        let slice = Duration::from_millis(SHUTDOWN_POLL_MS);
        loop {
            if self.samples.exact(due).is_some() {
                return Ok(true);
            }
            let now = clock.now();
            let waited = now.saturating_sub(start);
            if waited >= timeout {
                let timeout_ms = u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX);
                return Err(TransportError::Timeout { topic: M::TOPIC.to_string(), tick: due, timeout_ms });
            }
            match self.sub.recv_timeout((timeout - waited).min(slice))? {
                Some(s) => self.samples.receive(s, due, now, &mut |e| events.send(e)),
                None if shutdown.requested() => return Ok(false),
                None => {}
            }
        }
    }

    /// Whether the sample of `seq` has arrived.
    fn has(&self, seq: u64) -> bool {
        self.samples.exact(seq).is_some()
    }
}

/// Every input of the sim with its faults and the policy of the mode.
pub struct Inputs {
    road: Option<InputPort<RoadInput>>,
    command: Option<InputPort<Command>>,
    reference: Option<InputPort<Reference>>,
    policy: InputPolicy,
    faults: Faults,
    road_prev: [RoadPoint; 2],
    events: EventLog,
    logger: Option<JoinHandle<()>>,
}

impl Inputs {
    /// Opens a subscriber (over the transport between the nodes) for each input of
    /// `scenario`'s graph: the road with the road node, the command with the controller, the
    /// reference with the MSD's controller; starts the event logger.
    pub fn open<R: PortOpener>(
        scenario: &Scenario,
        transports: &Transports<R>,
    ) -> Result<Self, TransportError> {
        let policy = InputPolicy::of(scenario);
        let nodes = scenario.nodes();
        let controlled = nodes.contains(&NodeKind::Controller);
        let road = InputPort::open(nodes.contains(&NodeKind::Road), transports, policy)?;
        let command = InputPort::open(controlled, transports, policy)?;
        let msd = scenario.sim.model == ModelKind::Msd;
        let reference = InputPort::open(controlled && msd, transports, policy)?;
        let (tx, rx) = crossbeam_channel::bounded(EVENT_QUEUE);
        let logger =
            std::thread::Builder::new().name("sim-input-log".into()).spawn(move || log_events(rx)).ok();
        Ok(Self {
            road,
            command,
            reference,
            policy,
            faults: Faults::of(scenario),
            road_prev: [RoadPoint::default(); 2],
            events: EventLog { tx, dropped: 0 },
            logger,
        })
    }

    /// Whether the inputs are held rather than waited for (real time).
    pub fn policy_holds(&self) -> bool {
        matches!(self.policy, InputPolicy::Hold { .. })
    }

    /// The faults acting on the inputs.
    pub fn faults(&self) -> &Faults {
        &self.faults
    }

    /// Takes what has arrived (at loop time `now`, before step 0) and says which inputs step 0
    /// still lacks: road 0 and 1, command 0, reference 0. Empty: the run can start.
    pub fn missing_for_start(&mut self, now: Duration) -> Result<Vec<&'static str>, TransportError> {
        let events = &mut self.events;
        let mut missing = Vec::new();
        if let Some(p) = &mut self.road {
            p.drain(0, now, events)?;
            if !(p.has(0) && p.has(1)) {
                missing.push(RoadInput::TOPIC);
            }
        }
        if let Some(p) = &mut self.command {
            p.drain(0, now, events)?;
            if !p.has(0) {
                missing.push(Command::TOPIC);
            }
        }
        if let Some(p) = &mut self.reference {
            p.drain(0, now, events)?;
            if !p.has(0) {
                missing.push(Reference::TOPIC);
            }
        }
        Ok(missing)
    }

    /// The inputs of step k → k+1 at loop time `clock.now()`: in lockstep once each has come
    /// (`None` when `shutdown` ended the wait; a [`TransportError::Timeout`] after
    /// `sim.input_timeout_ms`), in real time as they are.
    pub fn for_step(
        &mut self,
        k: u64,
        clock: &dyn MonotonicClock,
        shutdown: &Shutdown,
    ) -> Result<Option<TickInputs>, TransportError> {
        if !self.receive(k, clock, shutdown)? {
            return Ok(None);
        }
        let now = clock.now();
        let mut tick = TickInputs::default();
        let (faults, events) = (&mut self.faults, &mut self.events);
        if let Some(p) = &mut self.command {
            let picked = p.samples.pick(k, now, &mut |e| events.send(e));
            if let InputPolicy::Hold { command_timeout, .. } = self.policy {
                tick.command_timeout = p.samples.since_arrival(now) > command_timeout;
            }
            let raw = match picked.sample {
                Some(c) if !tick.command_timeout => [c.u1, c.u2],
                _ => [0.0; 2],
            };
            // The actuator's limits act on every tick's force, 0 N after a timeout too.
            let applied = faults.command.apply(k, picked.sample.map(|c| c.seq), raw);
            tick.step.forces = applied.value;
            tick.held |= record(&mut p.samples, applied.age);
        }
        if let Some(p) = &mut self.reference {
            let picked = p.samples.pick(k, now, &mut |e| events.send(e));
            tick.step.reference = picked.sample.map_or(0.0, |r| r.r);
            tick.held |= record(&mut p.samples, picked.age);
        }
        if let Some(p) = &mut self.road {
            if k == 0 {
                if let Some(first) = p.samples.exact(0) {
                    self.road_prev = faulted_road(faults, 0, &first).0;
                }
            }
            let picked = p.samples.pick(k + 1, now, &mut |e| events.send(e));
            let (end, age) = match picked.sample {
                Some(s) => faulted_road(faults, k + 1, &s),
                None => (self.road_prev, picked.age),
            };
            tick.step.road_start = self.road_prev;
            tick.step.road_end = end;
            self.road_prev = end;
            tick.held |= record(&mut p.samples, age);
        }
        Ok(Some(tick))
    }

    /// Takes the samples step k needs: in lockstep waits for each (false: shutdown), in real
    /// time takes what has arrived.
    fn receive(
        &mut self,
        k: u64,
        clock: &dyn MonotonicClock,
        shutdown: &Shutdown,
    ) -> Result<bool, TransportError> {
        let events = &mut self.events;
        // Road k + 1 is due at step k; road 0 too, as the start of step 0.
        let road_due = if k == 0 { 0 } else { k + 1 };
        match self.policy {
            InputPolicy::Wait { timeout } => {
                let mut got = true;
                if let Some(p) = &mut self.command {
                    got = got && p.wait(k, timeout, clock, shutdown, events)?;
                }
                if let Some(p) = &mut self.reference {
                    got = got && p.wait(k, timeout, clock, shutdown, events)?;
                }
                if let Some(p) = &mut self.road {
                    if k == 0 {
                        got = got && p.wait(0, timeout, clock, shutdown, events)?;
                    }
                    got = got && p.wait(k + 1, timeout, clock, shutdown, events)?;
                }
                Ok(got)
            }
            InputPolicy::Hold { .. } => {
                let now = clock.now();
                if let Some(p) = &mut self.road {
                    p.drain(road_due, now, events)?;
                }
                if let Some(p) = &mut self.command {
                    p.drain(k, now, events)?;
                }
                if let Some(p) = &mut self.reference {
                    p.drain(k, now, events)?;
                }
                Ok(true)
            }
        }
    }

    /// Per-input accounting so far.
    pub fn summaries(&self) -> InputSummaries {
        InputSummaries {
            road: self.road.as_ref().map(|p| p.samples.summary()).unwrap_or_default(),
            command: self.command.as_ref().map(|p| p.samples.summary()).unwrap_or_default(),
            reference: self.reference.as_ref().map(|p| p.samples.summary()).unwrap_or_default(),
        }
    }

    /// The input whose own sample was missing at the most ticks so far, with that count
    /// (cheap: for the held budget, every tick).
    pub fn most_missing(&self) -> (&'static str, u64) {
        let counts = [
            self.road.as_ref().map(|p| (RoadInput::TOPIC, p.samples.missing())),
            self.command.as_ref().map(|p| (Command::TOPIC, p.samples.missing())),
            self.reference.as_ref().map(|p| (Reference::TOPIC, p.samples.missing())),
        ];
        counts.into_iter().flatten().max_by_key(|(_, n)| *n).unwrap_or(("", 0))
    }

    /// Input events the logger could not take (its queue was full).
    pub fn events_dropped(&self) -> u64 {
        self.events.dropped
    }

    /// Stops the logger thread once it has logged what is queued.
    pub fn close_log(&mut self) {
        let (tx, _) = crossbeam_channel::bounded(0);
        drop(std::mem::replace(&mut self.events.tx, tx));
        if let Some(handle) = self.logger.take() {
            let _ = handle.join();
        }
    }
}

impl Drop for Inputs {
    fn drop(&mut self) {
        self.close_log();
    }
}

/// Records an applied age on `samples`' account; returns whether it was held (age ≠ 0).
fn record<M: Message>(samples: &mut HeldInput<M>, age: i64) -> bool {
    let held = age != 0;
    samples.record_applied(age, held);
    held
}

/// The road points the plant gets at `tick` from `sample` after the faults, with their age.
pub fn faulted_road(faults: &mut Faults, tick: u64, sample: &RoadInput) -> ([RoadPoint; 2], i64) {
    let raw = [sample.u1, sample.du1, sample.u2, sample.du2];
    let a = faults.road.apply(tick, Some(sample.seq), raw);
    let [u1, du1, u2, du2] = a.value;
    ([RoadPoint { u: u1, du: du1 }, RoadPoint { u: u2, du: du2 }], a.age)
}
