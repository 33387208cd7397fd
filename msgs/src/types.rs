//! The message types of DESIGN §9, one fixed-size struct each.

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

use crate::state::state_message_impls;
use crate::{Message, RosMessage, Time};

/// `RosMessage` (type name and definition from `msg/<Type>.msg`) and `Message` (default topic;
/// header from the `stamp` and `seq` fields) of one of our message structs.
macro_rules! message_impls {
    ($t:ident, $topic:literal) => {
        message_impls!($t, $topic, false);
    };
    ($t:ident, $topic:literal, $keeps_last:literal) => {
        impl RosMessage for $t {
            const ROS_TYPE: &'static str = concat!("fracsim_msgs/msg/", stringify!($t));
            const MSG_DEFINITION: &'static str = include_str!(concat!("../msg/", stringify!($t), ".msg"));
        }

        impl Message for $t {
            const TOPIC: &'static str = $topic;
            const KEEPS_LAST: bool = $keeps_last;
            fn stamp(&self) -> Time {
                self.stamp
            }
            fn seq(&self) -> u64 {
                self.seq
            }
            fn set_header(&mut self, stamp: Time, seq: u64) {
                self.stamp = stamp;
                self.seq = seq;
            }
        }
    };
}

/// `SimStatus.flags` bit: no command arrived within the timeout; the safe force is applied.
pub const STATUS_FLAG_COMMAND_TIMEOUT: u32 = 1;
/// `SimStatus.flags` bit: the state became non-finite or left its bound; the run stopped.
pub const STATUS_FLAG_DIVERGED: u32 = 1 << 1;
/// `SimStatus.flags` bit: the run reached its configured duration.
pub const STATUS_FLAG_FINISHED: u32 = 1 << 2;
/// `SimStatus.flags` bit: the sim stopped on an error (an input that never came in lockstep, an
/// invalid input, a transport failure); this is its final status.
pub const STATUS_FLAG_FAILED: u32 = 1 << 3;
/// `SimStatus.flags` bit (sticky): at some tick an input's own sample had not arrived and the
/// newest earlier one was held (zero-order hold); the `*_held` fields count the ticks.
pub const STATUS_FLAG_INPUT_HELD: u32 = 1 << 4;
/// `SimStatus.flags` bit (sticky): an input went silent for `sim.input_lost_ms` at some point
/// (its publisher stopped or went away); the `*_lost` / `*_resumed` fields count the events.
pub const STATUS_FLAG_INPUT_LOST: u32 = 1 << 5;
/// `SimStatus.flags` bit: the sim was stopped (SIGINT, SIGTERM, SIGHUP) before its last tick;
/// this is its final status and the run is incomplete.
pub const STATUS_FLAG_STOPPED: u32 = 1 << 6;
/// `SimStatus.flags` bit (sticky): the loop missed more deadlines than its budget allows
/// (`sim.max_overrun_fraction`, `sim.max_lateness_ms`). With `sim.overload = "fail"` the run
/// stops there (FAILED is set too); with `"count"` it goes on and the flag says so.
pub const STATUS_FLAG_OVERLOADED: u32 = 1 << 7;
/// `SimStatus.flags` bit (sticky): an input's own sample was missing at more ticks than
/// `sim.max_held_fraction` of the run allows (its publisher was away or late): the plant ran on
/// held inputs. With `sim.overload = "fail"` the run stops there (FAILED is set too).
pub const STATUS_FLAG_INPUT_STARVED: u32 = 1 << 8;
/// The `SimStatus.flags` bits that mark a sim's final status: nodes and the recorder stop on it.
pub const STATUS_FLAGS_FINAL: u32 =
    STATUS_FLAG_DIVERGED | STATUS_FLAG_FINISHED | STATUS_FLAG_FAILED | STATUS_FLAG_STOPPED;

/// Road displacements under the front and rear wheels (m) and their rates (m/s).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::RoadInput")]
#[repr(C)]
pub struct RoadInput {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// Front road displacement (m).
    pub u1: f64,
    /// Rear road displacement (m).
    pub u2: f64,
    /// Front road rate (m/s).
    pub du1: f64,
    /// Rear road rate (m/s).
    pub du2: f64,
}

message_impls!(RoadInput, "/fracsim/road");

/// Half-car (4 DOF, fractional tyre damping) state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::HalfCarState")]
#[repr(C)]
pub struct HalfCarState {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// Body bounce at the centre of mass (m).
    pub y_c: f64,
    /// Body pitch (rad).
    pub phi: f64,
    /// Front wheel displacement (m).
    pub y1: f64,
    /// Rear wheel displacement (m).
    pub y2: f64,
    /// Bounce rate (m/s).
    pub dy_c: f64,
    /// Pitch rate (rad/s).
    pub dphi: f64,
    /// Front wheel rate (m/s).
    pub dy1: f64,
    /// Rear wheel rate (m/s).
    pub dy2: f64,
    /// Body acceleration (m/s²).
    pub ddy_c: f64,
    /// Front road input (m).
    pub u1: f64,
    /// Rear road input (m).
    pub u2: f64,
    /// Front actuator force (N).
    pub f1: f64,
    /// Rear actuator force (N).
    pub f2: f64,
}

message_impls!(HalfCarState, "/fracsim/half_car/state", true);
state_message_impls!(HalfCarState, [y_c, phi, y1, y2, dy_c, dphi, dy1, dy2, ddy_c, u1, u2, f1, f2]);

/// Quarter-car (2 DOF) state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::QuarterCarState")]
#[repr(C)]
pub struct QuarterCarState {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// Sprung mass displacement (m).
    pub z_s: f64,
    /// Unsprung mass displacement (m).
    pub z_u: f64,
    /// Sprung mass rate (m/s).
    pub dz_s: f64,
    /// Unsprung mass rate (m/s).
    pub dz_u: f64,
    /// Sprung mass acceleration (m/s²).
    pub ddz_s: f64,
    /// Road input (m).
    pub u: f64,
    /// Actuator force (N).
    pub f: f64,
}

message_impls!(QuarterCarState, "/fracsim/quarter_car/state", true);
state_message_impls!(QuarterCarState, [z_s, z_u, dz_s, dz_u, ddz_s, u, f]);

/// Mass–spring–damper state (seed 001).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::MsdState")]
#[repr(C)]
pub struct MsdState {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// Position (m).
    pub y: f64,
    /// Velocity (m/s).
    pub dy: f64,
    /// Applied force (N).
    pub u: f64,
    /// Reference position (m).
    pub r: f64,
}

message_impls!(MsdState, "/fracsim/msd/state", true);
state_message_impls!(MsdState, [y, dy, u, r]);

/// Fractional Van der Pol oscillator state (seed 002).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::VdpState")]
#[repr(C)]
pub struct VdpState {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// First state x.
    pub x: f64,
    /// Second state y.
    pub y: f64,
}

message_impls!(VdpState, "/fracsim/vdp/state", true);
state_message_impls!(VdpState, [x, y]);

/// Van der Pol state as the paper's 12-bit, 0–3.3 V DAC would output it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::DacOutput")]
#[repr(C)]
pub struct DacOutput {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// DAC code of x (0..=4095).
    pub code_x: u16,
    /// DAC code of y (0..=4095).
    pub code_y: u16,
    /// Output voltage of x (V).
    pub volts_x: f64,
    /// Output voltage of y (V).
    pub volts_y: f64,
    /// Samples clamped to the DAC range since start.
    pub clipped: u32,
}

message_impls!(DacOutput, "/fracsim/vdp/dac");

/// What the sim's fault injection (`[faults]`) has done since the run started, published with
/// each [`SimStatus`] while faults are set.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::FaultStatus")]
#[repr(C)]
pub struct FaultStatus {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample (that of the status it goes with).
    pub seq: u64,
    /// Road samples discarded by the dropout (an earlier one held).
    pub road_dropped: u64,
    /// Ticks whose road came from an earlier sample by the delay.
    pub road_delayed: u64,
    /// Ticks the road input was stuck.
    pub road_stuck: u64,
    /// Road samples with noise added.
    pub road_noisy: u64,
    /// Commands discarded by the dropout (an earlier one held).
    pub command_dropped: u64,
    /// Ticks whose command came from an earlier sample by the delay.
    pub command_delayed: u64,
    /// Ticks the command was stuck.
    pub command_stuck: u64,
    /// Commands with noise added.
    pub command_noisy: u64,
    /// Ticks the saturation clamped a force.
    pub command_saturated: u64,
    /// Ticks the rate limit slowed a force.
    pub command_rate_limited: u64,
    /// Measured states discarded by the dropout (an earlier one held).
    pub state_dropped: u64,
    /// Ticks whose measured state came from an earlier tick by the delay.
    pub state_delayed: u64,
    /// Ticks the measured state was stuck.
    pub state_stuck: u64,
    /// Measured states with noise added.
    pub state_noisy: u64,
}

message_impls!(FaultStatus, "/fracsim/faults");

/// Third-order parametric oscillator state (seed 003).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::ThirdOrderState")]
#[repr(C)]
pub struct ThirdOrderState {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// Displacement x.
    pub x: f64,
    /// First derivative x'.
    pub dx: f64,
    /// Second derivative x''.
    pub ddx: f64,
}

message_impls!(ThirdOrderState, "/fracsim/third_order/state", true);
state_message_impls!(ThirdOrderState, [x, dx, ddx]);

/// Bagley–Torvik oscillator state: m ÿ + c D^β y + k y = f.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::BagleyTorvikState")]
#[repr(C)]
pub struct BagleyTorvikState {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// Position y (m).
    pub y: f64,
    /// Velocity ẏ (m/s).
    pub dy: f64,
    /// Acceleration ÿ (m/s²).
    pub ddy: f64,
    /// Forcing f (N).
    pub f: f64,
}

message_impls!(BagleyTorvikState, "/fracsim/bagley_torvik/state", true);
state_message_impls!(BagleyTorvikState, [y, dy, ddy, f]);

/// Actuator forces from the controller (N); single-input plants use u1.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::Command")]
#[repr(C)]
pub struct Command {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// First (front) actuator force (N).
    pub u1: f64,
    /// Second (rear) actuator force (N).
    pub u2: f64,
}

message_impls!(Command, "/fracsim/command");

/// Reference position for the controller (m).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::Reference")]
#[repr(C)]
pub struct Reference {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// Reference (m).
    pub r: f64,
}

message_impls!(Reference, "/fracsim/reference");

/// Health of the sim node's fixed-rate loop, published at 10 Hz; one per seq, except that the
/// final status of a run stopped right after a periodic status repeats that status's seq.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::SimStatus")]
#[repr(C)]
pub struct SimStatus {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Tick index of the sample.
    pub seq: u64,
    /// Ticks that started after their deadline.
    pub overruns: u64,
    /// Median tick start lateness (µs).
    pub lateness_p50_us: f64,
    /// 99th percentile tick start lateness (µs).
    pub lateness_p99_us: f64,
    /// Largest tick start lateness (µs).
    pub lateness_max_us: f64,
    /// Mean cost of one model step (µs).
    pub step_cost_us: f64,
    /// Real-time factor (simulated / wall time).
    pub rtf: f64,
    /// Ticks at which some input's own sample had not arrived (it was held).
    pub stale_inputs: u64,
    /// Samples the sim's publishers dropped on the way to slow consumers (all topics; per topic
    /// in `dropped_state` ... `dropped_clock`).
    pub dropped: u64,
    /// Bit flags, see the `STATUS_FLAG_*` constants.
    pub flags: u32,
    /// Median age (ticks, run so far) of the road input (`/fracsim/road`, the sample of tick k+1 for step k → k+1) applied: due tick − seq.
    pub road_age_p50: i64,
    /// 99th percentile age (ticks) of the road sample applied.
    pub road_age_p99: i64,
    /// Largest age (ticks) of the road sample applied.
    pub road_age_max: i64,
    /// Ticks whose own road sample had not arrived: the newest earlier one was held.
    pub road_held: u64,
    /// Road samples that arrived after their tick had passed (never applied for it).
    pub road_late: u64,
    /// Times the road input went silent for `sim.input_lost_ms`.
    pub road_lost: u64,
    /// Times a lost road input came back.
    pub road_resumed: u64,
    /// Median age (ticks, run so far) of the command (`/fracsim/command`, Command k for step k → k+1) applied: due tick − seq.
    pub command_age_p50: i64,
    /// 99th percentile age (ticks) of the command sample applied.
    pub command_age_p99: i64,
    /// Largest age (ticks) of the command sample applied.
    pub command_age_max: i64,
    /// Ticks whose own command sample had not arrived: the newest earlier one was held.
    pub command_held: u64,
    /// Command samples that arrived after their tick had passed (never applied for it).
    pub command_late: u64,
    /// Times the command input went silent for `sim.input_lost_ms`.
    pub command_lost: u64,
    /// Times a lost command input came back.
    pub command_resumed: u64,
    /// Median age (ticks, run so far) of the reference (`/fracsim/reference`, Reference k for step k → k+1) applied: due tick − seq.
    pub reference_age_p50: i64,
    /// 99th percentile age (ticks) of the reference sample applied.
    pub reference_age_p99: i64,
    /// Largest age (ticks) of the reference sample applied.
    pub reference_age_max: i64,
    /// Ticks whose own reference sample had not arrived: the newest earlier one was held.
    pub reference_held: u64,
    /// Reference samples that arrived after their tick had passed (never applied for it).
    pub reference_late: u64,
    /// Times the reference input went silent for `sim.input_lost_ms`.
    pub reference_lost: u64,
    /// Times a lost reference input came back.
    pub reference_resumed: u64,
    /// Of `dropped`: samples of the model's state (`/fracsim/<model>/state`) its publisher
    /// could not deliver.
    pub dropped_state: u64,
    /// Of `dropped`: samples of the measured state (with `[faults.state]`).
    pub dropped_measured_state: u64,
    /// Of `dropped`: samples of the DAC output (vdp).
    pub dropped_dac: u64,
    /// Of `dropped`: earlier statuses.
    pub dropped_status: u64,
    /// Of `dropped`: fault counts (`/fracsim/faults`).
    pub dropped_fault_status: u64,
    /// Of `dropped`: `/clock` samples (ROS 2 only; keep-last 1, best-effort).
    pub dropped_clock: u64,
}

message_impls!(SimStatus, "/fracsim/status");

/// [`ParameterChange::node`]: the road node.
pub const PARAMETER_NODE_ROAD: u8 = 1;
/// [`ParameterChange::node`]: the controller node.
pub const PARAMETER_NODE_CONTROLLER: u8 = 2;
/// Longest parameter name a [`ParameterChange`] carries (bytes).
pub const PARAMETER_NAME_BYTES: usize = 32;
/// Most values a [`ParameterChange`] carries (a double array's length).
pub const PARAMETER_VALUES: usize = 16;

/// A ROS 2 parameter change a node applied, stamped with the first tick computed with it: the
/// record of what was changed while running, and when.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::ParameterChange")]
#[repr(C)]
pub struct ParameterChange {
    /// Simulation time of the first tick computed with the new value.
    pub stamp: Time,
    /// That tick.
    pub seq: u64,
    /// Which node: [`PARAMETER_NODE_ROAD`] or [`PARAMETER_NODE_CONTROLLER`].
    pub node: u8,
    /// The parameter's name, ASCII, zero-padded.
    pub name: [u8; PARAMETER_NAME_BYTES],
    /// How many of `value` hold the new value (1 for a double).
    pub count: u8,
    /// The new value.
    pub value: [f64; PARAMETER_VALUES],
}

message_impls!(ParameterChange, "/fracsim/parameters");

impl ParameterChange {
    /// A change of `name` (truncated to [`PARAMETER_NAME_BYTES`]) to `values` (the first
    /// [`PARAMETER_VALUES`]) by `node`, at tick `seq` stamped `stamp`.
    pub fn new(node: u8, name: &str, values: &[f64], stamp: Time, seq: u64) -> Self {
        let mut msg = Self { stamp, seq, node, ..Self::default() };
        let bytes = name.as_bytes();
        let n = bytes.len().min(PARAMETER_NAME_BYTES);
        msg.name[..n].copy_from_slice(&bytes[..n]);
        let count = values.len().min(PARAMETER_VALUES);
        msg.value[..count].copy_from_slice(&values[..count]);
        msg.count = count as u8;
        msg
    }

    /// The name, up to its first zero byte.
    pub fn name(&self) -> String {
        let end = self.name.iter().position(|&b| b == 0).unwrap_or(PARAMETER_NAME_BYTES);
        String::from_utf8_lossy(&self.name[..end]).into_owned()
    }

    /// The new value's `count` entries.
    pub fn values(&self) -> &[f64] {
        &self.value[..usize::from(self.count).min(PARAMETER_VALUES)]
    }
}
