//! `builtin_interfaces/Time` and the simulation clock message.

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

use crate::RosMessage;

/// Nanoseconds in one second.
pub const NANOS_PER_SECOND: u64 = 1_000_000_000;

/// `builtin_interfaces/Time`: seconds and nanoseconds since the start of simulation time.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, ZeroCopySend,
)]
#[type_name("fracsim_msgs::Time")]
#[repr(C)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds within the second, `0..1e9`.
    pub nanosec: u32,
}

impl Time {
    /// Time from a nanosecond count (saturating at `i32::MAX` seconds).
    pub fn from_nanos(nanos: u64) -> Self {
        let sec = (nanos / NANOS_PER_SECOND).min(i32::MAX as u64) as i32;
        Self { sec, nanosec: (nanos % NANOS_PER_SECOND) as u32 }
    }

    /// Time of tick `seq` for a fixed step of `step_ns` nanoseconds.
    pub fn from_tick(seq: u64, step_ns: u64) -> Self {
        Self::from_nanos(seq.saturating_mul(step_ns))
    }

    /// Total nanoseconds (negative seconds clamp to zero).
    pub fn as_nanos(&self) -> u64 {
        (self.sec.max(0) as u64) * NANOS_PER_SECOND + self.nanosec as u64
    }

    /// Time in seconds as a float.
    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

impl RosMessage for Time {
    const ROS_TYPE: &'static str = "builtin_interfaces/msg/Time";
    const MSG_DEFINITION: &'static str = "int32 sec\nuint32 nanosec\n";
    const DEPENDENCIES: &'static [(&'static str, &'static str)] = &[];
}

/// `rosgraph_msgs/Clock`: the simulation time published on `/clock` for `use_sim_time` consumers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("fracsim_msgs::Clock")]
#[repr(C)]
pub struct Clock {
    /// Current simulation time.
    pub clock: Time,
}

impl RosMessage for Clock {
    const ROS_TYPE: &'static str = "rosgraph_msgs/msg/Clock";
    const MSG_DEFINITION: &'static str = "builtin_interfaces/Time clock\n";
}
