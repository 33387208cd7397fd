//! Status accounting of the tick loop: step cost, real-time factor, held inputs, command
//! timeouts, and the `SimStatus` message built from them, the per-input accounting and the
//! clock's lateness statistics. Times come from the loop's clock (the injected
//! [`fracsim_transport::clock::MonotonicClock`]), as durations since its epoch.

use std::time::Duration;

use fracsim_msgs::{SimStatus, Time};
use fracsim_transport::clock::LatenessSummary;

use crate::inputs::InputSummaries;

/// One of the sim's publishers, as the status counts its drops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimPort {
    /// The model's state.
    State,
    /// The measured state (`[faults.state]`).
    MeasuredState,
    /// The DAC output (vdp).
    Dac,
    /// The sim status.
    Status,
    /// The fault counts.
    FaultStatus,
    /// `/clock` (ROS 2).
    Clock,
}

/// Samples the sim's publishers dropped so far, per publisher: the status's `dropped_*`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PublisherDrops {
    /// Of the model's state.
    pub state: u64,
    /// Of the measured state.
    pub measured_state: u64,
    /// Of the DAC output.
    pub dac: u64,
    /// Of the status.
    pub status: u64,
    /// Of the fault counts.
    pub fault_status: u64,
    /// Of `/clock`.
    pub clock: u64,
}

impl PublisherDrops {
    /// Adds `n` drops of `port`.
    pub fn add(&mut self, port: SimPort, n: u64) {
        let count = match port {
            SimPort::State => &mut self.state,
            SimPort::MeasuredState => &mut self.measured_state,
            SimPort::Dac => &mut self.dac,
            SimPort::Status => &mut self.status,
            SimPort::FaultStatus => &mut self.fault_status,
            SimPort::Clock => &mut self.clock,
        };
        *count += n;
    }

    /// Drops of every publisher.
    pub fn total(&self) -> u64 {
        self.state + self.measured_state + self.dac + self.status + self.fault_status + self.clock
    }
}

/// What a status reports besides the account's own counters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LoopHealth {
    /// The clock's lateness statistics.
    pub lateness: LatenessSummary,
    /// The publishers' drops.
    pub drops: PublisherDrops,
    /// The `STATUS_FLAG_*` bits.
    pub flags: u32,
    /// The inputs' accounting.
    pub inputs: InputSummaries,
}

/// Counters of one run; recording never allocates.
#[derive(Debug, Clone)]
pub struct StatusAccount {
    started: Duration,
    step_s: f64,
    window_cost_ns: u64,
    window_steps: u64,
    total_cost_ns: u64,
    max_cost_ns: u64,
    steps: u64,
    stale_inputs: u64,
    timeout_ticks: u64,
    command_timeout: bool,
}

impl StatusAccount {
    /// Starts the run's wall time at `now` (the loop clock's time); `step_s` is the tick h (s).
    pub fn new(step_s: f64, now: Duration) -> Self {
        Self {
            started: now,
            step_s,
            window_cost_ns: 0,
            window_steps: 0,
            total_cost_ns: 0,
            max_cost_ns: 0,
            steps: 0,
            stale_inputs: 0,
            timeout_ticks: 0,
            command_timeout: false,
        }
    }

    /// Records one model step that took `cost`.
    pub fn record_step(&mut self, cost: Duration) {
        let ns = u64::try_from(cost.as_nanos()).unwrap_or(u64::MAX);
        self.window_cost_ns = self.window_cost_ns.saturating_add(ns);
        self.total_cost_ns = self.total_cost_ns.saturating_add(ns);
        self.max_cost_ns = self.max_cost_ns.max(ns);
        self.window_steps += 1;
        self.steps += 1;
    }

    /// Records a tick's input state (realtime): whether some input was held, and the command
    /// timeout.
    pub fn record_inputs(&mut self, held: bool, command_timeout: bool) {
        self.stale_inputs += u64::from(held);
        self.timeout_ticks += u64::from(command_timeout);
        self.command_timeout = command_timeout;
    }

    /// Steps recorded.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Ticks at which some input was held.
    pub fn stale_inputs(&self) -> u64 {
        self.stale_inputs
    }

    /// Ticks run with the safe force because no command came in time.
    pub fn timeout_ticks(&self) -> u64 {
        self.timeout_ticks
    }

    /// Whether the last tick was in command timeout.
    pub fn command_timeout(&self) -> bool {
        self.command_timeout
    }

    /// Wall time from the start to `now` (s).
    pub fn wall_s(&self, now: Duration) -> f64 {
        now.saturating_sub(self.started).as_secs_f64()
    }

    /// Simulated time over wall time at `now`.
    pub fn rtf(&self, now: Duration) -> f64 {
        let wall = self.wall_s(now);
        if wall > 0.0 {
            self.steps as f64 * self.step_s / wall
        } else {
            0.0
        }
    }

    /// Mean step cost over the whole run (µs).
    pub fn mean_cost_us(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.total_cost_ns as f64 * 1e-3 / self.steps as f64
        }
    }

    /// Largest step cost (µs).
    pub fn max_cost_us(&self) -> f64 {
        self.max_cost_ns as f64 * 1e-3
    }

    /// The status of tick `seq` at `now` (mean step cost over the window since the last call,
    /// which this call closes), with what `health` says: flags, the clock's lateness, the
    /// publishers' drops and the inputs' accounting so far.
    pub fn status(&mut self, now: Duration, seq: u64, stamp: Time, health: &LoopHealth) -> SimStatus {
        let LoopHealth { lateness, drops, flags, inputs } = health;
        let flags = *flags;
        let step_cost_us = if self.window_steps == 0 {
            0.0
        } else {
            self.window_cost_ns as f64 * 1e-3 / self.window_steps as f64
        };
        self.window_cost_ns = 0;
        self.window_steps = 0;
        SimStatus {
            stamp,
            seq,
            overruns: lateness.overruns,
            lateness_p50_us: lateness.p50_us,
            lateness_p99_us: lateness.p99_us,
            lateness_max_us: lateness.max_us,
            step_cost_us,
            rtf: self.rtf(now),
            stale_inputs: self.stale_inputs,
            dropped: drops.total(),
            flags,
            road_age_p50: inputs.road.age_p50,
            road_age_p99: inputs.road.age_p99,
            road_age_max: inputs.road.age_max,
            road_held: inputs.road.held,
            road_late: inputs.road.late,
            road_lost: inputs.road.lost,
            road_resumed: inputs.road.resumed,
            command_age_p50: inputs.command.age_p50,
            command_age_p99: inputs.command.age_p99,
            command_age_max: inputs.command.age_max,
            command_held: inputs.command.held,
            command_late: inputs.command.late,
            command_lost: inputs.command.lost,
            command_resumed: inputs.command.resumed,
            reference_age_p50: inputs.reference.age_p50,
            reference_age_p99: inputs.reference.age_p99,
            reference_age_max: inputs.reference.age_max,
            reference_held: inputs.reference.held,
            reference_late: inputs.reference.late,
            reference_lost: inputs.reference.lost,
            reference_resumed: inputs.reference.resumed,
            dropped_state: drops.state,
            dropped_measured_state: drops.measured_state,
            dropped_dac: drops.dac,
            dropped_status: drops.status,
            dropped_fault_status: drops.fault_status,
            dropped_clock: drops.clock,
        }
    }
}
