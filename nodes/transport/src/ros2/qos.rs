//! QoS of our ROS 2 topics (DESIGN §6).
//!
//! - State and sensor streams: best-effort, keep-last 5 (like ROS 2's `SensorDataQoS`): a lost
//!   sample is superseded by the next one a millisecond later, so retransmitting it is useless.
//! - Commands (`Command`, `Reference`): reliable, keep-last 10: a controller's output must arrive.
//! - `/clock`: best-effort, keep-last 1, like rclcpp's `ClockQoS` (what `use_sim_time` nodes
//!   subscribe with). Only the newest time matters; a reliable /clock at 1 kHz would make the
//!   writer resend stale times and, as a reliable writer, hold its history for slow readers.
//!
//! Every topic is volatile: late joiners get nothing old (a state sample from before they joined
//! is not worth replaying).
//!
//! Measured on our 2-core VM at 1 kHz: the writer's keep-last depth is also RustDDS's buffer
//! between `write` and its event-loop thread, so a stall of that thread longer than `depth` ticks
//! loses samples — 0–5 % of a best-effort stream with depth 5 (none with depth 50 in the same
//! runs), 5–20 % of `/clock` with depth 1. A node that must not lose state samples can pass a
//! deeper [`TopicQos`]. Readers keep as many samples as their channel holds (see
//! `Ros2Node::create_subscriber`).

use std::time::Duration;

use fracsim_msgs::{Command, Reference, RosMessage};
use ros2_client::{
    qos::{Durability, History, Reliability, WhenFull},
    QosProfile,
};

/// History depth of state/sensor topics.
pub const STATE_DEPTH: usize = 5;
/// History depth of command topics.
pub const COMMAND_DEPTH: usize = 10;
/// History depth of `/clock`.
pub const CLOCK_DEPTH: usize = 1;
/// How long a reliable DDS write may wait for room in the writer's window (on the DDS thread,
/// never on the real-time thread).
pub const RELIABLE_WRITE_WAIT_MS: u64 = 100;

pub use crate::config::Delivery;

/// The QoS of one topic: delivery and keep-last depth (always volatile).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicQos {
    /// Best-effort or reliable.
    pub delivery: Delivery,
    /// Keep-last history depth (≥ 1).
    pub depth: usize,
}

impl TopicQos {
    /// State/sensor streams: best-effort, keep-last 5.
    pub const STATE: Self = Self { delivery: Delivery::BestEffort, depth: STATE_DEPTH };
    /// Commands: reliable, keep-last 10.
    pub const COMMAND: Self = Self { delivery: Delivery::Reliable, depth: COMMAND_DEPTH };
    /// `/clock`: best-effort, keep-last 1.
    pub const CLOCK: Self = Self { delivery: Delivery::BestEffort, depth: CLOCK_DEPTH };

    /// The QoS DESIGN §6 gives a message type: [`Self::COMMAND`] for `Command` and `Reference`,
    /// [`Self::CLOCK`] for `rosgraph_msgs/msg/Clock`, [`Self::STATE`] for everything else.
    pub fn for_type<M: RosMessage>() -> Self {
        match M::ROS_TYPE {
            t if t == Command::ROS_TYPE || t == Reference::ROS_TYPE => Self::COMMAND,
            t if t == fracsim_msgs::Clock::ROS_TYPE => Self::CLOCK,
            _ => Self::STATE,
        }
    }

    /// [`Self::for_type`] with the state/sensor streams (everything but commands and `/clock`)
    /// delivered as `streams` says ([`crate::config::Ros2Config::stream_delivery`]): lockstep
    /// makes them reliable, since there a lost state stalls the controller, a lost road sample
    /// the sim, a lost final status the nodes waiting for it, and any loss the recording.
    pub fn for_type_with<M: RosMessage>(streams: Delivery) -> Self {
        match Self::for_type::<M>() {
            Self::STATE => Self { delivery: streams, ..Self::STATE },
            other => other,
        }
    }

    /// What a DDS writer of this QoS actually offers with `[transport.ros2] history_depth`: the
    /// keep-last depth is at least the history depth (see `Ros2Node::create_publisher`).
    pub fn offered(self, history_depth: usize) -> Self {
        Self { depth: self.depth.max(history_depth), ..self }
    }

    /// The ros2-client profile: volatile, keep-last `depth` (at least 1), reliable writes wait
    /// at most [`RELIABLE_WRITE_WAIT_MS`] for window space.
    pub fn profile(&self) -> QosProfile {
        let reliability = match self.delivery {
            Delivery::BestEffort => Reliability::BestEffort,
            Delivery::Reliable => Reliability::Reliable {
                when_full: WhenFull::Wait(Duration::from_millis(RELIABLE_WRITE_WAIT_MS)),
            },
        };
        QosProfile::subscription_default()
            .reliability(reliability)
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: self.depth.max(1) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fracsim_msgs::{Clock, HalfCarState, SimStatus};

    #[test]
    fn design_qos_per_type() {
        assert_eq!(TopicQos::for_type::<Command>(), TopicQos::COMMAND);
        assert_eq!(TopicQos::for_type::<Reference>(), TopicQos::COMMAND);
        assert_eq!(TopicQos::for_type::<HalfCarState>(), TopicQos::STATE);
        assert_eq!(TopicQos::for_type::<SimStatus>(), TopicQos::STATE);
        assert_eq!(TopicQos::for_type::<Clock>(), TopicQos::CLOCK);
    }

    #[test]
    fn reliable_streams_change_only_the_state_class() {
        let reliable = |q: TopicQos| q.delivery == Delivery::Reliable;
        assert!(reliable(TopicQos::for_type_with::<HalfCarState>(Delivery::Reliable)));
        assert!(reliable(TopicQos::for_type_with::<SimStatus>(Delivery::Reliable)));
        assert_eq!(TopicQos::for_type_with::<HalfCarState>(Delivery::BestEffort), TopicQos::STATE);
        assert_eq!(TopicQos::for_type_with::<Command>(Delivery::BestEffort), TopicQos::COMMAND);
        assert_eq!(TopicQos::for_type_with::<Clock>(Delivery::Reliable), TopicQos::CLOCK);
        assert_eq!(TopicQos::for_type_with::<HalfCarState>(Delivery::Reliable).depth, STATE_DEPTH);
    }

    #[test]
    fn profiles_are_volatile_keep_last() {
        let p = TopicQos::COMMAND.profile();
        assert!(matches!(p.reliability, Reliability::Reliable { .. }));
        assert_eq!(p.durability, Durability::Volatile);
        assert_eq!(p.history, History::KeepLast { depth: 10 });
        let p = TopicQos::STATE.profile();
        assert_eq!(p.reliability, Reliability::BestEffort);
        assert_eq!(p.history, History::KeepLast { depth: 5 });
        // A zero depth would be an invalid DDS history; it is raised to 1.
        let p = TopicQos { delivery: Delivery::BestEffort, depth: 0 }.profile();
        assert_eq!(p.history, History::KeepLast { depth: 1 });
    }
}
