//! McapSink's ROS 2 metadata read back with the mcap crate: publish vs log time, the
//! `topic_type_hash` channel metadata and the `rosbag2` metadata record.

use super::*;
use crate::rosbag2_metadata::BagInformation;
use crate::summary::TickSource;
use crate::type_hash::type_hash_of;
use fracsim_msgs::{Clock, Command, FaultStatus, MsdState, RosMessage, SimStatus, Time, CLOCK_TOPIC};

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
        clock_every_ticks: 1,
        stream_delivery: fracsim_transport::ros2::Delivery::BestEffort,
        history_depth: fracsim_transport::config::DEFAULT_ROS2_HISTORY_DEPTH,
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
    let bag: BagInformation = yaml_serde::from_str(yaml).unwrap();
    // Start = first log time; duration = last Command's log time (T0 + 10 ms + 2 ns) − T0.
    assert_eq!(bag.starting_time.nanoseconds_since_epoch, 1_700_000_000_000_000_000, "{yaml}");
    assert_eq!((bag.duration.nanoseconds, bag.message_count), (10_000_002, 8), "{yaml}");
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    assert_eq!(bag.relative_file_paths, [name]);
    let msd = &bag.topics_with_message_count[0];
    assert_eq!(
        (msd.topic_metadata.name.as_str(), msd.topic_metadata.type_name.as_str(), msd.message_count),
        (MsdState::TOPIC, MsdState::ROS_TYPE, 5)
    );
    assert_eq!(msd.topic_metadata.type_description_hash, want[1].1);
    // The QoS recorded is what the writers offer: keep-last at least the history depth.
    let qos = &msd.topic_metadata.offered_qos_profiles;
    assert_eq!((qos.len(), qos[0].depth), (1, fracsim_transport::config::DEFAULT_ROS2_HISTORY_DEPTH as u64));
    let _ = std::fs::remove_file(&path);
}

#[test]
fn status_gaps_count_on_the_status_period() {
    let path = temp_path("status-gaps");
    let mut sink = McapSink::create(&path, &SinkOptions { status_every_ticks: 100, ..options() }).unwrap();
    let hs = sink.add_topic::<MsdState>(MsdState::TOPIC).unwrap();
    let hst = sink.add_topic::<SimStatus>(SimStatus::TOPIC).unwrap();
    let hf = sink.add_topic::<FaultStatus>(FaultStatus::TOPIC).unwrap();
    // States every tick with tick 3 lost; statuses (and the fault counts beside them) every 100
    // ticks with 300 lost, the final one off the period at 512.
    for k in [0, 1, 2, 4, 5] {
        sink.write(hs, &msd(k), 1 + k).unwrap();
    }
    for k in [0, 100, 200, 400, 500, 512] {
        sink.write(hst, &SimStatus { seq: k, ..Default::default() }, 10 + k).unwrap();
        sink.write(hf, &FaultStatus { seq: k, ..Default::default() }, 10 + k).unwrap();
    }
    let summary = sink.finish(StopReason::Finished, &[0, 0, 0]).unwrap();
    assert_eq!(summary.topics.iter().map(|t| t.gaps).collect::<Vec<_>>(), vec![1, 1, 1]);
    let _ = std::fs::remove_file(&path);
}

/// The summary metadata record `fracsim_recorder` of a finalised file.
fn summary_record(bytes: &[u8]) -> BTreeMap<String, String> {
    let s = mcap::Summary::read(bytes).unwrap().unwrap();
    let index = s.metadata_indexes.iter().find(|i| i.name == SUMMARY_METADATA_NAME).unwrap();
    mcap::read::metadata(bytes, index).unwrap().metadata
}

#[test]
fn a_late_start_shows_as_first_seq_and_is_not_a_gap() {
    let path = temp_path("late-start");
    let mut sink = McapSink::create(&path, &options()).unwrap();
    let hs = sink.add_topic::<MsdState>(MsdState::TOPIC).unwrap();
    let hc = sink.add_topic::<Command>(Command::TOPIC).unwrap();
    // The state subscriber joined at tick 37 and then lost tick 40; the command stream is whole.
    for k in (37..50).filter(|&k| k != 40) {
        sink.write(hs, &msd(k), 1 + k).unwrap();
    }
    for k in 0..5 {
        sink.write(hc, &Command { seq: k, ..Default::default() }, 100 + k).unwrap();
    }
    let summary = sink.finish(StopReason::Finished, &[0, 0]).unwrap();
    let state = summary.topic(MsdState::TOPIC).unwrap();
    // 37 leading ticks missing are not gaps; the one hole at 40 is.
    assert_eq!((state.first_seq, state.last_seq, state.gaps, state.count), (Some(37), Some(49), 1, 12));
    let text = summary.to_string();
    assert!(text.contains("/fracsim/msd/state starts at seq 37"), "{text}");
    assert!(!text.contains("/fracsim/command starts at"), "{text}");
    let record = summary_record(&std::fs::read(&path).unwrap());
    assert_eq!(record["/fracsim/msd/state.first_seq"], "37");
    assert_eq!(record["/fracsim/msd/state.gaps"], "1");
    assert_eq!(record["/fracsim/command.first_seq"], "0");
    assert_eq!(record["/fracsim/msd/state.tick_source"], "seq");
    let _ = std::fs::remove_file(&path);
}

#[test]
fn stamp_ticks_round_to_the_nearest_step() {
    // 3 kHz: step_ns = round(1e9 / 3000) = 333 333 ns, stamps k · step (the sim's from_tick).
    let step_ns = 333_333;
    let tick = TickSource::Stamp { step_ns };
    for k in (0..3_000_000u64).step_by(997) {
        let stamp = Time::from_tick(k, step_ns).as_nanos();
        assert_eq!(tick.tick_of_stamp_ns(stamp), Some(k));
        // A stamp off by less than half a step still names its tick.
        assert_eq!(tick.tick_of_stamp_ns(stamp + step_ns / 2 - 1), Some(k));
        assert_eq!(tick.tick_of_stamp_ns(stamp.saturating_sub(step_ns / 2)), Some(k));
    }
    assert_eq!(TickSource::Seq.tick_of_stamp_ns(5), None);
}

#[test]
fn clock_channel_has_its_schema_qos_hash_and_derived_ticks() {
    let path = temp_path("clock");
    let mut sink = McapSink::create(&path, &options()).unwrap();
    let step_ns = 1_000_000;
    let hk = sink.add_topic_ticked::<Clock>(CLOCK_TOPIC, TickSource::Stamp { step_ns }).unwrap();
    // Ticks 3..=9 with 5 and 6 lost: first_seq 3, 2 gaps.
    for k in [3u64, 4, 7, 8, 9] {
        let clock = Clock { clock: Time::from_tick(k, step_ns) };
        sink.write_sequenced(hk, &clock, k, 1_000 + k, Some(900 + k)).unwrap();
    }
    let summary = sink.finish(StopReason::Shutdown, &[0]).unwrap();
    let t = summary.topic(CLOCK_TOPIC).unwrap();
    assert_eq!((t.count, t.first_seq, t.last_seq, t.gaps), (5, Some(3), Some(9), 2));
    assert!(summary.to_string().contains("/clock has no seq: its tick is stamp / 1000000 ns"), "{summary}");
    let bytes = std::fs::read(&path).unwrap();
    let s = mcap::Summary::read(&bytes).unwrap().unwrap();
    let channel = s.channels.values().find(|c| c.topic == CLOCK_TOPIC).unwrap();
    let schema = channel.schema.as_ref().unwrap();
    assert_eq!(
        (schema.name.as_str(), schema.encoding.as_str()),
        ("rosgraph_msgs/msg/Clock", SCHEMA_ENCODING)
    );
    let text = String::from_utf8(schema.data.to_vec()).unwrap();
    assert!(text.starts_with("builtin_interfaces/Time clock\n"), "{text}");
    assert!(text.contains(&format!("{}\nMSG: builtin_interfaces/msg/Time\n", "=".repeat(80))), "{text}");
    // /clock's writer offers keep-last 1 raised to the history depth.
    let offered = TopicQos::CLOCK.offered(fracsim_transport::config::DEFAULT_ROS2_HISTORY_DEPTH);
    assert_eq!(channel.metadata[QOS_METADATA_KEY], offered_qos_yaml(offered));
    assert!(channel.metadata[QOS_METADATA_KEY].contains("depth: 64\n  reliability: best_effort\n"));
    assert_eq!(channel.metadata[TYPE_HASH_METADATA_KEY], type_hash_of::<Clock>().unwrap());
    let record = summary_record(&bytes);
    assert_eq!(record["/clock.tick_source"], "stamp/1000000 ns");
    assert_eq!((record["/clock.first_seq"].as_str(), record["/clock.gaps"].as_str()), ("3", "2"));
    let index = s.metadata_indexes.iter().find(|i| i.name == ROSBAG2_METADATA_NAME).unwrap();
    let yaml = &mcap::read::metadata(&bytes, index).unwrap().metadata[SERIALIZED_METADATA_KEY];
    let bag: BagInformation = yaml_serde::from_str(yaml).unwrap();
    let clock = &bag.topics_with_message_count[0];
    assert_eq!(
        (clock.topic_metadata.type_name.as_str(), clock.message_count),
        ("rosgraph_msgs/msg/Clock", 5)
    );
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let k = u64::from(m.sequence);
        // Payload = header ++ CDR of the Clock sent for tick k; publish time = its send time.
        let mut want = CDR_LE_HEADER.to_vec();
        cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(
            &mut want,
            &Clock { clock: Time::from_tick(k, step_ns) },
        )
        .unwrap();
        assert_eq!((m.data.as_ref(), m.log_time, m.publish_time), (want.as_slice(), 1_000 + k, 900 + k));
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn check_output_refuses_an_existing_file_and_creates_nothing_for_a_new_directory() {
    let existing = temp_path("check-existing");
    std::fs::write(&existing, b"x").unwrap();
    let e = check_output(&existing, false).unwrap_err().to_string();
    assert!(e.contains("[recorder] out") && e.contains("file exists"), "{e}");
    check_output(&existing, true).unwrap();
    std::fs::remove_file(&existing).unwrap();

    let root = std::env::temp_dir().join(format!("fracsim-sink-check-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    check_output(&root.join("a/b/run.mcap"), false).unwrap();
    let left: Vec<_> = std::fs::read_dir(&root).unwrap().collect();
    assert!(left.is_empty(), "the check created {left:?}");

    let file_as_dir = root.join("plain-file");
    std::fs::write(&file_as_dir, b"x").unwrap();
    let e = check_output(&file_as_dir.join("run.mcap"), false).unwrap_err().to_string();
    assert!(e.contains("is not a directory"), "{e}");
    std::fs::remove_dir_all(&root).unwrap();
}
