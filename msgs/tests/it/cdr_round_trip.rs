//! Every message survives a CDR round trip, and its wire layout is what a ROS 2 peer expects:
//! the bytes produced by `cdr-encoding` (the encoder ros2-client uses) equal those of a small
//! independent CDR writer driven by the struct's field list.

use crate::support::{shape_of, Shape};
use byteorder::LittleEndian;
use fracsim_msgs::*;

/// Appends `bytes` (little-endian primitive of `size` bytes) after padding to `size` alignment,
/// as plain CDR does (alignment relative to the start of the payload).
fn put(buf: &mut Vec<u8>, size: usize, bytes: &[u8]) {
    while !buf.len().is_multiple_of(size) {
        buf.push(0);
    }
    buf.extend_from_slice(&bytes[..size]);
}

/// Independent CDR encoding of distinct values: field i gets value `seed + i` (seconds and
/// nanoseconds get their own values), so a swapped or misaligned field is caught.
fn encode_pattern(shape: &Shape, counter: &mut u64, buf: &mut Vec<u8>) {
    match shape {
        Shape::Primitive(p) => {
            *counter += 1;
            let c = *counter;
            match *p {
                "uint8" => put(buf, 1, &[(c % 251) as u8 + 1]),
                "int32" => put(buf, 4, &(c as i32).to_le_bytes()),
                "uint16" => put(buf, 2, &(c as u16).to_le_bytes()),
                "uint32" => put(buf, 4, &(c as u32).to_le_bytes()),
                "uint64" => put(buf, 8, &(c * 1_000_003).to_le_bytes()),
                "int64" => put(buf, 8, &(-(c as i64) * 1_000_033).to_le_bytes()),
                "float64" => put(buf, 8, &(c as f64 * 0.125 - 1.5).to_le_bytes()),
                other => panic!("type {other} not used by our messages"),
            }
        }
        Shape::Struct(_, fields) => {
            for (_, f) in fields {
                encode_pattern(f, counter, buf);
            }
        }
        // A fixed-size array: its elements one after the other, no length (unlike a sequence).
        Shape::Array(element, n) => {
            for _ in 0..*n {
                encode_pattern(element, counter, buf);
            }
        }
    }
}

fn round_trip<M: Message>() {
    let shape = shape_of(&M::default()).unwrap();
    let mut expected = Vec::new();
    encode_pattern(&shape, &mut 0, &mut expected);

    let (decoded, used) = cdr_encoding::from_bytes::<M, LittleEndian>(&expected).unwrap();
    assert_eq!(used, expected.len(), "{}: decoder consumed {used} of {} bytes", M::ROS_TYPE, expected.len());
    assert_ne!(decoded, M::default(), "{}: pattern decoded to the default", M::ROS_TYPE);
    let encoded = cdr_encoding::to_vec::<M, LittleEndian>(&decoded).unwrap();
    assert_eq!(encoded, expected, "{}: CDR layout differs from the field list", M::ROS_TYPE);
    let (again, _) = cdr_encoding::from_bytes::<M, LittleEndian>(&encoded).unwrap();
    assert_eq!(again, decoded);
}

#[test]
fn every_message_round_trips_with_the_ros2_layout() {
    round_trip::<RoadInput>();
    round_trip::<HalfCarState>();
    round_trip::<QuarterCarState>();
    round_trip::<MsdState>();
    round_trip::<VdpState>();
    round_trip::<DacOutput>();
    round_trip::<ThirdOrderState>();
    round_trip::<BagleyTorvikState>();
    round_trip::<Command>();
    round_trip::<Reference>();
    round_trip::<SimStatus>();
    round_trip::<FaultStatus>();
    round_trip::<ParameterChange>();
}

#[test]
fn hand_checked_layouts() {
    // RoadInput: sec @0, nanosec @4, seq @8, u1..du2 @16..48 → 48 bytes.
    let road =
        RoadInput { stamp: Time { sec: 2, nanosec: 5 }, seq: 7, u1: 0.5, u2: -0.25, du1: 1.0, du2: 2.0 };
    let bytes = cdr_encoding::to_vec::<_, LittleEndian>(&road).unwrap();
    assert_eq!(bytes.len(), 48);
    assert_eq!(&bytes[0..4], &2i32.to_le_bytes());
    assert_eq!(&bytes[4..8], &5u32.to_le_bytes());
    assert_eq!(&bytes[8..16], &7u64.to_le_bytes());
    assert_eq!(&bytes[16..24], &0.5f64.to_le_bytes());
    assert_eq!(&bytes[40..48], &2.0f64.to_le_bytes());
    // DacOutput: code_x @16, code_y @18, pad to 24, volts_x @24, volts_y @32, clipped @40 → 44.
    let dac = DacOutput {
        code_x: 0x0123,
        code_y: 0x0fff,
        volts_x: 1.5,
        volts_y: 3.3,
        clipped: 9,
        ..Default::default()
    };
    let bytes = cdr_encoding::to_vec::<_, LittleEndian>(&dac).unwrap();
    assert_eq!(bytes.len(), 44);
    assert_eq!(&bytes[16..18], &0x0123u16.to_le_bytes());
    assert_eq!(&bytes[18..20], &0x0fffu16.to_le_bytes());
    assert_eq!(&bytes[20..24], &[0, 0, 0, 0]);
    assert_eq!(&bytes[24..32], &1.5f64.to_le_bytes());
    assert_eq!(&bytes[40..44], &9u32.to_le_bytes());
    // SimStatus: flags (uint32) @80 is followed by padding to 88, where road_age_p50 (int64)
    // starts; 21 input fields of 8 bytes end at 256, then 6 drop counts at 304.
    let status = SimStatus {
        flags: 0x55,
        road_age_p50: -3,
        reference_resumed: 11,
        dropped_state: 12,
        dropped_clock: 13,
        ..Default::default()
    };
    let bytes = cdr_encoding::to_vec::<_, LittleEndian>(&status).unwrap();
    assert_eq!(bytes.len(), 304);
    assert_eq!(&bytes[80..84], &0x55u32.to_le_bytes());
    assert_eq!(&bytes[84..88], &[0, 0, 0, 0]);
    assert_eq!(&bytes[88..96], &(-3i64).to_le_bytes());
    assert_eq!(&bytes[248..256], &11u64.to_le_bytes());
    assert_eq!(&bytes[256..264], &12u64.to_le_bytes());
    assert_eq!(&bytes[296..304], &13u64.to_le_bytes());
    // Clock: just the time, 8 bytes.
    let clock = Clock { clock: Time { sec: 1, nanosec: 500_000_000 } };
    assert_eq!(cdr_encoding::to_vec::<_, LittleEndian>(&clock).unwrap().len(), 8);
}

#[test]
fn time_conversions() {
    let t = Time::from_tick(1_500, 1_000_000);
    assert_eq!(t, Time { sec: 1, nanosec: 500_000_000 });
    assert_eq!(t.as_nanos(), 1_500_000_000);
    assert!((t.as_secs_f64() - 1.5).abs() < 1e-12);
    assert_eq!(Time::from_nanos(u64::MAX).sec, i32::MAX);
}
