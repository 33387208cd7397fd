//! Known values for the ROS 2 interop tests, the same rule as `tests/python/fracsim_dds.py`.
//!
//! For tick `seq` the stamp is `seq · STEP_NS`, and the field at 1-based position `i` after
//! `stamp` and `seq` is
//! - float64: `i·1000 + seq·0.001` (the same two IEEE operations in Python give the same bits),
//! - uint16: `(7·seq + i) mod 4096`, uint32: `(3·seq + i) mod 2³²`, uint64: `5·seq + i`.

use fracsim_msgs::{
    BagleyTorvikState, Clock, Command, DacOutput, FaultStatus, HalfCarState, Message, MsdState,
    QuarterCarState, Reference, RoadInput, SimStatus, ThirdOrderState, Time, VdpState,
};

/// Tick length of the interop streams (ns): 1 ms, i.e. 1 kHz.
pub const STEP_NS: u64 = 1_000_000;

/// float64 field `i` of tick `seq`.
pub fn f(seq: u64, i: u32) -> f64 {
    f64::from(i) * 1000.0 + seq as f64 * 0.001
}

/// uint16 field `i` of tick `seq`.
pub fn u16_field(seq: u64, i: u32) -> u16 {
    ((seq.wrapping_mul(7).wrapping_add(u64::from(i))) % 4096) as u16
}

/// uint32 field `i` of tick `seq`.
pub fn u32_field(seq: u64, i: u32) -> u32 {
    (seq.wrapping_mul(3).wrapping_add(u64::from(i))) as u32
}

/// uint64 field `i` of tick `seq`.
pub fn u64_field(seq: u64, i: u32) -> u64 {
    seq.wrapping_mul(5).wrapping_add(u64::from(i))
}

/// int64 field `i` of tick `seq` (negative for most: the sign must survive the wire).
pub fn i64_field(seq: u64, i: u32) -> i64 {
    i64::from(i) - 5 * seq as i64
}

/// The stamp of tick `seq`.
pub fn stamp(seq: u64) -> Time {
    Time::from_tick(seq, STEP_NS)
}

/// A message of type `M` whose fields follow the pattern for tick `seq`.
pub trait Pattern: Message {
    /// The sample of tick `seq`.
    fn pattern(seq: u64) -> Self;
}

/// The `/clock` sample of tick `seq`.
pub fn clock(seq: u64) -> Clock {
    Clock { clock: stamp(seq) }
}

impl Pattern for RoadInput {
    fn pattern(seq: u64) -> Self {
        let (stamp, f) = (stamp(seq), |i| f(seq, i));
        Self { stamp, seq, u1: f(1), u2: f(2), du1: f(3), du2: f(4) }
    }
}

impl Pattern for HalfCarState {
    fn pattern(seq: u64) -> Self {
        let (stamp, f) = (stamp(seq), |i| f(seq, i));
        Self {
            stamp,
            seq,
            y_c: f(1),
            phi: f(2),
            y1: f(3),
            y2: f(4),
            dy_c: f(5),
            dphi: f(6),
            dy1: f(7),
            dy2: f(8),
            ddy_c: f(9),
            u1: f(10),
            u2: f(11),
            f1: f(12),
            f2: f(13),
        }
    }
}

impl Pattern for QuarterCarState {
    fn pattern(seq: u64) -> Self {
        let (stamp, f) = (stamp(seq), |i| f(seq, i));
        Self { stamp, seq, z_s: f(1), z_u: f(2), dz_s: f(3), dz_u: f(4), ddz_s: f(5), u: f(6), f: f(7) }
    }
}

impl Pattern for MsdState {
    fn pattern(seq: u64) -> Self {
        let (stamp, f) = (stamp(seq), |i| f(seq, i));
        Self { stamp, seq, y: f(1), dy: f(2), u: f(3), r: f(4) }
    }
}

impl Pattern for VdpState {
    fn pattern(seq: u64) -> Self {
        Self { stamp: stamp(seq), seq, x: f(seq, 1), y: f(seq, 2) }
    }
}

impl Pattern for DacOutput {
    fn pattern(seq: u64) -> Self {
        Self {
            stamp: stamp(seq),
            seq,
            code_x: u16_field(seq, 1),
            code_y: u16_field(seq, 2),
            volts_x: f(seq, 3),
            volts_y: f(seq, 4),
            clipped: u32_field(seq, 5),
        }
    }
}

impl Pattern for ThirdOrderState {
    fn pattern(seq: u64) -> Self {
        Self { stamp: stamp(seq), seq, x: f(seq, 1), dx: f(seq, 2), ddx: f(seq, 3) }
    }
}

impl Pattern for BagleyTorvikState {
    fn pattern(seq: u64) -> Self {
        Self { stamp: stamp(seq), seq, y: f(seq, 1), dy: f(seq, 2), ddy: f(seq, 3), f: f(seq, 4) }
    }
}

impl Pattern for Command {
    fn pattern(seq: u64) -> Self {
        Self { stamp: stamp(seq), seq, u1: f(seq, 1), u2: f(seq, 2) }
    }
}

impl Pattern for Reference {
    fn pattern(seq: u64) -> Self {
        Self { stamp: stamp(seq), seq, r: f(seq, 1) }
    }
}

impl Pattern for FaultStatus {
    fn pattern(seq: u64) -> Self {
        Self {
            stamp: stamp(seq),
            seq,
            road_dropped: u64_field(seq, 1),
            road_delayed: u64_field(seq, 2),
            road_stuck: u64_field(seq, 3),
            road_noisy: u64_field(seq, 4),
            command_dropped: u64_field(seq, 5),
            command_delayed: u64_field(seq, 6),
            command_stuck: u64_field(seq, 7),
            command_noisy: u64_field(seq, 8),
            command_saturated: u64_field(seq, 9),
            command_rate_limited: u64_field(seq, 10),
            state_dropped: u64_field(seq, 11),
            state_delayed: u64_field(seq, 12),
            state_stuck: u64_field(seq, 13),
            state_noisy: u64_field(seq, 14),
        }
    }
}

impl Pattern for SimStatus {
    fn pattern(seq: u64) -> Self {
        Self {
            stamp: stamp(seq),
            seq,
            overruns: u64_field(seq, 1),
            lateness_p50_us: f(seq, 2),
            lateness_p99_us: f(seq, 3),
            lateness_max_us: f(seq, 4),
            step_cost_us: f(seq, 5),
            rtf: f(seq, 6),
            stale_inputs: u64_field(seq, 7),
            dropped: u64_field(seq, 8),
            flags: u32_field(seq, 9),
            road_age_p50: i64_field(seq, 10),
            road_age_p99: i64_field(seq, 11),
            road_age_max: i64_field(seq, 12),
            road_held: u64_field(seq, 13),
            road_late: u64_field(seq, 14),
            road_lost: u64_field(seq, 15),
            road_resumed: u64_field(seq, 16),
            command_age_p50: i64_field(seq, 17),
            command_age_p99: i64_field(seq, 18),
            command_age_max: i64_field(seq, 19),
            command_held: u64_field(seq, 20),
            command_late: u64_field(seq, 21),
            command_lost: u64_field(seq, 22),
            command_resumed: u64_field(seq, 23),
            reference_age_p50: i64_field(seq, 24),
            reference_age_p99: i64_field(seq, 25),
            reference_age_max: i64_field(seq, 26),
            reference_held: u64_field(seq, 27),
            reference_late: u64_field(seq, 28),
            reference_lost: u64_field(seq, 29),
            reference_resumed: u64_field(seq, 30),
            dropped_state: u64_field(seq, 31),
            dropped_measured_state: u64_field(seq, 32),
            dropped_dac: u64_field(seq, 33),
            dropped_status: u64_field(seq, 34),
            dropped_fault_status: u64_field(seq, 35),
            dropped_clock: u64_field(seq, 36),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_matches_the_python_rule() {
        // The values tests/python/fracsim_dds.py prints for seq 1234 (same formulas).
        let d = DacOutput::pattern(1234);
        assert_eq!(
            (d.code_x, d.code_y, d.clipped),
            ((7 * 1234 + 1) % 4096, (7 * 1234 + 2) % 4096, 3 * 1234 + 5)
        );
        assert_eq!(d.volts_x, 3.0 * 1000.0 + 1234.0 * 0.001);
        let s = SimStatus::pattern(1234);
        assert_eq!((s.overruns, s.dropped, s.flags), (5 * 1234 + 1, 5 * 1234 + 8, 3 * 1234 + 9));
        assert_eq!((s.road_age_p50, s.reference_resumed), (10 - 5 * 1234, 5 * 1234 + 30));
        assert_eq!(stamp(1234), Time { sec: 1, nanosec: 234_000_000 });
    }
}
