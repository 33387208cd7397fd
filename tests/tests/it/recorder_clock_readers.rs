//! A recorded `/clock` (rosgraph_msgs/msg/Clock over real DDS into the recorder) read by the
//! independent readers of `tests/python/mcap_check.py` (`mcap` + `mcap_ros2`, `rosbags` on the
//! bare file and on a rosbag2 directory made from its `rosbag2` record): schema, type hash, QoS,
//! every stamp equal to ours. Then the same file cut mid-chunk and `recover`ed: the rebuilt
//! `rosbag2` record parses (ruamel.yaml) with the recovered counts, and rosbags reads the
//! directory built from it.
//!
//! The interpreter is `$FRACSIM_PYTHON` or `<repo>/.venv/bin/python` with
//! `tests/python/requirements.txt` installed; the test fails (not skips) without it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use byteorder::LittleEndian;
use fracsim_msgs::{Clock, RosMessage, Time, CLOCK_TOPIC};
use fracsim_recorder::recover::recover;
use fracsim_recorder::sink::CDR_LE_HEADER;
use fracsim_recorder::type_hash::type_hash_of;
use fracsim_recorder::Recorder;
use fracsim_scenario::Scenario;
use fracsim_tests::graph::repo_root;
use fracsim_transport::ports::Transports;
use fracsim_transport::ros2::{Ros2Node, TopicQos};
use fracsim_transport::shutdown::Shutdown;
use serde_json::{json, Value};

const STEP_NS: u64 = 1_000_000;
/// Wait after the writer matched the recorder's reader before sending (ms).
const SETTLE_MS: u64 = 500;
/// Clock samples sent (0.5 s at 1 kHz): with 20 ms flushes, ~25 chunks to cut between.
const SENT: u64 = 500;

fn python() -> PathBuf {
    fracsim_tests::graph::python("the /clock reader tests (mcap, mcap-ros2-support, rosbags)")
}

/// A DDS domain no other process holds (tests run in parallel processes).
fn domain() -> u16 {
    fracsim_transport::ros2::claim_domain().expect("a free DDS domain")
}

/// Records `SENT` clock samples sent over ROS 2 at 1 kHz into `out`.
fn record_clock(out: &Path) {
    let dom = domain();
    let text = format!(
        "[scenario]\nname = \"clock-readers\"\nduration_s = 1.0\n[sim]\nmodel = \"msd\"\n\
         [transport]\ntransports = [\"ros2\"]\n[transport.ros2]\ndomain_id = {dom}\n\
         [recorder]\nout = {out:?}\noverwrite = true\nflush_interval_ms = 20\nchunk_size_bytes = 4096\n"
    );
    let sc = Scenario::from_toml_str(&text, Path::new("clock-readers.toml"), &[]).unwrap();
    let (tx, rx) = mpsc::channel();
    let shutdown = Shutdown::manual();
    let flag = shutdown.clone();
    let recorder = std::thread::spawn(move || {
        let transports = Transports::open_node("recorder", &sc.transport).unwrap();
        let rec = Recorder::open_topics(&sc, &transports, &[CLOCK_TOPIC], 0).unwrap();
        tx.send(()).unwrap();
        rec.run(&flag).unwrap()
    });
    rx.recv_timeout(Duration::from_secs(20)).expect("recorder ready");
    let sim = Ros2Node::with_domain("clock_readers_sim", dom).unwrap();
    let clock = sim.create_publisher::<Clock>(CLOCK_TOPIC, TopicQos::CLOCK, 16).unwrap();
    assert!(clock.wait_for_subscriptions(1, Duration::from_secs(15)), "recorder matched");
    // The writer sees the match before the reader has matched the writer: samples sent in
    // between are dropped (measured: the first 27 of them). Let the reader side settle so the
    // count measures the stream, not discovery (leading loss still shows as first_seq).
    std::thread::sleep(Duration::from_millis(SETTLE_MS));
    let start = Instant::now();
    for k in 0..SENT {
        std::thread::sleep(
            (start + Duration::from_nanos(k * STEP_NS)).saturating_duration_since(Instant::now()),
        );
        clock.offer(&Clock { clock: Time::from_tick(k, STEP_NS) }).unwrap();
    }
    assert!(clock.flush(Duration::from_secs(2)));
    std::thread::sleep(Duration::from_millis(300));
    shutdown.request();
    let summary = recorder.join().unwrap();
    eprintln!("{summary}");
}

/// What mcap_check.py compares against: our decode of every /clock message.
fn expected(bytes: &[u8]) -> Value {
    let mut messages = Vec::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.topic, CLOCK_TOPIC);
        assert_eq!(m.data[..4], CDR_LE_HEADER);
        let (c, _) = cdr_encoding::from_bytes::<Clock, LittleEndian>(&m.data[4..]).unwrap();
        // The stamp is the one sent for the tick the recorder derived from it.
        assert_eq!(c.clock, Time::from_tick(u64::from(m.sequence), STEP_NS));
        messages.push(json!({"log_time": m.log_time, "publish_time": m.publish_time,
            "sequence": m.sequence, "msg": serde_json::to_value(c).unwrap()}));
    }
    let hash = type_hash_of::<Clock>().unwrap();
    json!({"topics": {CLOCK_TOPIC: {"type": Clock::ROS_TYPE, "type_hash": hash, "messages": messages}}})
}

/// Runs mcap_check.py on `file`; returns its per-topic counts.
fn python_check(file: &Path, dir: &Path) -> BTreeMap<String, u64> {
    let bytes = std::fs::read(file).unwrap();
    let want = dir.join("expected.json");
    std::fs::write(&want, serde_json::to_vec(&expected(&bytes)).unwrap()).unwrap();
    let out = Process::new(python())
        .arg(repo_root().join("tests/python/mcap_check.py"))
        .arg(file)
        .arg(&want)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}: mcap_check.py failed:\n{stdout}\n{}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_str(stdout.trim()).unwrap();
    serde_json::from_value(report["counts"].clone()).unwrap()
}

#[test]
fn recorded_clock_and_its_recovered_cut_decode_in_mcap_ros2_and_rosbags() {
    let dir = std::env::temp_dir().join(format!("fracsim-clock-readers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("clock.mcap");
    record_clock(&file);
    let counts = python_check(&file, &dir);
    let recorded = counts[CLOCK_TOPIC];
    // 95 % of the samples: see nodes/recorder/tests/ros2_clock.rs for the loss budget.
    assert!(recorded as f64 >= 0.95 * SENT as f64, "{recorded} of {SENT}");

    let good = std::fs::read(&file).unwrap();
    let summary = mcap::Summary::read(&good).unwrap().unwrap();
    assert!(summary.chunk_indexes.len() >= 4, "{} chunks", summary.chunk_indexes.len());
    let mid = &summary.chunk_indexes[summary.chunk_indexes.len() / 2];
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &good[..(mid.chunk_start_offset + mid.chunk_length / 2) as usize]).unwrap();
    let fixed = dir.join("recovered.mcap");
    let report = recover(&cut, &fixed, true).unwrap();
    let kept = python_check(&fixed, &dir)[CLOCK_TOPIC];
    // The complete chunks before the cut, counted through the original's chunk index.
    let before: u64 = summary
        .chunk_indexes
        .iter()
        .take_while(|c| c.chunk_start_offset < mid.chunk_start_offset)
        .map(|c| summary.stream_chunk(&good, c).unwrap().count() as u64)
        .sum();
    assert_eq!((kept, report.messages()), (before, before));
    assert!(kept > 0 && kept < recorded, "{kept} of {recorded}");
    eprintln!("/clock: {recorded} of {SENT} recorded, {kept} recovered from the cut; both read by mcap_ros2 and rosbags");
    std::fs::remove_dir_all(&dir).unwrap();
}
