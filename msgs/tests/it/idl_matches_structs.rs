//! The `.msg` IDL in `msgs/msg/` and the Rust structs must not drift apart: same fields, same
//! types, same order (the order is the CDR wire layout a ROS 2 subscriber decodes).

use std::collections::BTreeSet;
use std::path::Path;

use crate::support::{shape_of, Shape};
use fracsim_msgs::*;

/// (type, name) pairs of a .msg text, comments and blank lines skipped.
fn parse_msg(text: &str) -> Vec<(String, String)> {
    text.lines()
        .map(|line| line.split('#').next().unwrap_or("").trim())
        .filter(|line| !line.is_empty())
        .map(|line| {
            let mut parts = line.split_whitespace();
            let ty = parts.next().unwrap().to_string();
            let name = parts.next().unwrap_or_else(|| panic!("no field name in `{line}`")).to_string();
            assert!(parts.next().is_none(), "constants/defaults are not used in our IDL: `{line}`");
            (ty, name)
        })
        .collect()
}

/// (type, name) pairs of a Rust message, with nested structs named by their ROS type.
fn rust_fields<M: Message>() -> Vec<(String, String)> {
    let Shape::Struct(_, fields) = shape_of(&M::default()).unwrap() else {
        panic!("{} is not a struct", M::ROS_TYPE)
    };
    fields
        .into_iter()
        .map(|(name, shape)| {
            let ty = match shape {
                Shape::Primitive(p) => p.to_string(),
                Shape::Struct("Time", _) => "builtin_interfaces/Time".to_string(),
                Shape::Struct(other, _) => panic!("unexpected nested struct {other}"),
            };
            (ty, name.to_string())
        })
        .collect()
}

fn check<M: Message>(seen: &mut BTreeSet<String>) {
    let short = M::ROS_TYPE.strip_prefix("fracsim_msgs/msg/").expect("our package");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("msg").join(format!("{short}.msg"));
    let file = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(file, M::MSG_DEFINITION, "{short}: MSG_DEFINITION is not the shipped file");
    let idl = parse_msg(&file);
    assert_eq!(idl, rust_fields::<M>(), "{short}: msg/{short}.msg and the Rust struct differ");
    assert_eq!(
        &idl[..2],
        &[("builtin_interfaces/Time".into(), "stamp".into()), ("uint64".into(), "seq".into())]
    );
    assert_eq!(dds_type_name(M::ROS_TYPE).unwrap(), format!("fracsim_msgs::msg::dds_::{short}_"));
    assert!(M::TOPIC.starts_with("/fracsim/"), "{short}: topic {}", M::TOPIC);
    seen.insert(short.to_string());
}

#[test]
fn every_msg_file_matches_its_struct() {
    let mut seen = BTreeSet::new();
    check::<RoadInput>(&mut seen);
    check::<HalfCarState>(&mut seen);
    check::<QuarterCarState>(&mut seen);
    check::<MsdState>(&mut seen);
    check::<VdpState>(&mut seen);
    check::<DacOutput>(&mut seen);
    check::<ThirdOrderState>(&mut seen);
    check::<Command>(&mut seen);
    check::<Reference>(&mut seen);
    check::<SimStatus>(&mut seen);
    check::<FaultStatus>(&mut seen);

    // No orphan .msg file without a Rust type, and the CMake list names every file.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("msg");
    let files: BTreeSet<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "msg"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, seen, "msg/ holds files without a Rust type (or the reverse)");
    let cmake =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("CMakeLists.txt")).unwrap();
    for name in &files {
        assert!(
            cmake.contains(&format!("\"msg/{name}.msg\"")),
            "CMakeLists.txt does not list msg/{name}.msg"
        );
    }
}

#[test]
fn topics_are_unique_and_follow_the_contract() {
    let topics = fracsim_msgs::TOPICS;
    let unique: BTreeSet<_> = topics.iter().collect();
    assert_eq!(unique.len(), topics.len());
    assert_eq!(service_name(HalfCarState::TOPIC), "fracsim/half_car/state");
    assert_eq!(dds_topic_name(CLOCK_TOPIC), "rt/clock");
    assert_eq!(dds_type_name(Clock::ROS_TYPE).unwrap(), "rosgraph_msgs::msg::dds_::Clock_");
    assert_eq!(dds_type_name("no_slashes"), None);
}

#[test]
fn ros2msg_schema_lists_dependencies_after_separator() {
    let schema = ros2msg_schema::<RoadInput>();
    let separator = "=".repeat(80);
    let (head, tail) = schema.split_once(&format!("\n{separator}\n")).expect("separator line");
    assert!(head.starts_with("# Road") && head.ends_with("float64 du2"));
    assert_eq!(tail, "MSG: builtin_interfaces/msg/Time\nint32 sec\nuint32 nanosec\n");
    let clock = ros2msg_schema::<Clock>();
    assert!(clock.starts_with("builtin_interfaces/Time clock\n"));
}
