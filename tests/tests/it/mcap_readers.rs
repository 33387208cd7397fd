//! Every scenario's recording read by independent MCAP readers.
//!
//! For each `launch-scripts/scenarios/*.toml`: run the real graph (node processes, lockstep at
//! pace max, a short duration) with a second, independent iceoryx2 subscriber on every topic
//! beside the recorder; decode the file here with the mcap crate and our own structs and
//! require it to hold exactly what that subscriber received (what the nodes published), then run `tests/python/mcap_check.py`, which decodes
//! it again with the reference Python reader (`mcap` + `mcap_ros2`) and with `rosbags`
//! (AnyReader on the bare file and on a rosbag2 directory built from the file's own `rosbag2`
//! metadata record) and requires every message to be equal — ints exactly, floats bit for bit —
//! plus counts, `topic_type_hash` (ours == rosbags' own RIHS01 of the schema text) and the
//! `serialized_metadata` YAML. See the script for the full list.
//!
//! The interpreter is `$FRACSIM_PYTHON` or `<repo>/.venv/bin/python` with
//! `tests/python/requirements.txt` installed; the tests fail (not skip) without it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command as Process;

use byteorder::LittleEndian;
use fracsim_msgs::{FaultStatus, Message, RosMessage, SimStatus, STATUS_FLAG_FINISHED};
use fracsim_recorder::sink::{CDR_LE_HEADER, PROFILE, TYPE_HASH_METADATA_KEY};
use fracsim_recorder::type_hash::type_hash_of;
use fracsim_tests::graph::{repo_root, GraphRun};
use fracsim_tests::iox_tap::IoxTap;
use serde_json::{json, Value};

/// Simulated seconds per run: ≥ 100 ticks at the slowest scenario rate, a few hundred
/// milliseconds of wall time per graph at pace max.
const DURATION_S: f64 = 0.5;

/// The scenarios in launch-scripts/scenarios (checked against the directory below).
const SCENARIOS: [&str; 11] = [
    "bagley-torvik",
    "half-car",
    "msd-open-loop",
    "msd-pid",
    "msd-square-wave",
    "msd-state-feedback",
    "quarter-car-active",
    "quarter-car-faults",
    "quarter-car-passive",
    "third-order",
    "vdp",
];

fn python() -> PathBuf {
    fracsim_tests::graph::python("the MCAP reader tests (mcap, mcap-ros2-support, rosbags)")
}

/// Decodes one payload as `M` (after the little-endian CDR header) into JSON.
fn decode<M: Message>(data: &[u8]) -> Value {
    assert_eq!(data[..4], CDR_LE_HEADER, "{}: encapsulation header", M::ROS_TYPE);
    let (msg, _) = cdr_encoding::from_bytes::<M, LittleEndian>(&data[4..]).unwrap();
    serde_json::to_value(msg).unwrap()
}

/// Our decode and RIHS01 hash of a payload of the fracsim type named `type_name`, if it is one
/// of ours (every type of the one list).
macro_rules! by_type_name {
    ($($t:ty),*) => {
        fn decode_named(type_name: &str, data: &[u8]) -> Option<Value> {
            $(if type_name == <$t as RosMessage>::ROS_TYPE {
                return Some(decode::<$t>(data));
            })*
            None
        }

        fn hash_of_named(type_name: &str) -> Option<String> {
            $(if type_name == <$t as RosMessage>::ROS_TYPE {
                return Some(type_hash_of::<$t>().unwrap());
            })*
            None
        }
    };
}
fracsim_msgs::for_each_message_type!(by_type_name);

/// Our decode of a payload of the fracsim type `type_name`.
fn decode_any(type_name: &str, data: &[u8]) -> Value {
    decode_named(type_name, data).unwrap_or_else(|| panic!("no fracsim type {type_name}"))
}

/// Per topic: type, our type hash, and every message (file order) as JSON.
fn rust_decode(bytes: &[u8]) -> BTreeMap<String, Value> {
    let summary = mcap::Summary::read(bytes).unwrap().expect("finalised file has a summary");
    let mut topics: BTreeMap<String, Value> = BTreeMap::new();
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().expect("every channel has a schema");
        let hash = hash_any(&schema.name);
        assert_eq!(channel.metadata[TYPE_HASH_METADATA_KEY], hash, "{}: topic_type_hash", channel.topic);
        topics.insert(channel.topic.clone(), json!({"type": schema.name, "type_hash": hash, "messages": []}));
    }
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        let msg = decode_any(&schema.name, &m.data);
        let entry = json!({"log_time": m.log_time, "publish_time": m.publish_time, "sequence": m.sequence, "msg": msg});
        topics.get_mut(&m.channel.topic).unwrap()["messages"].as_array_mut().unwrap().push(entry);
    }
    topics
}

/// Our RIHS01 hash of the fracsim type `type_name`.
fn hash_any(type_name: &str) -> String {
    hash_of_named(type_name).unwrap_or_else(|| panic!("no fracsim type {type_name}"))
}

/// Runs `scenario`, decodes its recording here and with the Python readers.
fn check_scenario(scenario: &str) {
    let tag = format!("rd{}", scenario.replace('-', ""));
    let run = GraphRun::new(&tag, scenario).unwrap().duration(DURATION_S);
    let tap = IoxTap::start(&run).unwrap();
    run.run().unwrap();
    let published = tap.finish().unwrap();
    let bytes = std::fs::read(&run.recording).unwrap();
    assert_eq!(header_profile(&bytes), PROFILE);
    let topics = rust_decode(&bytes);
    // What the nodes published, as an independent subscriber got it, is what was recorded:
    // every message of every topic, field for field (floats exactly: both sides hold the same
    // f64 bits), in seq order.
    let by_seq = |msgs: Vec<Value>| {
        let mut msgs = msgs;
        msgs.sort_by_key(|m| m["seq"].as_u64());
        msgs
    };
    let recorded: BTreeMap<String, Vec<Value>> = topics
        .iter()
        .filter(|(_, t)| !t["messages"].as_array().unwrap().is_empty())
        .map(|(topic, t)| {
            (
                topic.clone(),
                by_seq(t["messages"].as_array().unwrap().iter().map(|m| m["msg"].clone()).collect()),
            )
        })
        .collect();
    let published: BTreeMap<String, Vec<Value>> =
        published.into_iter().map(|(topic, msgs)| (topic, by_seq(msgs))).collect();
    assert_eq!(
        published.keys().collect::<Vec<_>>(),
        recorded.keys().collect::<Vec<_>>(),
        "{scenario}: topics published vs recorded"
    );
    for (topic, sent) in &published {
        let got = &recorded[topic];
        assert_eq!(sent.len(), got.len(), "{scenario}: {topic}: published vs recorded count");
        let first_diff = sent.iter().zip(got).position(|(a, b)| a != b);
        assert_eq!(first_diff, None, "{scenario}: {topic}: recorded message differs from the published one");
    }
    // Every per-tick topic recorded something and kept every tick between its first and last
    // (lockstep is back-pressured: nothing is lost at pace max). The status is published
    // every few ticks; its last one is the sim's final status (the sim keeps its ports open
    // `sim.linger_ms` after it, so the recorder gets it even from a run over in milliseconds).
    for (topic, t) in &topics {
        if topic == SimStatus::TOPIC {
            let flags: Vec<u64> = t["messages"]
                .as_array()
                .unwrap()
                .iter()
                .map(|m| m["msg"]["flags"].as_u64().unwrap())
                .collect();
            let last = flags.last().copied();
            assert!(
                last.is_some_and(|f| f & u64::from(STATUS_FLAG_FINISHED) != 0),
                "{scenario}: final status missing ({} statuses, last flags {last:?})",
                flags.len()
            );
            continue;
        }
        let seqs: Vec<u64> =
            t["messages"].as_array().unwrap().iter().map(|m| m["msg"]["seq"].as_u64().unwrap()).collect();
        assert!(!seqs.is_empty(), "{scenario}: {topic} empty");
        let (first, last) = (seqs.iter().min().unwrap(), seqs.iter().max().unwrap());
        // The fault counts go out with each status (every 100 ticks at the default 10 Hz).
        let stride = if topic == FaultStatus::TOPIC { seqs[1] - seqs[0] } else { 1 };
        assert_eq!(seqs.len() as u64, (last - first) / stride + 1, "{scenario}: {topic} has gaps");
    }
    let expected = run.dir.join("expected.json");
    std::fs::write(&expected, serde_json::to_vec(&json!({"topics": topics})).unwrap()).unwrap();
    let out = Process::new(python())
        .arg(repo_root().join("tests/python/mcap_check.py"))
        .arg(&run.recording)
        .arg(&expected)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{scenario}: mcap_check.py failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_str(stdout.trim()).unwrap();
    let counts: BTreeMap<String, u64> =
        topics.iter().map(|(k, v)| (k.clone(), v["messages"].as_array().unwrap().len() as u64)).collect();
    let theirs: BTreeMap<String, u64> = serde_json::from_value(report["counts"].clone()).unwrap();
    assert_eq!(theirs, counts, "{scenario}: per-topic counts, rosbags vs mcap crate");
    assert_eq!(report["messages"].as_u64(), Some(counts.values().sum()), "{scenario}: total");
    eprintln!("{scenario}: {counts:?} decoded identically by mcap crate, mcap_ros2 and rosbags");
}

fn header_profile(bytes: &[u8]) -> String {
    for record in mcap::read::LinearReader::new(bytes).unwrap() {
        if let mcap::records::Record::Header(h) = record.unwrap() {
            return h.profile;
        }
    }
    panic!("no header record");
}

#[test]
fn scenario_list_matches_the_directory() {
    let dir: &Path = &repo_root().join("launch-scripts/scenarios");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.strip_suffix(".toml").map(str::to_string))
        .collect();
    names.sort();
    assert_eq!(names, SCENARIOS, "add new scenarios to SCENARIOS (and a test below)");
}

#[test]
fn bagley_torvik() {
    check_scenario(SCENARIOS[0]);
}

#[test]
fn half_car() {
    check_scenario(SCENARIOS[1]);
}

#[test]
fn msd_open_loop() {
    check_scenario(SCENARIOS[2]);
}

#[test]
fn msd_pid() {
    check_scenario(SCENARIOS[3]);
}

#[test]
fn msd_square_wave() {
    check_scenario(SCENARIOS[4]);
}

#[test]
fn msd_state_feedback() {
    check_scenario(SCENARIOS[5]);
}

#[test]
fn quarter_car_active() {
    check_scenario(SCENARIOS[6]);
}

#[test]
fn quarter_car_faults() {
    check_scenario(SCENARIOS[7]);
}

#[test]
fn quarter_car_passive() {
    check_scenario(SCENARIOS[8]);
}

#[test]
fn third_order() {
    check_scenario(SCENARIOS[9]);
}

#[test]
fn vdp() {
    check_scenario(SCENARIOS[10]);
}
