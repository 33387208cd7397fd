//! McapSink's ROS 2 metadata read back with the mcap crate: publish vs log time, the
//! `topic_type_hash` channel metadata and the `rosbag2` metadata record.

use super::*;
use crate::type_hash::type_hash_of;
use fracsim_msgs::{Command, MsdState, RosMessage, Time};

fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("fracsim-sink-{}-{name}.mcap", std::process::id()))
}

fn options() -> SinkOptions {
    SinkOptions {
        compression: Compression::Zstd,
        chunk_size_bytes: 4096,
        flush_interval: Duration::from_millis(100),
        overwrite: true,
        status_every_ticks: 1,
    }
}

fn msd(k: u64) -> MsdState {
    MsdState { stamp: Time::from_tick(k, 1_000_000), seq: k, y: k as f64 * 0.5, ..Default::default() }
}

/// Two topics: 5 MsdState samples with a send time 1 µs before receipt, 3 Commands without one.
fn record(path: &Path) -> RecordingSummary {
    let mut sink = McapSink::create(path, &options()).unwrap();
    let hs = sink.add_topic::<MsdState>(MsdState::TOPIC).unwrap();
    let hc = sink.add_topic::<Command>(Command::TOPIC).unwrap();
    const T0_NS: u64 = 1_700_000_000_000_000_000;
    for k in 0..5 {
        let log = T0_NS + k * 1_000_000;
        sink.write_timed(hs, &msd(k), log, Some(log - 1_000)).unwrap();
    }
    for k in 0..3 {
        let cmd = Command { seq: k, u1: -(k as f64), ..Default::default() };
        sink.write(hc, &cmd, T0_NS + 10_000_000 + k).unwrap();
    }
    sink.finish(StopReason::Finished, &[0, 0]).unwrap()
}

#[test]
fn publish_time_is_the_send_time_when_known() {
    let path = temp_path("times");
    record(&path);
    let bytes = std::fs::read(&path).unwrap();
    let mut seen = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let expect = if m.channel.topic == MsdState::TOPIC { m.log_time - 1_000 } else { m.log_time };
        assert_eq!(m.publish_time, expect, "{} #{}", m.channel.topic, m.sequence);
        seen += 1;
    }
    assert_eq!(seen, 8);
    let _ = std::fs::remove_file(&path);
}

#[test]
fn channels_carry_type_hash_and_file_ends_with_rosbag2_metadata() {
    let path = temp_path("meta");
    let summary = record(&path);
    assert_eq!(summary.topics.iter().map(|t| t.count).collect::<Vec<_>>(), vec![5, 3]);
    let bytes = std::fs::read(&path).unwrap();
    let s = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut hashes: Vec<(String, String)> =
        s.channels.values().map(|c| (c.topic.clone(), c.metadata[TYPE_HASH_METADATA_KEY].clone())).collect();
    hashes.sort();
    let mut want = vec![
        (MsdState::TOPIC.to_string(), type_hash_of::<MsdState>().unwrap()),
        (Command::TOPIC.to_string(), type_hash_of::<Command>().unwrap()),
    ];
    want.sort();
    assert_eq!(hashes, want);
    let index = s.metadata_indexes.iter().find(|i| i.name == ROSBAG2_METADATA_NAME).unwrap();
    let record = mcap::read::metadata(&bytes, index).unwrap();
    let yaml = &record.metadata[SERIALIZED_METADATA_KEY];
    // Start = first log time; duration = last Command's log time (T0 + 10 ms + 2 ns) − T0.
    assert!(yaml.contains("starting_time:\n  nanoseconds_since_epoch: 1700000000000000000\n"), "{yaml}");
    assert!(yaml.contains("duration:\n  nanoseconds: 10000002\n"), "{yaml}");
    assert!(yaml.contains("\nmessage_count: 8\n"), "{yaml}");
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    assert!(yaml.contains(&format!("relative_file_paths:\n  - \"{name}\"\n")), "{yaml}");
    let msd_entry = format!(
        "      name: \"{}\"\n      type: \"{}\"\n      serialization_format: \"cdr\"\n",
        MsdState::TOPIC,
        MsdState::ROS_TYPE
    );
    assert!(yaml.contains(&msd_entry), "{yaml}");
    assert!(
        yaml.contains(&format!("type_description_hash: \"{}\"\n    message_count: 5\n", want[1].1)),
        "{yaml}"
    );
    let _ = std::fs::remove_file(&path);
}

#[test]
fn status_gaps_count_on_the_status_period() {
    let path = temp_path("status-gaps");
    let mut sink = McapSink::create(&path, &SinkOptions { status_every_ticks: 100, ..options() }).unwrap();
    let hs = sink.add_topic::<MsdState>(MsdState::TOPIC).unwrap();
    let hst = sink.add_topic::<SimStatus>(SimStatus::TOPIC).unwrap();
    // States every tick with tick 3 lost; statuses every 100 ticks with 300 lost, the final one
    // off the period at 512.
    for k in [0, 1, 2, 4, 5] {
        sink.write(hs, &msd(k), 1 + k).unwrap();
    }
    for k in [0, 100, 200, 400, 500, 512] {
        sink.write(hst, &SimStatus { seq: k, ..Default::default() }, 10 + k).unwrap();
    }
    let summary = sink.finish(StopReason::Finished, &[0, 0]).unwrap();
    assert_eq!(summary.topics.iter().map(|t| t.gaps).collect::<Vec<_>>(), vec![1, 1]);
    let _ = std::fs::remove_file(&path);
}
