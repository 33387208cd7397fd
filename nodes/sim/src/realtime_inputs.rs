//! Realtime inputs: every tick drains the subscribers and applies, per input, the sample of the
//! tick when it has arrived, else holds the newest earlier one ([`HeldInput`]). The road sample
//! due for step k → k+1 is road k+1 (its start is what step k−1 ended on, road k when it came
//! in time); the command and reference due are those of tick k. After `command_timeout`
//! without any command the forces are 0. Events (lost, resumed, new stream) go to a logger
//! thread through a bounded channel: the tick never blocks on logging, and a full channel drops
//! the event (counted).

use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TrySendError};
use fracsim_dynamics::models::RoadPoint;
use fracsim_msgs::{Command, Message, Reference, RoadInput};
use fracsim_transport::ports::MergedSubscriber;
use fracsim_transport::{Subscriber, TransportError};

use crate::faults::Faults;
use crate::held_input::{HeldInput, InputEvent};
use crate::inputs::{faulted_road, InputPorts, InputSummaries};
use crate::model::StepInputs;

/// Input events queued for the logger thread before new ones are dropped.
pub const EVENT_QUEUE: usize = 64;

/// What one realtime tick found.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RealtimeTick {
    /// The inputs of the step.
    pub inputs: StepInputs,
    /// Some input's own sample had not arrived: an earlier one was held.
    pub held: bool,
    /// No command for `command_timeout`: the forces are 0.
    pub command_timeout: bool,
}

/// A subscriber with the held-input state of its topic.
struct Port<M: Message> {
    sub: MergedSubscriber<M>,
    input: HeldInput<M>,
}

impl<M: Message> Port<M> {
    fn new(sub: MergedSubscriber<M>, lost_after: Duration) -> Self {
        Self { sub, input: HeldInput::new(M::TOPIC, lost_after) }
    }

    fn drain(&mut self, due: u64, now: Duration, events: &mut Events) -> Result<(), TransportError> {
        while let Some(s) = self.sub.try_recv()? {
            self.input.receive(s, due, now, &mut |e| events.send(e));
        }
        Ok(())
    }
}

/// The sending side of the event log.
struct Events {
    tx: Sender<InputEvent>,
    dropped: u64,
}

impl Events {
    fn send(&mut self, e: InputEvent) {
        if let Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) = self.tx.try_send(e) {
            self.dropped += 1;
        }
    }
}

/// Realtime inputs of the sim.
pub struct RealtimeInputs {
    road: Option<Port<RoadInput>>,
    command: Option<Port<Command>>,
    reference: Option<Port<Reference>>,
    road_prev: [RoadPoint; 2],
    command_timeout: Duration,
    events: Events,
    logger: Option<JoinHandle<()>>,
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

impl RealtimeInputs {
    /// Wraps the ports (each input lost after `lost_after` without a sample; forces 0 after
    /// `command_timeout` without a command) and starts the event logger thread.
    pub fn new(ports: InputPorts, lost_after: Duration, command_timeout: Duration) -> Self {
        let (tx, rx) = crossbeam_channel::bounded(EVENT_QUEUE);
        let logger =
            std::thread::Builder::new().name("sim-input-log".into()).spawn(move || log_events(rx)).ok();
        Self {
            road: ports.road.map(|s| Port::new(s, lost_after)),
            command: ports.command.map(|s| Port::new(s, lost_after)),
            reference: ports.reference.map(|s| Port::new(s, lost_after)),
            road_prev: [RoadPoint::default(); 2],
            command_timeout,
            events: Events { tx, dropped: 0 },
            logger,
        }
    }

    /// Drains every subscriber (tick `k` is next) without applying anything: the start-up wait.
    /// Returns whether every input's samples for step 0 → 1 are in (road 0 and 1, command 0,
    /// reference 0).
    pub fn prime(&mut self, now: Duration) -> Result<bool, TransportError> {
        self.drain(0, now)?;
        let road =
            self.road.as_ref().is_none_or(|p| p.input.exact(0).is_some() && p.input.exact(1).is_some());
        let command = self.command.as_ref().is_none_or(|p| p.input.exact(0).is_some());
        let reference = self.reference.as_ref().is_none_or(|p| p.input.exact(0).is_some());
        Ok(road && command && reference)
    }

    fn drain(&mut self, k: u64, now: Duration) -> Result<(), TransportError> {
        let events = &mut self.events;
        if let Some(p) = &mut self.road {
            // Road k + 1 is due at step k; road 0 too, as the start of step 0.
            p.drain(if k == 0 { 0 } else { k + 1 }, now, events)?;
        }
        if let Some(p) = &mut self.command {
            p.drain(k, now, events)?;
        }
        if let Some(p) = &mut self.reference {
            p.drain(k, now, events)?;
        }
        Ok(())
    }

    /// Drains every subscriber and builds the inputs of step k → k+1 at loop time `now`, the
    /// samples picked going through `faults` (the ages and holds counted are the transport's).
    pub fn poll(
        &mut self,
        k: u64,
        now: Duration,
        faults: &mut Faults,
    ) -> Result<RealtimeTick, TransportError> {
        self.drain(k, now)?;
        let mut tick = RealtimeTick::default();
        let events = &mut self.events;
        if let Some(p) = &mut self.command {
            let picked = p.input.pick(k, now, &mut |e| events.send(e));
            tick.held |= picked.held;
            tick.command_timeout = p.input.since_arrival(now) > self.command_timeout;
            if let (false, Some(c)) = (tick.command_timeout, picked.sample) {
                tick.inputs.forces = [c.u1, c.u2];
            }
            // The actuator's limits act on every tick's force, 0 N after a timeout too.
            tick.inputs.forces = faults.command.apply(k, tick.inputs.forces).value;
        }
        if let Some(p) = &mut self.reference {
            let picked = p.input.pick(k, now, &mut |e| events.send(e));
            tick.held |= picked.held;
            tick.inputs.reference = picked.sample.map_or(0.0, |r| r.r);
        }
        if let Some(p) = &mut self.road {
            if k == 0 {
                if let Some(first) = p.input.exact(0) {
                    self.road_prev = faulted_road(faults, 0, &first).0;
                }
            }
            let picked = p.input.pick(k + 1, now, &mut |e| events.send(e));
            tick.held |= picked.held;
            let end = picked.sample.map_or(self.road_prev, |s| faulted_road(faults, k + 1, &s).0);
            tick.inputs.road_start = self.road_prev;
            tick.inputs.road_end = end;
            self.road_prev = end;
        }
        Ok(tick)
    }

    /// Per-input accounting so far.
    pub fn summaries(&self) -> InputSummaries {
        InputSummaries {
            road: self.road.as_ref().map(|p| p.input.summary()).unwrap_or_default(),
            command: self.command.as_ref().map(|p| p.input.summary()).unwrap_or_default(),
            reference: self.reference.as_ref().map(|p| p.input.summary()).unwrap_or_default(),
        }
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

impl Drop for RealtimeInputs {
    fn drop(&mut self) {
        self.close_log();
    }
}
