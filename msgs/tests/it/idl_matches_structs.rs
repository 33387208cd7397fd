//! The `.msg` IDL in `msgs/msg/` and the Rust structs must not drift apart: same fields, same
//! types, same order (the order is the CDR wire layout a ROS 2 subscriber decodes).

use std::collections::BTreeSet;
use std::path::Path;

use crate::support::{shape_of, Shape};
use fracsim_msgs::*;

/// (type, name) pairs of a .msg text's fields, comments, blank lines and constants skipped.
fn parse_msg(text: &str) -> Vec<(String, String)> {
    lines_of(text)
        .filter(|(_, name, value)| value.is_none() && !name.is_empty())
        .map(|(ty, name, _)| (ty, name))
        .collect()
}

/// The constants `TYPE NAME=VALUE` of a .msg text, as (name, value).
fn constants_of(text: &str) -> Vec<(String, String)> {
    lines_of(text).filter_map(|(_, name, value)| value.map(|v| (name, v))).collect()
}

/// (type, name, constant value) of each line that is not blank or a comment.
fn lines_of(text: &str) -> impl Iterator<Item = (String, String, Option<String>)> + '_ {
    text.lines().map(|line| line.split('#').next().unwrap_or("").trim()).filter(|line| !line.is_empty()).map(
        |line| {
            let (ty, rest) =
                line.split_once(char::is_whitespace).unwrap_or_else(|| panic!("no field name in `{line}`"));
            let rest = rest.trim();
            match rest.split_once('=') {
                Some((name, value)) => {
                    (ty.to_string(), name.trim().to_string(), Some(value.trim().to_string()))
                }
                None => {
                    assert!(
                        !rest.contains(char::is_whitespace),
                        "defaults are not used in our IDL: `{line}`"
                    );
                    (ty.to_string(), rest.to_string(), None)
                }
            }
        },
    )
}

#[test]
fn sim_status_flag_constants_are_the_rust_ones() {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("msg/SimStatus.msg")).unwrap();
    let got: Vec<(String, u32)> =
        constants_of(&text).into_iter().map(|(name, value)| (name, value.parse().unwrap())).collect();
    let want = [
        ("FLAG_COMMAND_TIMEOUT", STATUS_FLAG_COMMAND_TIMEOUT),
        ("FLAG_DIVERGED", STATUS_FLAG_DIVERGED),
        ("FLAG_FINISHED", STATUS_FLAG_FINISHED),
        ("FLAG_FAILED", STATUS_FLAG_FAILED),
        ("FLAG_INPUT_HELD", STATUS_FLAG_INPUT_HELD),
        ("FLAG_INPUT_LOST", STATUS_FLAG_INPUT_LOST),
        ("FLAG_STOPPED", STATUS_FLAG_STOPPED),
        ("FLAG_OVERLOADED", STATUS_FLAG_OVERLOADED),
        ("FLAG_INPUT_STARVED", STATUS_FLAG_INPUT_STARVED),
    ];
    let want: Vec<(String, u32)> = want.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    assert_eq!(got, want, "SimStatus.msg's FLAG_* constants");
    assert!(text.lines().filter(|l| l.starts_with("uint32 FLAG_")).count() == want.len());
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
                Shape::Array(element, n) => match *element {
                    Shape::Primitive(p) => format!("{p}[{n}]"),
                    other => panic!("unexpected array of {other:?}"),
                },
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
    check::<BagleyTorvikState>(&mut seen);
    check::<Command>(&mut seen);
    check::<Reference>(&mut seen);
    check::<SimStatus>(&mut seen);
    check::<FaultStatus>(&mut seen);
    check::<ParameterChange>(&mut seen);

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
