//! `/clock` over real DDS (two participants in this process, a domain of this test's own): the
//! recorder subscribes to it whenever ros2 is selected and records it as channel `/clock` with
//! the Clock schema, type hash and QoS, the stamps it was sent, and ticks derived from them.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::common::out_path;
use byteorder::LittleEndian;
use fracsim_msgs::{ros2msg_schema, Clock, Message, MsdState, SimStatus, Time, CLOCK_TOPIC};
use fracsim_recorder::rosbag2_metadata::{BagInformation, ROSBAG2_METADATA_NAME, SERIALIZED_METADATA_KEY};
use fracsim_recorder::sink::{
    offered_qos_yaml, CDR_LE_HEADER, MESSAGE_ENCODING, QOS_METADATA_KEY, SCHEMA_ENCODING,
    SUMMARY_METADATA_NAME, TYPE_HASH_METADATA_KEY,
};
use fracsim_recorder::summary::TickSource;
use fracsim_recorder::topics::recorded_topics;
use fracsim_recorder::{RecordingSummary, StopReason};
use fracsim_scenario::Scenario;
use fracsim_transport::ports::Transports;
use fracsim_transport::ros2::{Ros2Node, TopicQos, CLOCK_QUEUE};
use fracsim_transport::shutdown::Shutdown;

/// 1 kHz, as the sim's default rate.
const STEP_NS: u64 = 1_000_000;
/// Wait after the writer matched the recorder's reader before sending (ms).
const SETTLE_MS: u64 = 500;
/// Samples sent: one second at 1 kHz.
const SENT: u64 = 1000;
/// `rosgraph_msgs/msg/Clock`'s RIHS01 hash as ROS 2 (Jazzy) reports it (`ros2 topic info -v`),
/// the value type_hash_tests.rs checks our hasher against.
const CLOCK_HASH: &str = "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564";
/// Fraction of the samples the recorder must get. Best-effort /clock is offered keep-last 1,
/// but the writer's DDS history keeps 64 samples (`[transport.ros2] history_depth`) and the
/// reader's 256 (its queue), so only a stall of a DDS thread longer than ~64 ms at 1 kHz loses
/// samples; the VM stalls up to ~12–28 ms (DESIGN §8), so 5 % leaves room for a few of them
/// and still fails a recorder that drops every twentieth sample.
const MIN_FRACTION: f64 = 0.95;

/// A DDS domain no other process holds (tests run in parallel processes).
fn domain() -> u16 {
    fracsim_transport::ros2::claim_domain().expect("a free DDS domain")
}

fn scenario(out: &Path, domain: u16, transports: &str, recorder_lines: &str) -> Scenario {
    let text = format!(
        "[scenario]\nname = \"rec-clock\"\nduration_s = 1.0\n[sim]\nmodel = \"msd\"\nrate_hz = 1000.0\n\
         [transport]\ntransports = {transports}\n[transport.ros2]\ndomain_id = {domain}\n\
         [recorder]\nout = {out:?}\nflush_interval_ms = 20\n{recorder_lines}"
    );
    Scenario::from_toml_str(&text, Path::new("rec-clock.toml"), &[]).unwrap()
}

/// The recorder (over ROS 2) on its own thread: started, ready, and its shutdown handle.
fn start_recorder(sc: &Scenario) -> (Shutdown, std::thread::JoinHandle<RecordingSummary>) {
    let (tx, rx) = mpsc::channel();
    let shutdown = Shutdown::manual();
    let (sc, flag) = (sc.clone(), shutdown.clone());
    let handle = std::thread::spawn(move || {
        let transports = Transports::open_node("recorder", &sc.transport).unwrap();
        fracsim_recorder::run(&sc, &transports, &flag, |r| tx.send(r.topics()).unwrap()).unwrap()
    });
    let topics = rx.recv_timeout(Duration::from_secs(20)).expect("recorder ready");
    assert_eq!(topics, [MsdState::TOPIC, SimStatus::TOPIC, CLOCK_TOPIC], "every topic of the graph");
    (shutdown, handle)
}

#[test]
fn clock_over_ros2_is_recorded_with_its_schema_qos_hash_and_the_stamps_sent() {
    let out = out_path("ros2-clock");
    let dom = domain();
    let sc = scenario(&out, dom, "[\"ros2\"]", "");
    let (shutdown, recorder) = start_recorder(&sc);
    // The sim's /clock writer: TopicQos::CLOCK, its queue, the default history depth.
    let sim = Ros2Node::with_domain("rec_clock_test_sim", dom).unwrap();
    let clock = sim.create_publisher::<Clock>(CLOCK_TOPIC, TopicQos::CLOCK, CLOCK_QUEUE).unwrap();
    // Volatile DDS: what is sent before the reader matches is lost, so wait for it.
    assert!(clock.wait_for_subscriptions(1, Duration::from_secs(15)), "recorder matched");
    // The writer sees the match before the reader has matched the writer: samples sent in
    // between are dropped (measured: the first 27 of them). Let the reader side settle so the
    // count measures the stream, not discovery (leading loss still shows as first_seq).
    std::thread::sleep(Duration::from_millis(SETTLE_MS));
    let start = Instant::now();
    for k in 0..SENT {
        let due = start + Duration::from_nanos(k * STEP_NS);
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
        clock.offer(&Clock { clock: Time::from_tick(k, STEP_NS) }).unwrap();
    }
    let publish_s = start.elapsed().as_secs_f64();
    assert!(clock.flush(Duration::from_secs(2)), "DDS writer drained");
    // Best-effort on loopback arrives within milliseconds; leave 300 ms.
    std::thread::sleep(Duration::from_millis(300));
    shutdown.request();
    let summary = recorder.join().unwrap();
    eprintln!("{summary}");
    assert_eq!(summary.stop, StopReason::Shutdown);
    let t = summary.topic(CLOCK_TOPIC).unwrap().clone();
    let (first, last) = (t.first_seq.unwrap(), t.last_seq.unwrap());
    eprintln!(
        "/clock: {} of {SENT} sent in {publish_s:.3} s recorded, gaps {}, first {first}, last {last}, \
         publisher lost {}",
        t.count,
        t.gaps,
        clock.lost()
    );
    assert!(t.count as f64 >= MIN_FRACTION * SENT as f64, "{} of {SENT}", t.count);
    assert_eq!(t.tick_source, TickSource::Stamp { step_ns: STEP_NS });
    // Ticks from the stamps are exact: received + gaps covers first..=last once, and with the
    // leading and trailing losses (not gaps) accounts for every sample sent.
    assert_eq!(t.rewinds, 0);
    assert_eq!(t.count + t.gaps, last - first + 1);
    assert_eq!(first + t.count + t.gaps + (SENT - 1 - last), SENT);
    assert_eq!(t.transport_missed, t.gaps, "the tap's own count is the derived gaps");
    assert!(summary.to_string().contains("/clock has no seq: its tick is stamp / 1000000 ns"));

    let bytes = std::fs::read(&out).unwrap();
    let s = mcap::Summary::read(&bytes).unwrap().expect("finalised");
    let channel = s.channels.values().find(|c| c.topic == CLOCK_TOPIC).expect("/clock channel");
    let schema = channel.schema.as_ref().unwrap();
    assert_eq!(
        (schema.name.as_str(), schema.encoding.as_str()),
        ("rosgraph_msgs/msg/Clock", SCHEMA_ENCODING)
    );
    assert_eq!(schema.data.as_ref(), ros2msg_schema::<Clock>().as_bytes());
    assert!(String::from_utf8_lossy(&schema.data).contains("MSG: builtin_interfaces/msg/Time\nint32 sec"));
    assert_eq!(channel.message_encoding, MESSAGE_ENCODING);
    assert_eq!(channel.metadata[TYPE_HASH_METADATA_KEY], CLOCK_HASH);
    // /clock's writer offers keep-last 1 raised to the scenario's history depth.
    let offered = TopicQos::CLOCK.offered(fracsim_transport::config::DEFAULT_ROS2_HISTORY_DEPTH);
    assert_eq!(channel.metadata[QOS_METADATA_KEY], offered_qos_yaml(offered));
    assert!(channel.metadata[QOS_METADATA_KEY].contains("depth: 64\n  reliability: best_effort\n"));

    let mut ticks = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != CLOCK_TOPIC {
            continue;
        }
        let k = u64::from(m.sequence);
        // The bytes are the CDR of what was published for tick k, behind the LE header.
        let mut want = CDR_LE_HEADER.to_vec();
        cdr_encoding::to_writer::<_, LittleEndian, _>(
            &mut want,
            &Clock { clock: Time::from_tick(k, STEP_NS) },
        )
        .unwrap();
        assert_eq!(m.data.as_ref(), want.as_slice(), "tick {k}");
        let (decoded, _) = cdr_encoding::from_bytes::<Clock, LittleEndian>(&m.data[4..]).unwrap();
        assert_eq!(decoded.clock.as_nanos(), k * STEP_NS);
        // publishTime = DDS source timestamp (same host clock): before the receive time, and
        // within the run.
        assert!(m.publish_time <= m.log_time && m.log_time - m.publish_time < 5_000_000_000, "{k}");
        ticks.push(k);
    }
    assert_eq!(ticks.len() as u64, t.count);
    assert!(ticks.windows(2).all(|w| w[0] < w[1]) && *ticks.last().unwrap() < SENT);

    let meta = |name: &str| {
        let index = s.metadata_indexes.iter().find(|i| i.name == name).unwrap();
        mcap::read::metadata(&bytes, index).unwrap().metadata
    };
    let rec: BTreeMap<String, String> = meta(SUMMARY_METADATA_NAME);
    assert_eq!(rec["/clock.count"], t.count.to_string());
    assert_eq!(rec["/clock.first_seq"], first.to_string());
    assert_eq!(rec["/clock.gaps"], t.gaps.to_string());
    assert_eq!(rec["/clock.tick_source"], "stamp/1000000 ns");
    let yaml = &meta(ROSBAG2_METADATA_NAME)[SERIALIZED_METADATA_KEY];
    let bag: BagInformation = yaml_serde::from_str(yaml).unwrap();
    let clock = bag.topics_with_message_count.iter().find(|t| t.topic_metadata.name == CLOCK_TOPIC).unwrap();
    let m = &clock.topic_metadata;
    assert_eq!(
        (
            m.name.as_str(),
            m.type_name.as_str(),
            m.serialization_format.as_str(),
            m.type_description_hash.as_str()
        ),
        ("/clock", "rosgraph_msgs/msg/Clock", "cdr", CLOCK_HASH)
    );
    assert_eq!((clock.message_count, m.offered_qos_profiles[0].depth), (t.count, 64));
    std::fs::remove_file(&out).unwrap();
}

#[test]
fn record_clock_false_or_no_ros2_leaves_clock_out() {
    let out = out_path("ros2-clock-off");
    let dom = domain();
    // No ros2: /clock is not a topic of this graph; record_clock is ignored (logged).
    let iox = scenario(&out, dom, "[\"crossbeam\"]", "");
    assert_eq!(recorded_topics(&iox).unwrap(), [MsdState::TOPIC, SimStatus::TOPIC]);
    let with_ros2 = scenario(&out, dom, "[\"crossbeam\", \"ros2\"]", "");
    assert_eq!(recorded_topics(&with_ros2).unwrap(), [MsdState::TOPIC, SimStatus::TOPIC, CLOCK_TOPIC]);
    let off = scenario(&out, dom, "[\"ros2\"]", "record_clock = false");
    assert_eq!(recorded_topics(&off).unwrap(), [MsdState::TOPIC, SimStatus::TOPIC]);
    let only = scenario(&out, dom, "[\"ros2\"]", "topics = [\"/clock\"]");
    assert_eq!(recorded_topics(&only).unwrap(), [CLOCK_TOPIC]);
    let listed_off = scenario(&out, dom, "[\"ros2\"]", "record_clock = false\ntopics = [\"/clock\"]");
    let e = recorded_topics(&listed_off).unwrap_err().to_string();
    assert!(e.contains("[recorder] topics") && e.contains("record_clock = false"), "{e}");
    let listed_no_ros2 = scenario(&out, dom, "[\"crossbeam\"]", "topics = [\"/clock\"]");
    let e = recorded_topics(&listed_no_ros2).unwrap_err().to_string();
    assert!(e.contains("/clock") && e.contains("not a topic of this scenario's graph"), "{e}");
    // A real recorder with record_clock = false over ROS 2 has no /clock channel.
    let (tx, rx) = mpsc::channel();
    let shutdown = Shutdown::manual();
    let flag = shutdown.clone();
    let handle = std::thread::spawn(move || {
        let transports = Transports::open_node("recorder", &off.transport).unwrap();
        fracsim_recorder::run(&off, &transports, &flag, |r| tx.send(r.topics()).unwrap()).unwrap()
    });
    assert_eq!(rx.recv_timeout(Duration::from_secs(20)).unwrap(), [MsdState::TOPIC, SimStatus::TOPIC]);
    shutdown.request();
    let summary = handle.join().unwrap();
    assert!(summary.topic(CLOCK_TOPIC).is_none());
    let bytes = std::fs::read(&out).unwrap();
    let s = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(s.channels.values().all(|c| c.topic != CLOCK_TOPIC));
    std::fs::remove_file(&out).unwrap();
}
