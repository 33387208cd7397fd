//! The sim's tick loop, one tick at a time: open the ports, start (state 0, the wait for tick
//! 0's inputs, the epoch of the deadline grid), tick, finish with the final status. Generic over
//! the clock, its only source of time, so tests can run it on
//! [`fracsim_transport::clock::MockClock`].

use std::time::Duration;

use fracsim_msgs::{
    Clock, FaultStatus, Message, SimStatus, Time, CLOCK_TOPIC, STATUS_FLAG_COMMAND_TIMEOUT,
    STATUS_FLAG_DIVERGED, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED, STATUS_FLAG_INPUT_HELD,
    STATUS_FLAG_INPUT_LOST, STATUS_FLAG_STOPPED,
};
use fracsim_scenario::{graph, Mode, Pace, Scenario};
use fracsim_transport::clock::{FixedRateClock, LatenessSummary, MonotonicClock};
use fracsim_transport::matching;
use fracsim_transport::ports::{FanoutPublisher, PortOpener, Transports};
use fracsim_transport::report::{NodeReport, TopicReport};
use fracsim_transport::ros2::{open_clock, ClockOpener, Ros2Publisher};
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Publisher, TransportError};

use crate::budget::Budget;
use crate::inputs::Inputs;
use crate::model::SimModel;
use crate::status::{LoopHealth, PublisherDrops, SimPort, StatusAccount};
use crate::{FinalStatus, NodeError, Summary};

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
    /// Statuses (and fault counts) published.
    statuses_sent: u64,
    /// `/clock` samples published.
    clocks_sent: u64,
}

impl Outputs {
    fn publish_state(&mut self, k: u64) -> Result<(), TransportError> {
        let stamp = Time::from_tick(k, self.step_ns);
        self.model.publish(k, stamp)?;
        if let Some(clock) = &self.clock {
            if k.is_multiple_of(self.clock_every) || k == self.last_tick {
                clock.offer(&Clock { clock: stamp })?;
                self.clocks_sent += 1;
            }
        }
        Ok(())
    }

    /// Calls `f(port, topic, dropped, decimated)` for every publisher of the loop, without
    /// allocating.
    fn each_port(&self, f: &mut dyn FnMut(SimPort, &'static str, u64, u64)) {
        self.model.each_port(f);
        f(SimPort::Status, SimStatus::TOPIC, self.status.dropped(), self.status.decimated());
        if let Some(p) = &self.faults {
            f(SimPort::FaultStatus, FaultStatus::TOPIC, p.dropped(), p.decimated());
        }
        if let Some(c) = &self.clock {
            f(SimPort::Clock, CLOCK_TOPIC, c.lost(), 0);
        }
    }

    /// Samples dropped so far, per publisher of the loop.
    fn drops(&self) -> PublisherDrops {
        let mut drops = PublisherDrops::default();
        self.each_port(&mut |port, _, n, _| drops.add(port, n));
        drops
    }

    /// The publishers that dropped samples, with their counts (for the summary).
    fn dropped_by_topic(&self) -> Vec<(&'static str, u64)> {
        let mut by_topic = Vec::new();
        self.each_port(&mut |_, topic, n, _| {
            if n > 0 {
                by_topic.push((topic, n));
            }
        });
        by_topic
    }

    /// Per publisher of the loop, what it did by tick `k`: published, dropped, decimated.
    fn report(&self, k: u64) -> NodeReport {
        let mut topics = Vec::new();
        let statuses = self.statuses_sent;
        self.each_port(&mut |port, topic, dropped, decimated| {
            let published = match port {
                SimPort::Status | SimPort::FaultStatus => statuses,
                SimPort::Clock => self.clocks_sent,
                _ => k + 1,
            };
            topics.push(TopicReport { topic: topic.to_string(), published, dropped, decimated, skipped: 0 });
        });
        NodeReport { topics }
    }
}

/// How long the start waits between looks at tick 0's inputs (µs); the state published last
/// goes to subscribers that opened since at each look.
pub const START_POLL_US: u64 = 100;
/// How often the start logs what it still waits for (s).
pub const START_LOG_EVERY_S: u64 = 5;

/// A sim run in progress.
pub struct SimLoop<C: MonotonicClock + Clone> {
    out: Outputs,
    inputs: Inputs,
    clock: C,
    pacer: Option<FixedRateClock<C>>,
    account: StatusAccount,
    budget: Budget,
    k: u64,
    n: u64,
    step_s: f64,
    status_every: u64,
    state_bound: f64,
    start_timeout: Duration,
}

impl<C: MonotonicClock + Clone> SimLoop<C> {
    /// Builds the model and opens every port; `clock` is the loop's time: it paces real time and
    /// lockstep at wall pace, times the lockstep waits, the steps and the real-time factor.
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
            clock_every: scenario.clock_every_ticks(),
            last_tick: scenario.ticks(),
            statuses_sent: 0,
            clocks_sent: 0,
        };
        let inputs = Inputs::open(scenario, transports)?;
        let paced = sim.mode == Mode::Realtime || sim.pace == Pace::Wall;
        let pacer = if paced {
            let margin = Duration::from_micros(sim.spin_margin_us);
            Some(FixedRateClock::with_rate(clock.clone(), sim.rate_hz, margin, sim.overrun_policy)?)
        } else {
            None
        };
        let now = clock.now();
        Ok(Self {
            out,
            inputs,
            clock,
            pacer,
            account: StatusAccount::new(scenario.step_s(), now),
            budget: Budget::of(scenario),
            k: 0,
            n: scenario.ticks(),
            step_s: scenario.step_s(),
            status_every: sim.status_every_ticks(),
            state_bound: sim.state_bound,
            start_timeout: Duration::from_millis(sim.start_timeout_ms),
        })
    }

    /// Before state 0: waits until every publisher of the loop (state, DAC, status, `/clock`)
    /// has matched the graph's nodes that read it over ROS 2 (see
    /// [`fracsim_scenario::graph::ros2_readers`]), for at most `transport.ros2.match_timeout_ms`
    /// (a node joining by hand over ROS 2 must be started within it); nothing to wait for over
    /// iceoryx2, where a joiner gets the newest state when it opens. Returns the time waited.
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

    /// Publishes state 0, then waits (at most `sim.start_timeout_ms`, or until `shutdown`) for
    /// tick 0's inputs, so the first step applies its own samples. While it waits, state 0
    /// goes to every subscriber that opens (iceoryx2 keeps it: [`fracsim_msgs::Message::KEEPS_LAST`]),
    /// so a road or controller may join now: it answers state 0 and the run starts. Paced runs
    /// start their deadline grid once the inputs are in: the run's epoch. `Ok(false)` when
    /// `shutdown` came first; [`NodeError::StartTimeout`] names what never came.
    pub fn start(&mut self, shutdown: &Shutdown) -> Result<bool, NodeError> {
        self.out.publish_state(0)?;
        let began = self.clock.now();
        let mut logged = 0;
        loop {
            let now = self.clock.now();
            let missing = self.inputs.missing_for_start(now)?;
            if missing.is_empty() {
                break;
            }
            if shutdown.requested() {
                return Ok(false);
            }
            let waited = now.saturating_sub(began);
            if waited >= self.start_timeout {
                let waited_ms = u64::try_from(waited.as_millis()).unwrap_or(u64::MAX);
                return Err(NodeError::StartTimeout { missing: missing.join(", "), waited_ms });
            }
            if waited.as_secs() >= (logged + 1) * START_LOG_EVERY_S {
                logged = waited.as_secs() / START_LOG_EVERY_S;
                tracing::info!(
                    waiting_for = %missing.join(", "),
                    waited_s = waited.as_secs(),
                    "tick 0's inputs not in yet: the first tick starts once they are (sim.start_timeout_ms)"
                );
            }
            self.out.model.update_connections()?;
            self.clock.sleep(Duration::from_micros(START_POLL_US));
        }
        // The epoch: deadline 0 is now, and step k → k+1 runs at deadline k + 1, when the
        // wall clock reaches the time of the state it makes.
        if let Some(pacer) = &mut self.pacer {
            pacer.restart();
            pacer.wait();
        }
        // The run's wall time (real-time factor) starts with its epoch.
        self.account = StatusAccount::new(self.step_s, self.clock.now());
        Ok(true)
    }

    /// Waits for this tick's deadline (paced runs) and checks the budget of missed deadlines.
    fn pace(&mut self, k: u64) -> Result<(), NodeError> {
        let Some(pacer) = &mut self.pacer else { return Ok(()) };
        let tick = pacer.wait();
        let overruns = pacer.stats().overruns();
        self.budget.check_pace(k, overruns, tick.lateness).map_err(NodeError::Budget)
    }

    /// One tick: this step's inputs, step k → k+1, state k+1, the divergence guard, the
    /// budgets, the periodic status. `false` when a lockstep wait was ended by `shutdown`.
    pub fn tick(&mut self, shutdown: &Shutdown) -> Result<bool, NodeError> {
        let k = self.k;
        let realtime = self.inputs.policy_holds();
        // Real time: the deadline, then what has arrived; lockstep: the inputs, then the pace.
        if realtime {
            self.pace(k)?;
        }
        let Some(inputs) = self.inputs.for_step(k, &self.clock, shutdown)? else { return Ok(false) };
        if !realtime {
            self.pace(k)?;
        }
        self.account.record_inputs(inputs.held, inputs.command_timeout);
        let (topic, missing) = self.inputs.most_missing();
        self.budget.check_inputs(k, topic, missing).map_err(NodeError::Budget)?;
        let t0 = self.clock.now();
        self.out.model.step(&inputs.step).map_err(|source| NodeError::Input { tick: k, source })?;
        self.account.record_step(self.clock.now().saturating_sub(t0));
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
        if inputs.any_lost() {
            flags |= STATUS_FLAG_INPUT_LOST;
        }
        flags |= self.budget.flags();
        let health = LoopHealth { lateness: self.lateness(), drops: self.out.drops(), flags, inputs };
        let (k, now) = (self.k, self.clock.now());
        let stamp = Time::from_tick(k, self.out.step_ns);
        let msg = self.account.status(now, k, stamp, &health);
        self.out.status.publish(&msg)?;
        self.out.statuses_sent += 1;
        if let Some(port) = &mut self.out.faults {
            port.publish(&self.inputs.faults().status(k, stamp, self.out.model.measured_counts()))?;
        }
        Ok(())
    }

    /// Ends the run: the final status (FINISHED at the last tick, STOPPED before it, DIVERGED or
    /// FAILED after `outcome`'s error), announced first through `on_final` with what the
    /// publishers did (the binary prints both, so the launcher knows the final status is out
    /// before the other nodes stop on it),
    /// then `linger`, then the summary. `stop_signal` is the signal that stopped the run early.
    pub fn finish(
        mut self,
        outcome: Result<(), NodeError>,
        stop_signal: Option<i32>,
        linger: Duration,
        on_final: impl FnOnce(&FinalStatus, &NodeReport),
    ) -> Result<Summary, NodeError> {
        let (k, n) = (self.k, self.n);
        let (flag, fin) = match &outcome {
            Err(NodeError::Diverged { .. }) => (STATUS_FLAG_DIVERGED, FinalStatus::Diverged { tick: k }),
            Err(NodeError::Budget(b)) => (STATUS_FLAG_FAILED | b.flag(), FinalStatus::Failed { tick: k }),
            Err(_) => (STATUS_FLAG_FAILED, FinalStatus::Failed { tick: k }),
            Ok(()) if k == n => (STATUS_FLAG_FINISHED, FinalStatus::Finished { tick: k }),
            Ok(()) => (STATUS_FLAG_STOPPED, FinalStatus::Stopped { tick: k, of: n, signal: stop_signal }),
        };
        // What the publishers did, the final status about to go out included.
        let mut report = self.out.report(k);
        for t in
            report.topics.iter_mut().filter(|t| t.topic == SimStatus::TOPIC || t.topic == FaultStatus::TOPIC)
        {
            t.published += 1;
        }
        on_final(&fin, &report);
        let published = self.publish_status(flag);
        // The run's wall time ends with its final status, not with the linger after it.
        let now = self.clock.now();
        let (wall_s, rtf) = (self.account.wall_s(now), self.account.rtf(now));
        self.clock.sleep(linger);
        self.inputs.close_log();
        if self.inputs.events_dropped() > 0 {
            tracing::warn!(
                dropped = self.inputs.events_dropped(),
                "input events not logged (log queue full)"
            );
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
            report: self.out.report(k),
            faults: self.inputs.faults().totals(self.out.model.measured_counts()),
            breach: self.budget.first_breach().cloned(),
        })
    }
}
