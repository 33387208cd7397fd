//! The `[sim]` section: which model, how fast, in which mode, and the model parameters.

use fracsim_dynamics::error::number_text;
use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::OperatorKind;
use fracsim_dynamics::models::dac::DacParams;
use fracsim_dynamics::models::Model;
use fracsim_transport_config::{OverrunPolicy, DEFAULT_SPIN_MARGIN_US};
use serde::{Deserialize, Serialize};

use crate::{ModelKind, ScenarioError, MAX_TIMEOUT_MS};

/// Highest tick rate accepted (Hz): DESIGN asks for 10 kHz; 100 kHz leaves headroom for
/// benchmarks without letting a typo ask for a 10 ns tick.
pub const MAX_RATE_HZ: f64 = 100_000.0;

/// How ticks are paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Wall-clock deadlines; inputs are held from their last sample and stale ones counted.
    Realtime,
    /// The sim waits for every input of tick k before stepping: deterministic.
    #[default]
    Lockstep,
}

/// Pace of lockstep runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Pace {
    /// Ticks also wait for their wall-clock deadline.
    Wall,
    /// As fast as the graph allows.
    #[default]
    Max,
}

/// What a run does once it is past its budget of missed deadlines or held inputs
/// (`sim.max_overrun_fraction`, `sim.max_lateness_ms`, `sim.max_held_fraction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OverloadPolicy {
    /// The run stops there: its final status is FAILED with OVERLOADED (or INPUT_STARVED) set,
    /// and the launcher exits non-zero. As a real-time target halts at an overload.
    #[default]
    Fail,
    /// The run goes on; the status carries the flag and the summary says so (exit 0).
    Count,
}

/// Default [`SimSection::start_timeout_ms`] (ms): a minute for a person to start a controller
/// or road of their own once the launcher has printed how to join.
pub const DEFAULT_START_TIMEOUT_MS: u64 = 60_000;
/// Default [`SimSection::max_overrun_fraction`]: 1 % of the run's ticks. A bare absolute-deadline
/// loop on this 2-core VM overran 3–43 times per 60 000 ticks at 1 kHz (at most 0.07 %,
/// docs/realtime.md); a run at 10 kHz it cannot hold overran 17 % of its ticks.
pub const DEFAULT_MAX_OVERRUN_FRACTION: f64 = 0.01;
/// Default [`SimSection::max_lateness_ms`] (ms): the VM's own stalls reach 28 ms; a tick started
/// 100 ms late is a rig that stopped.
pub const DEFAULT_MAX_LATENESS_MS: f64 = 100.0;
/// Default [`SimSection::max_held_fraction`]: an input whose own sample was missing at half the
/// run's ticks was not there for the run (a road restarted by hand in the tests is away for
/// 20–30 % of it; a run whose road never connected, 100 %).
pub const DEFAULT_MAX_HELD_FRACTION: f64 = 0.5;

/// Default [`SimSection::max_pace_clock_rate_hz`] (Hz of simulation time): every 100th tick
/// at 1 kHz, 1.7 kHz of wall time at 170× real time. Measured (bagley-torvik, iceoryx2 +
/// ROS 2, 200 000 ticks at 170× real time): sent every tick, `/clock` lost 77 % of its samples;
/// at 100 Hz, 42 % (its DDS thread shares the CPU with the state's, which drops most of its
/// own); at 10 Hz, 1 of 2001.
pub const DEFAULT_MAX_PACE_CLOCK_RATE_HZ: f64 = 10.0;

/// Default [`SimSection::linger_ms`] (ms): far longer than a subscriber's polling pass (the
/// recorder's is ≤ 0.5 ms idle) even through this VM's stalls of up to ~28 ms (DESIGN §8).
pub const DEFAULT_LINGER_MS: u64 = 300;
/// Largest accepted [`SimSection::linger_ms`] (ms).
pub const MAX_LINGER_MS: u64 = 10_000;

/// Default [`SimSection::input_lost_ms`] (ms): a hundred 1 kHz ticks, well above this VM's
/// stalls of up to ~28 ms (DESIGN §8), so only a publisher that really stopped counts as lost.
pub const DEFAULT_INPUT_LOST_MS: u64 = 100;
/// Largest accepted [`SimSection::spin_margin_us`] (µs): one second.
pub const MAX_SPIN_MARGIN_US: u64 = 1_000_000;
/// Highest accepted [`SimSection::priority`] (SCHED_FIFO's range is 1..=99).
pub const MAX_PRIORITY: u8 = 99;
/// Highest CPU index accepted in [`SimSection::cpu_affinity`] (the kernel's CPU set size).
pub const MAX_CPU_INDEX: usize = 1023;

/// [`SimSection`] with a `[sim.<name>]` section per model of [`crate::for_each_model`], and the
/// validation of the selected model's section.
macro_rules! sim_section {
    ($(($kind:ident, $name:ident, $model:ty, $state:ty, $controlled:literal, $doc:literal)),+ $(,)?) => {
        /// The `[sim]` section.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct SimSection {
            /// The model.
            pub model: ModelKind,
            /// Tick rate (Hz); one tick = one model step h = 1/rate.
            pub rate_hz: f64,
            /// Realtime or lockstep.
            pub mode: Mode,
            /// Lockstep pace.
            pub pace: Pace,
            /// Fractional operator of the vehicle and third-order models (default: the fast kernel).
            pub operator: OperatorKind,
            /// Kernel tolerance and horizon of the fast operator and the fast VdP solver.
            pub soe: SoeConfig,
            /// What a late tick does (realtime and lockstep-wall).
            pub overrun_policy: OverrunPolicy,
            /// The clock sleeps until this long before a deadline, then spins (µs).
            pub spin_margin_us: u64,
            /// Lockstep: how long to wait for one tick's input before failing (ms).
            pub input_timeout_ms: u64,
            /// Both modes: how long the sim waits, before its first tick, for the inputs of tick 0
            /// (ms): a road or controller may join the run until then, and the first tick starts
            /// once its inputs are in. Past it the run fails, naming what is missing.
            pub start_timeout_ms: u64,
            /// What a run past its budget of missed deadlines or held inputs does: `fail` (stop
            /// there, exit non-zero) or `count` (go on, flagged).
            pub overload: OverloadPolicy,
            /// Real time and lockstep at wall pace: the run is overloaded once more than this
            /// fraction of its ticks overran their deadline (0..=1).
            pub max_overrun_fraction: f64,
            /// Real time and lockstep at wall pace: the run is overloaded once a tick starts this
            /// much after its deadline (ms).
            pub max_lateness_ms: f64,
            /// Real time: the run is starved once an input's own sample was missing (held) at
            /// more than this fraction of its ticks (0..=1).
            pub max_held_fraction: f64,
            /// Realtime: after this long without a command the actuator force goes to 0 (ms).
            pub command_timeout_ms: u64,
            /// Realtime: an input (road, command, reference) from which no new sample arrived for this
            /// long is counted lost (`SimStatus.<input>_lost`, flag INPUT_LOST) until one arrives (ms).
            pub input_lost_ms: u64,
            /// Realtime knob (off when empty): pin the sim's tick thread to these CPUs.
            pub cpu_affinity: Vec<usize>,
            /// Realtime knob (off when 0): run the tick thread under SCHED_FIFO at this priority
            /// (1..=99). Without CAP_SYS_NICE or a high enough RLIMIT_RTPRIO the sim warns and runs on.
            pub priority: u8,
            /// Realtime knob (off by default): lock the sim's memory (mlockall current and future) so
            /// the tick never waits on a page fault. Without CAP_IPC_LOCK or a large enough
            /// RLIMIT_MEMLOCK the sim warns and runs on.
            pub lock_memory: bool,
            /// Divergence guard: the run stops when any state's magnitude exceeds this.
            pub state_bound: f64,
            /// SimStatus rate (Hz); the status goes out every [`SimSection::status_every_ticks`] ticks.
            pub status_rate_hz: f64,
            /// `/clock` rate (Hz of simulation time) of a lockstep run at pace max: `/clock`
            /// goes out every [`SimSection::clock_every_ticks`] ticks (and at the last), not
            /// every tick, so the DDS writer keeps up with a graph running at a hundred times
            /// real time and more. Realtime and pace-wall runs publish it at most
            /// `transport.ros2.mirror_rate_hz` (every tick at 1 kHz).
            pub max_pace_clock_rate_hz: f64,
            /// After its final status the sim keeps its ports open this long (ms) before exiting: an
            /// iceoryx2 subscriber connects to a publisher on its next receive, so one that had not yet
            /// done so (a fast lockstep run is over in milliseconds) would lose everything the publisher
            /// sent once it is gone; the ROS 2 writer thread also gets to send what is queued. 0 = exit
            /// at once.
            pub linger_ms: u64,
            /// DAC output of the Van der Pol state.
            pub dac: DacParams,
            $(#[doc = $doc] pub $name: <$model as Model>::Params,)+
        }

        impl Default for SimSection {
            fn default() -> Self {
                Self {
                    model: ModelKind::default(),
                    rate_hz: 1000.0,
                    mode: Mode::default(),
                    pace: Pace::default(),
                    operator: OperatorKind::default(),
                    soe: SoeConfig::default(),
                    overrun_policy: OverrunPolicy::default(),
                    spin_margin_us: DEFAULT_SPIN_MARGIN_US,
                    input_timeout_ms: 5_000,
                    start_timeout_ms: DEFAULT_START_TIMEOUT_MS,
                    overload: OverloadPolicy::default(),
                    max_overrun_fraction: DEFAULT_MAX_OVERRUN_FRACTION,
                    max_lateness_ms: DEFAULT_MAX_LATENESS_MS,
                    max_held_fraction: DEFAULT_MAX_HELD_FRACTION,
                    command_timeout_ms: 100,
                    input_lost_ms: DEFAULT_INPUT_LOST_MS,
                    cpu_affinity: Vec::new(),
                    priority: 0,
                    lock_memory: false,
                    state_bound: 1e3,
                    status_rate_hz: 10.0,
                    max_pace_clock_rate_hz: DEFAULT_MAX_PACE_CLOCK_RATE_HZ,
                    linger_ms: DEFAULT_LINGER_MS,
                    dac: DacParams::default(),
                    $($name: Default::default(),)+
                }
            }
        }

        impl SimSection {
            /// Checks the selected model's section (`step_s` is the tick).
            fn validate_model(&self, step_s: f64) -> Result<(), ScenarioError> {
                let section = format!("sim.{}", self.model.name());
                let param = |e| ScenarioError::from_param(&section, e);
                match self.model {
                    $(ModelKind::$kind => <$model as Model>::validate(&self.$name, step_s).map_err(param),)+
                }
            }
        }
    };
}
crate::for_each_model!(sim_section);

impl SimSection {
    /// Checks rates, timeouts, the bound and the parameters of the selected model.
    /// Ticks between two periodic SimStatus messages: `rate_hz / status_rate_hz`, rounded, at
    /// least 1. Status `seq`s step by this much, which is how gap counters read them.
    pub fn status_every_ticks(&self) -> u64 {
        ((self.rate_hz / self.status_rate_hz).round() as u64).max(1)
    }

    /// Ticks between two `/clock` samples of a lockstep run at pace max: `rate_hz /
    /// max_pace_clock_rate_hz`, rounded, at least 1 (1 in the other modes; the run's stride
    /// is [`crate::Scenario::clock_every_ticks`]).
    pub fn clock_every_ticks(&self) -> u64 {
        if self.mode == Mode::Lockstep && self.pace == Pace::Max {
            ((self.rate_hz / self.max_pace_clock_rate_hz).round() as u64).max(1)
        } else {
            1
        }
    }

    pub fn validate(&self) -> Result<(), ScenarioError> {
        let bad = |field: &str, value: f64, reason: &str| {
            ScenarioError::invalid("sim", field, number_text(&value), reason)
        };
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= MAX_RATE_HZ) {
            return Err(bad("rate_hz", self.rate_hz, "must be in (0, 100000]"));
        }
        if !(self.status_rate_hz.is_finite()
            && self.status_rate_hz > 0.0
            && self.status_rate_hz <= self.rate_hz)
        {
            return Err(bad("status_rate_hz", self.status_rate_hz, "must be in (0, rate_hz]"));
        }
        let clock = self.max_pace_clock_rate_hz;
        if !(clock.is_finite() && clock > 0.0 && clock <= self.rate_hz) {
            return Err(bad("max_pace_clock_rate_hz", clock, "must be in (0, rate_hz]"));
        }
        if !(self.state_bound.is_finite() && self.state_bound > 0.0) {
            return Err(bad("state_bound", self.state_bound, "must be finite and > 0"));
        }
        if self.linger_ms > MAX_LINGER_MS {
            return Err(bad("linger_ms", self.linger_ms as f64, "must be at most 10000"));
        }
        for (field, fraction) in [
            ("max_overrun_fraction", self.max_overrun_fraction),
            ("max_held_fraction", self.max_held_fraction),
        ] {
            if !(0.0..=1.0).contains(&fraction) {
                return Err(bad(field, fraction, "must be a fraction of the run's ticks, in [0, 1]"));
            }
        }
        let lateness = self.max_lateness_ms;
        if !(lateness.is_finite() && lateness > 0.0 && lateness <= MAX_TIMEOUT_MS as f64) {
            return Err(bad("max_lateness_ms", lateness, "must be in (0, 3600000] ms"));
        }
        let timeouts = [
            ("input_timeout_ms", self.input_timeout_ms),
            ("start_timeout_ms", self.start_timeout_ms),
            ("command_timeout_ms", self.command_timeout_ms),
            ("input_lost_ms", self.input_lost_ms),
        ];
        for (field, ms) in timeouts {
            if !(1..=MAX_TIMEOUT_MS).contains(&ms) {
                return Err(ScenarioError::invalid(
                    "sim",
                    field,
                    ms,
                    format!("must be in 1..={MAX_TIMEOUT_MS} (1 h)"),
                ));
            }
        }
        if self.spin_margin_us > MAX_SPIN_MARGIN_US {
            return Err(ScenarioError::invalid(
                "sim",
                "spin_margin_us",
                self.spin_margin_us,
                format!("must be at most {MAX_SPIN_MARGIN_US} (1 s)"),
            ));
        }
        if self.priority > MAX_PRIORITY {
            return Err(bad(
                "priority",
                f64::from(self.priority),
                "must be 0 (off) or a SCHED_FIFO priority 1..=99",
            ));
        }
        if let Some(cpu) = self.cpu_affinity.iter().find(|&&c| c > MAX_CPU_INDEX) {
            return Err(ScenarioError::invalid(
                "sim",
                "cpu_affinity",
                format!("{:?}", self.cpu_affinity),
                format!("CPU {cpu} is beyond the largest CPU index {MAX_CPU_INDEX}"),
            ));
        }
        let h = 1.0 / self.rate_hz;
        let soe_owner = "soe";
        self.soe.validate(soe_owner, h).map_err(|e| ScenarioError::from_param("sim.soe", e))?;
        self.validate_model(h)?;
        if self.model == ModelKind::Vdp {
            self.dac.validate().map_err(|e| ScenarioError::from_param("sim.dac", e))?;
        }
        Ok(())
    }
}
