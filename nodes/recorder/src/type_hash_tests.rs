//! RIHS01 hashes against the values ROS 2 (Humble-era rosidl, Jazzy) generated code publishes.
//!
//! The expected hashes are the ones ROS 2's generated type support reports (`ros2 topic info -v`
//! "Topic type hash"); each is quoted in several independent public sources, e.g. zenoh-pico
//! style C type tables (`CTYPE(ros_Time, "builtin_interfaces::msg::dds_::Time", "b1062…")`),
//! rmw_zenoh client modules captured with `ros2 topic info -v`, golden-hash C++ tests
//! (`CHECK_GOLDEN_HASH(Time, "RIHS01_b1062…")`), and rosbags 0.11's `Typestore.hash_rihs01`
//! with its ROS2_JAZZY store. Hashes are exact: no tolerance.

use super::*;
use fracsim_msgs::{
    BagleyTorvikState, Clock, Command, DacOutput, FaultStatus, HalfCarState, MsdState, QuarterCarState,
    Reference, RoadInput, SimStatus, ThirdOrderState, Time, VdpState,
};

const TIME_HASH: &str = "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197";
const CLOCK_HASH: &str = "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564";
const HEADER_HASH: &str = "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01";
const IMAGE_HASH: &str = "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47";
const POSE_WITH_COVARIANCE_HASH: &str =
    "RIHS01_9a7c0fd234b7f45c6098745ecccd773ca1085670e64107135397aee31c02e1bb";
const CAMERA_INFO_HASH: &str = "RIHS01_b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275";

const TIME_MSG: &str = "# seconds\nint32 sec\n\n# nanoseconds\nuint32 nanosec\n";
const HEADER_MSG: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const POINT_MSG: &str = "float64 x\nfloat64 y\nfloat64 z\n";
// Defaults as in the shipped geometry_msgs/Quaternion.msg: the hash leaves them out.
const QUATERNION_MSG: &str = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const POSE_MSG: &str = "Point position\nQuaternion orientation\n";
const ROI_MSG: &str = "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n";

#[test]
fn builtin_time_and_clock_match_the_published_hashes() {
    assert_eq!(type_hash_of::<Time>().unwrap(), TIME_HASH);
    assert_eq!(type_hash_of::<Clock>().unwrap(), CLOCK_HASH);
    // Comments and blank lines do not change the hash.
    assert_eq!(type_hash("builtin_interfaces/msg/Time", TIME_MSG, &[]).unwrap(), TIME_HASH);
}

#[test]
fn clock_json_is_the_canonical_text() {
    let clock = parse_msg("rosgraph_msgs/msg/Clock", "builtin_interfaces/Time clock\n").unwrap();
    let time = parse_msg("builtin_interfaces/msg/Time", TIME_MSG).unwrap();
    let json = type_description_json(&clock, &[time]);
    let field = |name: &str, id: u8, nested: &str| {
        format!(
            "{{\"name\": \"{name}\", \"type\": {{\"type_id\": {id}, \"capacity\": 0, \
             \"string_capacity\": 0, \"nested_type_name\": \"{nested}\"}}}}"
        )
    };
    let expected = format!(
        "{{\"type_description\": {{\"type_name\": \"rosgraph_msgs/msg/Clock\", \"fields\": [{}]}}, \
         \"referenced_type_descriptions\": [{{\"type_name\": \"builtin_interfaces/msg/Time\", \
         \"fields\": [{}, {}]}}]}}",
        field("clock", FIELD_TYPE_NESTED_TYPE, "builtin_interfaces/msg/Time"),
        field("sec", 6, ""),
        field("nanosec", 7, "")
    );
    assert_eq!(json, expected);
    assert_eq!(rihs01(&json), CLOCK_HASH);
}

#[test]
fn strings_sequences_arrays_and_nesting_match_published_hashes() {
    let time = ("builtin_interfaces/msg/Time", TIME_MSG);
    let header = ("std_msgs/msg/Header", HEADER_MSG);
    assert_eq!(type_hash(header.0, header.1, &[time]).unwrap(), HEADER_HASH);
    let image = "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n\
                 uint8 is_bigendian\nuint32 step\nuint8[] data\n";
    assert_eq!(type_hash("sensor_msgs/msg/Image", image, &[header, time]).unwrap(), IMAGE_HASH);
    // Same-package nested names (Point, Quaternion) and a fixed array; an unused definition
    // (Time) is ignored.
    let deps = [
        ("geometry_msgs/msg/Pose", POSE_MSG),
        ("geometry_msgs/msg/Point", POINT_MSG),
        ("geometry_msgs/msg/Quaternion", QUATERNION_MSG),
        time,
    ];
    let pwc = "Pose pose\nfloat64[36] covariance\n";
    assert_eq!(
        type_hash("geometry_msgs/msg/PoseWithCovariance", pwc, &deps).unwrap(),
        POSE_WITH_COVARIANCE_HASH
    );
    let camera_info = "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n\
                       float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n\
                       uint32 binning_y\nRegionOfInterest roi\n";
    let deps = [header, time, ("sensor_msgs/msg/RegionOfInterest", ROI_MSG)];
    assert_eq!(type_hash("sensor_msgs/msg/CameraInfo", camera_info, &deps).unwrap(), CAMERA_INFO_HASH);
}

#[test]
fn field_types_follow_field_type_msg() {
    let d = parse_msg(
        "p/msg/T",
        "string<=5 s\nwstring<=3[4] w\nint16[<=7] q\nchar c\nbyte b\nfloat32 f\nuint8 K=3\n",
    )
    .unwrap();
    let ids: Vec<(u8, u64, u64)> = d
        .fields
        .iter()
        .map(|f| (f.field_type.type_id, f.field_type.capacity, f.field_type.string_capacity))
        .collect();
    // Bounded string 21; bounded wstring 22 + array 48 = 70; int16 4 + bounded sequence 96 = 100;
    // char is uint8 (3); byte is octet (16); float32 is float (10); the constant is not a field.
    assert_eq!(ids, vec![(21, 0, 5), (70, 4, 3), (100, 7, 0), (3, 0, 0), (16, 0, 0), (10, 0, 0)]);
    let empty = parse_msg("p/msg/Empty", "# nothing\n").unwrap();
    assert_eq!(empty.fields.len(), 1);
    assert_eq!(empty.fields[0].name, EMPTY_MESSAGE_FIELD);
}

#[test]
fn bad_definitions_are_errors() {
    assert!(matches!(parse_msg("Time", "int32 sec\n"), Err(TypeHashError::BadTypeName { .. })));
    assert!(matches!(parse_msg("p/msg/T", "int32\n"), Err(TypeHashError::BadLine { .. })));
    assert!(matches!(parse_msg("p/msg/T", "int32[x] a\n"), Err(TypeHashError::BadLine { .. })));
    assert!(matches!(parse_msg("p/msg/T", "int32 9a\n"), Err(TypeHashError::BadLine { .. })));
    assert!(matches!(
        type_hash("p/msg/T", "q/Other o\n", &[]),
        Err(TypeHashError::MissingDefinition { missing, .. }) if missing == "q/msg/Other"
    ));
}

/// Our hash and the field names of our `.msg`, which must be the Rust struct's fields.
fn hash_and_fields<M: RosMessage + Default + serde::Serialize>() -> (String, Vec<String>) {
    let hash = type_hash_of::<M>().unwrap();
    let description = parse_msg(M::ROS_TYPE, M::MSG_DEFINITION).unwrap();
    let mut msg_fields: Vec<String> = description.fields.iter().map(|f| f.name.clone()).collect();
    let value = serde_json::to_value(M::default()).unwrap();
    let mut struct_fields: Vec<String> = value.as_object().unwrap().keys().cloned().collect();
    msg_fields.sort();
    struct_fields.sort();
    assert_eq!(msg_fields, struct_fields, "{}: .msg fields vs struct fields", M::ROS_TYPE);
    assert_eq!(
        description.fields[0].field_type.nested_type_name,
        Time::ROS_TYPE,
        "{}: stamp first",
        M::ROS_TYPE
    );
    (hash, msg_fields)
}

#[test]
fn every_fracsim_type_has_a_distinct_hash_from_its_msg() {
    let hashes = [
        hash_and_fields::<RoadInput>().0,
        hash_and_fields::<HalfCarState>().0,
        hash_and_fields::<QuarterCarState>().0,
        hash_and_fields::<MsdState>().0,
        hash_and_fields::<VdpState>().0,
        hash_and_fields::<DacOutput>().0,
        hash_and_fields::<ThirdOrderState>().0,
        hash_and_fields::<BagleyTorvikState>().0,
        hash_and_fields::<Command>().0,
        hash_and_fields::<Reference>().0,
        hash_and_fields::<SimStatus>().0,
        hash_and_fields::<FaultStatus>().0,
    ];
    for h in &hashes {
        assert!(h.starts_with(RIHS01_PREFIX) && h.len() == RIHS01_PREFIX.len() + 64, "{h}");
        assert!(h[RIHS01_PREFIX.len()..].bytes().all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase()));
    }
    let distinct: BTreeSet<&String> = hashes.iter().collect();
    assert_eq!(distinct.len(), hashes.len(), "ten types, ten hashes");
    // Every fracsim type refers to Time only; its hash is that of its own JSON with Time.
    let road = parse_msg(RoadInput::ROS_TYPE, RoadInput::MSG_DEFINITION).unwrap();
    let time = parse_msg(Time::ROS_TYPE, Time::MSG_DEFINITION).unwrap();
    assert_eq!(rihs01(&type_description_json(&road, &[time])), hashes[0]);
}
