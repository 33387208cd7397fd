//! The sim's tick loop, one tick at a time: open the ports, start (state 0, then in real time
//! the wait for tick 0's inputs and the epoch of the deadline grid), tick, finish with the final
//! status. Generic over the clock so tests can run it on [`fracsim_transport::clock::MockClock`].

use std::time::{Duration, Instant};

use fracsim_msgs::{
    Clock, FaultStatus, Message, SimStatus, Time, CLOCK_TOPIC, STATUS_FLAG_COMMAND_TIMEOUT,
    STATUS_FLAG_DIVERGED, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED, STATUS_FLAG_INPUT_HELD,
    STATUS_FLAG_INPUT_LOST, STATUS_FLAG_STOPPED,
};
use fracsim_scenario::{graph, Mode, Pace, Scenario};
use fracsim_transport::clock::{FixedRateClock, LatenessSummary, MonotonicClock};
use fracsim_transport::matching;
use fracsim_transport::ports::{FanoutPublisher, PortOpener, Transports};
use fracsim_transport::ros2::{open_clock, ClockOpener, Ros2Publisher};
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Publisher, TransportError};

use crate::faults::Faults;
use crate::inputs::{InputPorts, InputSet, InputSummaries, LockstepInputs};
use crate::model::SimModel;
use crate::realtime_inputs::RealtimeInputs;
use crate::status::{PublisherDrops, SimPort, StatusAccount};
use crate::{FinalStatus, NodeError, Summary};

/// Pause between polls of the real-time start-up wait for tick 0's inputs (µs).
pub const START_POLL_US: u64 = 100;

/// The loop's publishers: state (+ DAC), status (+ fault counts) and `/clock`.
struct Outputs {
    model: SimModel,
    status: FanoutPublisher<SimStatus>,
    /// With `[faults]` set: what they did, beside each status.
    faults: Option<FanoutPublisher<FaultStatus>>,
    clock: Option<Ros2Publisher<Clock>>,
    step_ns: u64,
    /// `/clock` goes out every this many ticks (`sim.max_pace_clock_rate_hz` at pace max)...
    clock_every: u64,
    /// ... and at this last tick.
    last_tick: u64,
}

impl Outputs {
    fn publish_state(&mut self, k: u64) -> Result<(), TransportError> {
        let stamp = Time::from_tick(k, self.step_ns);
        self.model.publish(k, stamp)?;
        if let Some(clock) = &self.clock {
            if k.is_multiple_of(self.clock_every) || k == self.last_tick {
                clock.offer(&Clock { clock: stamp })?;
            }
        }
        Ok(())
    }

    /// Calls `f(port, topic, dropped)` for every publisher of the loop, without allocating.
    fn each_dropped(&self, f: &mut dyn FnMut(SimPort, &'static str, u64)) {
        self.model.each_dropped(f);
        f(SimPort::Status, SimStatus::TOPIC, self.status.dropped());
        if let Some(p) = &self.faults {
            f(SimPort::FaultStatus, FaultStatus::TOPIC, p.dropped());
        }
        if let Some(c) = &self.clock {
            f(SimPort::Clock, CLOCK_TOPIC, c.lost());
        }
    }

    /// Samples dropped so far, per publisher of the loop.
    fn drops(&self) -> PublisherDrops {
        let mut drops = PublisherDrops::default();
        self.each_dropped(&mut |port, _, n| drops.add(port, n));
        drops
    }

    /// The publishers that dropped samples, with their counts (for the summary).
    fn dropped_by_topic(&self) -> Vec<(&'static str, u64)> {
        let mut by_topic = Vec::new();
        self.each_dropped(&mut |_, topic, n| {
            if n > 0 {
                by_topic.push((topic, n));
            }
        });
        by_topic
    }
}

/// The input side per mode (boxed: built once at start).
enum ModeInputs {
    Lockstep(Box<LockstepInputs>),
    Realtime(Box<RealtimeInputs>),
}

impl ModeInputs {
    fn summaries(&self) -> InputSummaries {
        match self {
            Self::Lockstep(l) => l.summaries(),
            Self::Realtime(r) => r.summaries(),
        }
    }
}

/// A sim run in progress.
pub struct SimLoop<C: MonotonicClock> {
    out: Outputs,
    inputs: ModeInputs,
    faults: Faults,
    pacer: Option<FixedRateClock<C>>,
    account: StatusAccount,
    k: u64,
    n: u64,
    step_s: f64,
    status_every: u64,
    state_bound: f64,
    start_wait: Duration,
}

impl<C: MonotonicClock> SimLoop<C> {
    /// Builds the model and opens every port; `clock` paces real time and lockstep at wall
    /// pace (unused at pace max).
    pub fn open<R: PortOpener + ClockOpener>(
        scenario: &Scenario,
        transports: &Transports<R>,
        clock: C,
    ) -> Result<Self, NodeError> {
        let sim = &scenario.sim;
        let model = SimModel::build(scenario, transports)?;
        let status = transports.publisher::<SimStatus>(SimStatus::TOPIC)?;
        let ros_clock = open_clock(transports)?;
        let faults = scenario
            .faults
            .any()
            .then(|| transports.publisher::<FaultStatus>(FaultStatus::TOPIC))
            .transpose()?;
        let out = Outputs {
            model,
            status,
            faults,
            clock: ros_clock,
            step_ns: scenario.step_ns(),
            clock_every: sim.clock_every_ticks(),
            last_tick: scenario.ticks(),
        };
        let ports = InputPorts::open(InputSet::of(scenario), transports)?;
        let inputs = match sim.mode {
            Mode::Lockstep => ModeInputs::Lockstep(Box::new(LockstepInputs::new(
                ports,
                Duration::from_millis(sim.input_timeout_ms),
            ))),
            Mode::Realtime => ModeInputs::Realtime(Box::new(RealtimeInputs::new(
                ports,
                Duration::from_millis(sim.input_lost_ms),
                Duration::from_millis(sim.command_timeout_ms),
            ))),
        };
        let paced = sim.mode == Mode::Realtime || sim.pace == Pace::Wall;
        let pacer = if paced {
            let margin = Duration::from_micros(sim.spin_margin_us);
            Some(FixedRateClock::with_rate(clock, sim.rate_hz, margin, sim.overrun_policy)?)
        } else {
            None
        };
        Ok(Self {
            out,
            inputs,
            faults: Faults::of(scenario),
            pacer,
            account: StatusAccount::new(scenario.step_s()),
            k: 0,
            n: scenario.ticks(),
            step_s: scenario.step_s(),
            status_every: sim.status_every_ticks(),
            state_bound: sim.state_bound,
            start_wait: Duration::from_millis(sim.input_timeout_ms),
        })
    }

    /// Before state 0: waits until every publisher of the loop (state, DAC, status, `/clock`)
    /// has matched the graph's nodes that read it over ROS 2 (see
    /// [`fracsim_scenario::graph::ros2_readers`]); nothing to wait for over iceoryx2.
    /// Returns the time waited.
    pub fn wait_for_subscribers(
        &self,
        scenario: &Scenario,
        shutdown: &Shutdown,
    ) -> Result<Duration, NodeError> {
        let mut ports = self.out.model.publishers();
        ports.push((SimStatus::TOPIC, &self.out.status));
        if let Some(faults) = &self.out.faults {
            ports.push((FaultStatus::TOPIC, faults));
        }
        if let Some(clock) = &self.out.clock {
            ports.push((CLOCK_TOPIC, clock));
        }
        let readers = |topic: &str| graph::ros2_readers(scenario, topic);
        let timeout = graph::match_timeout(scenario);
        Ok(matching::wait_for_readers(&ports, readers, timeout, &|| shutdown.requested())?)
    }

    /// The tick reached (the last state published).
    pub fn tick_index(&self) -> u64 {
        self.k
    }

    /// Whether the last tick has been reached.
    pub fn done(&self) -> bool {
        self.k >= self.n
    }

    /// Publishes state 0. In real time it then waits (at most `sim.input_timeout_ms`, or until
    /// `shutdown`) for tick 0's inputs, so the first step applies its own samples, and starts the
    /// deadline grid there: the real-time epoch of the run. Returns whether every input of tick
    /// 0 came (in real time; always true otherwise).
    pub fn start(&mut self, shutdown: &Shutdown) -> Result<bool, NodeError> {
        let ModeInputs::Realtime(ri) = &mut self.inputs else {
            if let Some(c) = &mut self.pacer {
                c.wait();
            }
            self.out.publish_state(0)?;
            return Ok(true);
        };
        self.out.publish_state(0)?;
        let Some(pacer) = &mut self.pacer else { return Ok(true) };
        let began = pacer.clock().now();
        let mut ready = ri.prime(began)?;
        while !ready && !shutdown.requested() && pacer.clock().now().saturating_sub(began) < self.start_wait {
            pacer.clock().sleep(Duration::from_micros(START_POLL_US));
            ready = ri.prime(pacer.clock().now())?;
        }
        pacer.restart();
        // The run's wall time (real-time factor) starts with its epoch.
        self.account = StatusAccount::new(self.step_s);
        pacer.wait();
        Ok(ready)
    }

    /// One tick: this step's inputs, step k → k+1, state k+1, the divergence guard, the
    /// periodic status. `false` when a lockstep wait was ended by `shutdown`.
    pub fn tick(&mut self, shutdown: &Shutdown) -> Result<bool, NodeError> {
        let k = self.k;
        let step_inputs = match &mut self.inputs {
            ModeInputs::Lockstep(li) => {
                let i = li.wait(k, shutdown, &mut self.faults)?;
                self.account.record_inputs(li.held(), false);
                if let Some(c) = &mut self.pacer {
                    c.wait();
                }
                match i {
                    Some(i) => i,
                    None => return Ok(false),
                }
            }
            ModeInputs::Realtime(ri) => {
                let now = match &mut self.pacer {
                    Some(c) => {
                        c.wait();
                        c.clock().now()
                    }
                    None => Duration::ZERO,
                };
                let tick = ri.poll(k, now, &mut self.faults)?;
                self.account.record_inputs(tick.held, tick.command_timeout);
                tick.inputs
            }
        };
        let t0 = Instant::now();
        self.out.model.step(&step_inputs).map_err(|source| NodeError::Input { tick: k, source })?;
        self.account.record_step(t0.elapsed());
        self.k = k + 1;
        self.out.publish_state(self.k)?;
        if let Some((field, value)) = self.out.model.out_of_bound(self.state_bound) {
            return Err(NodeError::Diverged { tick: self.k, field, value, bound: self.state_bound });
        }
        // The last tick's status is the final one (one status per seq).
        if self.k.is_multiple_of(self.status_every) && self.k != self.n {
            self.publish_status(0)?;
        }
        Ok(true)
    }

    fn lateness(&self) -> LatenessSummary {
        self.pacer.as_ref().map(|c| c.stats().summary()).unwrap_or_default()
    }

    fn publish_status(&mut self, mut flags: u32) -> Result<(), TransportError> {
        let inputs = self.inputs.summaries();
        if self.account.command_timeout() {
            flags |= STATUS_FLAG_COMMAND_TIMEOUT;
        }
        if self.account.stale_inputs() > 0 {
            flags |= STATUS_FLAG_INPUT_HELD;
        }
        if inputs.road.lost + inputs.command.lost + inputs.reference.lost > 0 {
            flags |= STATUS_FLAG_INPUT_LOST;
        }
        let (lateness, drops, k) = (self.lateness(), self.out.drops(), self.k);
        let stamp = Time::from_tick(k, self.out.step_ns);
        let msg = self.account.status(k, stamp, &lateness, &drops, flags, &inputs);
        self.out.status.publish(&msg)?;
        if let Some(port) = &mut self.out.faults {
            port.publish(&self.faults.status(k, stamp, self.out.model.measured_counts()))?;
        }
        Ok(())
    }

    /// Ends the run: the final status (FINISHED at the last tick, STOPPED before it, DIVERGED or
    /// FAILED after `outcome`'s error), announced first through `on_final` (the binary prints
    /// it, so the launcher knows the final status is out before the other nodes stop on it),
    /// then `linger`, then the summary. `stop_signal` is the signal that stopped the run early.
    pub fn finish(
        mut self,
        outcome: Result<(), NodeError>,
        stop_signal: Option<i32>,
        linger: Duration,
        on_final: impl FnOnce(&FinalStatus),
    ) -> Result<Summary, NodeError> {
        let (k, n) = (self.k, self.n);
        let (flag, fin) = match &outcome {
            Err(NodeError::Diverged { .. }) => (STATUS_FLAG_DIVERGED, FinalStatus::Diverged { tick: k }),
            Err(_) => (STATUS_FLAG_FAILED, FinalStatus::Failed { tick: k }),
            Ok(()) if k == n => (STATUS_FLAG_FINISHED, FinalStatus::Finished { tick: k }),
            Ok(()) => (STATUS_FLAG_STOPPED, FinalStatus::Stopped { tick: k, of: n, signal: stop_signal }),
        };
        on_final(&fin);
        let published = self.publish_status(flag);
        // The run's wall time ends with its final status, not with the linger after it.
        let (wall_s, rtf) = (self.account.wall_s(), self.account.rtf());
        std::thread::sleep(linger);
        if let ModeInputs::Realtime(ri) = &mut self.inputs {
            ri.close_log();
            if ri.events_dropped() > 0 {
                tracing::warn!(dropped = ri.events_dropped(), "input events not logged (log queue full)");
            }
        }
        // The error that stopped the run is the one to report.
        outcome?;
        published?;
        Ok(Summary {
            ticks: k,
            sim_time_s: k as f64 * self.step_s,
            wall_s,
            rtf,
            finished: k == n,
            final_status: fin,
            lateness: self.lateness(),
            step_cost_mean_us: self.account.mean_cost_us(),
            step_cost_max_us: self.account.max_cost_us(),
            stale_inputs: self.account.stale_inputs(),
            command_timeout_ticks: self.account.timeout_ticks(),
            inputs: self.inputs.summaries(),
            dropped: self.out.drops().total(),
            dropped_by_topic: self.out.dropped_by_topic(),
            faults: self.faults.totals(self.out.model.measured_counts()),
        })
    }
}
