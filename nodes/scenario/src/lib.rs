//! fracsim scenario files (DESIGN §10): one TOML file per scenario, with a section per node.
//!
//! Every node binary loads the *whole* file through [`Scenario::load`] — so an unknown key or a
//! bad value anywhere is caught by whichever node starts first, with the file, section, field
//! and value named — then reads its own section. `--set section.key=value` overrides any key
//! before validation; `--duration` and `--out` are shorthands.
//!
//! ```toml
//! [scenario]
//! name = "half-car"
//! duration_s = 10.0
//! [sim]
//! model = "half_car"
//! mode = "lockstep"
//! [road]
//! profile = "harmonic"
//! speed_kmh = 60.0
//! ```
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

mod args;
mod controller;
mod error;
mod faults;
mod foxglove;
pub mod graph;
mod load;
mod models;
pub mod plan;
mod recorder;
mod road;
mod sim;

pub use args::ScenarioArgs;
pub use controller::{
    ControllerMode, ControllerSection, GainDesign, ReferenceGain, ReferenceKind, ReferenceSection,
};
pub use error::ScenarioError;
pub use faults::{
    CommandFaults, FaultsSection, InputFaults, MAX_FAULT_DELAY_TICKS, MAX_NOISE_STD, MAX_RATE_LIMIT_N_PER_S,
    MAX_SATURATION_N,
};
pub use foxglove::{
    decimation_ticks, FoxgloveSection, DEFAULT_FOXGLOVE_BACKLOG, DEFAULT_FOXGLOVE_PORT,
    DEFAULT_FOXGLOVE_PORT_RETRIES, DEFAULT_FOXGLOVE_RATE_HZ, MAX_FOXGLOVE_BACKLOG, MAX_FOXGLOVE_PORT_RETRIES,
};
pub use models::ModelKind;
pub use recorder::{Compression, RecorderSection, MIN_ROTATE_SIZE_BYTES};
pub use road::{
    BumpSection, HarmonicSection, Iso8608Section, RoadProfileKind, RoadSection, StepSection,
    DEFAULT_LOOKAHEAD_TICKS, MAX_LOOKAHEAD_TICKS,
};
pub use sim::{
    Mode, OverloadPolicy, Pace, SimSection, DEFAULT_INPUT_LOST_MS, DEFAULT_LINGER_MS,
    DEFAULT_MAX_HELD_FRACTION, DEFAULT_MAX_LATENESS_MS, DEFAULT_MAX_OVERRUN_FRACTION,
    DEFAULT_START_TIMEOUT_MS, MAX_CPU_INDEX, MAX_LINGER_MS, MAX_PRIORITY,
};

use std::path::{Path, PathBuf};

use fracsim_transport_config::TransportConfig;
use serde::{Deserialize, Serialize};

/// Longest time any field may give (s): 365 days, for durations, periods, start times and
/// horizons (a typo's 1e300 s would otherwise overflow tick counts).
pub const MAX_TIME_S: f64 = 31_536_000.0;
/// The name [`Scenario::with_set`]'s errors give the scenario being changed while it runs.
pub const RUNNING_SCENARIO: &str = "(the running scenario)";
/// Longest timeout or interval in milliseconds a field may give: one hour.
pub const MAX_TIMEOUT_MS: u64 = 3_600_000;

/// The `[scenario]` section: what this run is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioInfo {
    /// Short name, used in recording file names (`recordings/<name>-<time>.mcap`).
    pub name: String,
    /// One line for humans.
    #[serde(default)]
    pub description: String,
    /// Simulated duration (s); the run stops after `duration_s · sim.rate_hz` ticks.
    pub duration_s: f64,
}

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// What this run is.
    pub scenario: ScenarioInfo,
    /// The sim node: model, rate, mode.
    #[serde(default)]
    pub sim: SimSection,
    /// The road node (vehicle models only).
    #[serde(default)]
    pub road: RoadSection,
    /// The controller node and the reference generator.
    #[serde(default)]
    pub controller: ControllerSection,
    /// The recorder node.
    #[serde(default)]
    pub recorder: RecorderSection,
    /// Faults the sim injects into its inputs (HIL tests).
    #[serde(default)]
    pub faults: FaultsSection,
    /// The live view: a Foxglove WebSocket server.
    #[serde(default)]
    pub foxglove: FoxgloveSection,
    /// Which transports every node uses.
    #[serde(default)]
    pub transport: TransportConfig,
}

/// A node of the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum NodeKind {
    /// Integrates the model.
    Sim,
    /// Publishes road inputs.
    Road,
    /// Closes the loop (and publishes the reference).
    Controller,
    /// Writes every topic to MCAP.
    Recorder,
    /// Serves every topic live to Foxglove over WebSocket.
    Foxglove,
}

impl NodeKind {
    /// The node's name as used in binaries (`fracsim-<name>`), logs and ROS 2 (`fracsim_<name>`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Sim => "sim",
            Self::Road => "road",
            Self::Controller => "controller",
            Self::Recorder => "recorder",
            Self::Foxglove => "foxglove",
        }
    }
}

impl Scenario {
    /// Reads `path`, applies `overrides` (`section.key=value`, value in TOML syntax or a bare
    /// string), deserialises and validates.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        load::load(path, overrides)
    }

    /// Parses scenario text (as if read from `origin`), applies overrides and validates.
    pub fn from_toml_str(text: &str, origin: &Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        load::from_str(text, origin, overrides)
    }

    /// This scenario with one more `--set key=value` (value in TOML syntax), checked as a file
    /// is: for a setting changed while the graph runs (a ROS 2 parameter). The error names the
    /// section, field and value.
    pub fn with_set(&self, key: &str, value_toml: &str) -> Result<Self, ScenarioError> {
        let origin = Path::new(RUNNING_SCENARIO);
        let text = toml::to_string(self)
            .map_err(|e| ScenarioError::Parse { path: origin.to_path_buf(), message: e.to_string() })?;
        load::from_str(&text, origin, &[format!("{key}={value_toml}")])
    }

    /// Checks every section; the error names section, field and value.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let d = self.scenario.duration_s;
        if !(d.is_finite() && d > 0.0 && d <= MAX_TIME_S) {
            return Err(ScenarioError::invalid(
                "scenario",
                "duration_s",
                fracsim_dynamics::error::number_text(&d),
                format!("must be in (0, {MAX_TIME_S}] s (365 days)"),
            ));
        }
        if self.scenario.name.is_empty()
            || !self.scenario.name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
        {
            return Err(ScenarioError::invalid(
                "scenario",
                "name",
                &self.scenario.name,
                "use 1+ of [A-Za-z0-9_-]",
            ));
        }
        self.sim.validate()?;
        if self.nodes().contains(&NodeKind::Road) {
            self.road.validate()?;
        }
        self.controller.validate(self.sim.model)?;
        self.recorder.validate()?;
        self.foxglove.validate()?;
        let nodes = self.nodes();
        self.faults.validate(nodes.contains(&NodeKind::Road), nodes.contains(&NodeKind::Controller))?;
        self.transport.validate().map_err(|e| ScenarioError::Transport(e.to_string()))?;
        Ok(())
    }

    /// The nodes this scenario runs: sim and recorder always, the road node for vehicle models,
    /// the controller unless `controller.mode = "none"`, the live view when
    /// [`FoxgloveSection::enabled_in`] the sim's mode.
    pub fn nodes(&self) -> Vec<NodeKind> {
        let mut nodes = vec![NodeKind::Sim];
        if self.sim.model.has_road() {
            nodes.push(NodeKind::Road);
        }
        if self.controller.mode != ControllerMode::None {
            nodes.push(NodeKind::Controller);
        }
        nodes.push(NodeKind::Recorder);
        if self.foxglove.enabled_in(self.sim.mode) {
            nodes.push(NodeKind::Foxglove);
        }
        nodes
    }

    /// Whether the run is lockstep at pace max: every node waits on the others each tick and
    /// nothing waits on the wall clock (their waits may then keep the CPU).
    pub fn runs_at_max_pace(&self) -> bool {
        self.sim.mode == Mode::Lockstep && self.sim.pace == Pace::Max
    }

    /// Ticks between two `/clock` samples: in a lockstep run at pace max every
    /// [`SimSection::clock_every_ticks`] (`sim.max_pace_clock_rate_hz`); otherwise at most
    /// `transport.ros2.mirror_rate_hz` (every tick at 1 kHz, every 10th at 10 kHz: a DDS
    /// writer at 10 kHz took a quarter of the CPU time of a real-time run on two cores).
    pub fn clock_every_ticks(&self) -> u64 {
        if self.runs_at_max_pace() {
            self.sim.clock_every_ticks()
        } else {
            self.transport.ros2.mirror_every_ticks.max(1)
        }
    }

    /// Step h = 1/rate (s).
    pub fn step_s(&self) -> f64 {
        1.0 / self.sim.rate_hz
    }

    /// Step h in nanoseconds (the stamp of tick k is k·h).
    pub fn step_ns(&self) -> u64 {
        (1e9 / self.sim.rate_hz).round() as u64
    }

    /// Ticks in the run: duration · rate, rounded.
    pub fn ticks(&self) -> u64 {
        (self.scenario.duration_s * self.sim.rate_hz).round() as u64
    }

    /// Where the recording goes: `recorder.out`, else `recordings/<name>-<unix time>.mcap`
    /// relative to the working directory.
    pub fn recording_path(&self, unix_time_s: u64) -> PathBuf {
        match &self.recorder.out {
            Some(p) => p.clone(),
            None => PathBuf::from("recordings").join(format!("{}-{unix_time_s}.mcap", self.scenario.name)),
        }
    }
}
