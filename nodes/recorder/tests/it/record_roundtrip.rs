//! In-process recordings over the crossbeam bus: the test publishes as the sim, road and
//! controller would, then reads the file back with the mcap crate.

use std::time::Duration;

use crate::common::{decoded, header_profile, out_path, scenario, RecorderThread};
use fracsim_msgs::{
    ros2msg_schema, Command, HalfCarState, Message, MsdState, Reference, RoadInput, RosMessage, SimStatus,
    Time, STATUS_FLAG_DIVERGED, STATUS_FLAG_FINISHED,
};
use fracsim_recorder::sink::{MESSAGE_ENCODING, QOS_METADATA_KEY, SCHEMA_ENCODING, SUMMARY_METADATA_NAME};
use fracsim_recorder::StopReason;
use fracsim_transport::local::LocalBus;
use fracsim_transport::unix_time_ns;
use fracsim_transport::Publisher;

const STEP_NS: u64 = 1_000_000;

fn stamped<M: Message>(k: u64, mut msg: M) -> M {
    msg.set_header(Time::from_tick(k, STEP_NS), k);
    msg
}

fn msd(k: u64) -> MsdState {
    let t = k as f64 * 1e-3;
    stamped(k, MsdState { y: t.sin(), dy: t.cos(), u: -t, r: 1.0, ..Default::default() })
}

fn status(k: u64, flags: u32) -> SimStatus {
    stamped(k, SimStatus { overruns: k, rtf: 1.5, flags, ..Default::default() })
}

/// The file's messages on `M::TOPIC` are exactly `want`, with MCAP sequence = seq and a log
/// time inside the recording window `(t0, t1)` (ns since the epoch).
fn check<M: Message>(bytes: &[u8], want: &[M], (t0, t1): (u64, u64)) {
    let got = decoded::<M>(bytes, M::TOPIC);
    assert_eq!(got.iter().map(|g| g.0).collect::<Vec<_>>(), want, "{}", M::TOPIC);
    for (m, seq, log) in &got {
        assert_eq!(u64::from(*seq), m.seq());
        assert!((t0..=t1).contains(log), "log time is the receive time since the epoch");
    }
}

#[test]
fn msd_graph_round_trips_every_topic_and_finalises_on_finished() {
    let out = out_path("msd-finished");
    let sc = scenario("msd", "state_feedback", &out, "", &[]).unwrap();
    let bus = LocalBus::new(4096);
    let t0 = unix_time_ns();
    let rec = RecorderThread::start(&sc, &bus).unwrap();
    let mut state = bus.publisher::<MsdState>(MsdState::TOPIC).unwrap();
    let mut reference = bus.publisher::<Reference>(Reference::TOPIC).unwrap();
    let mut command = bus.publisher::<Command>(Command::TOPIC).unwrap();
    let mut stat = bus.publisher::<SimStatus>(SimStatus::TOPIC).unwrap();
    const N: u64 = 500;
    let (mut states, mut refs, mut cmds, mut stats) = (vec![], vec![], vec![], vec![]);
    for k in 0..=N {
        states.push(msd(k));
        state.publish(states.last().unwrap()).unwrap();
        refs.push(stamped(k, Reference { r: 1.0 + k as f64, ..Default::default() }));
        reference.publish(refs.last().unwrap()).unwrap();
        if k % 100 == 0 && k < N {
            stats.push(status(k, 0));
            stat.publish(stats.last().unwrap()).unwrap();
        }
        if k < N {
            cmds.push(stamped(k, Command { u1: -99.0 * k as f64, u2: 0.5, ..Default::default() }));
            command.publish(cmds.last().unwrap()).unwrap();
        }
    }
    stats.push(status(N, STATUS_FLAG_FINISHED));
    stat.publish(stats.last().unwrap()).unwrap();
    // A command for the last state, arriving after the final status: within the drain window.
    std::thread::sleep(Duration::from_millis(20));
    cmds.push(stamped(N, Command { u1: 7.0, ..Default::default() }));
    command.publish(cmds.last().unwrap()).unwrap();
    let summary = rec.join().unwrap();
    let t1 = unix_time_ns();
    for p in [state.dropped(), reference.dropped(), command.dropped(), stat.dropped()] {
        assert_eq!(p, 0, "the bus queue (4096) holds the whole burst");
    }

    assert_eq!(summary.stop, StopReason::Finished);
    assert_eq!(summary.path, out);
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(summary.bytes, bytes.len() as u64);
    assert_eq!(header_profile(&bytes), "ros2");

    // Summary section: one ros2msg schema per type with the full text, cdr channels with QoS.
    let file = mcap::Summary::read(&bytes).unwrap().expect("finalised file has a summary");
    let mut names: Vec<_> = file.schemas.values().map(|s| s.name.clone()).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "fracsim_msgs/msg/Command",
            "fracsim_msgs/msg/MsdState",
            "fracsim_msgs/msg/Reference",
            "fracsim_msgs/msg/SimStatus"
        ]
    );
    for s in file.schemas.values() {
        assert_eq!(s.encoding, SCHEMA_ENCODING);
        let expected = match s.name.as_str() {
            n if n == MsdState::ROS_TYPE => ros2msg_schema::<MsdState>(),
            n if n == Command::ROS_TYPE => ros2msg_schema::<Command>(),
            n if n == Reference::ROS_TYPE => ros2msg_schema::<Reference>(),
            _ => ros2msg_schema::<SimStatus>(),
        };
        assert_eq!(std::str::from_utf8(&s.data).unwrap(), expected);
    }
    for c in file.channels.values() {
        assert_eq!(c.message_encoding, MESSAGE_ENCODING);
        // A lockstep graph offers every stream reliable (a lost sample would stall it), and the
        // recording says what was offered; real time's best-effort streams: ros2_clock.rs.
        let qos = &c.metadata[QOS_METADATA_KEY];
        assert!(qos.contains("reliability: reliable"), "{}: {qos}", c.topic);
    }
    let stats_rec = file.stats.as_ref().unwrap();
    let published = (states.len() + refs.len() + cmds.len() + stats.len()) as u64;
    assert_eq!(stats_rec.message_count, published);

    // Every payload decodes to exactly what was published, in order, with seq and receive time.
    check(&bytes, &states, (t0, t1));
    check(&bytes, &refs, (t0, t1));
    check(&bytes, &cmds, (t0, t1));
    check(&bytes, &stats, (t0, t1));

    // The returned summary and the metadata record agree with what was published.
    let s = summary.topic(MsdState::TOPIC).unwrap();
    assert_eq!((s.count, s.first_seq, s.last_seq, s.gaps), (N + 1, Some(0), Some(N), 0));
    let c = summary.topic(Command::TOPIC).unwrap();
    assert_eq!((c.count, c.last_seq, c.gaps), (N + 1, Some(N), 0));
    let st = summary.topic(SimStatus::TOPIC).unwrap();
    // Status every 100 ticks (0→…→500): counted on its own period, so no gaps.
    assert_eq!((st.count, st.gaps), (6, 0));
    let index = file.metadata_indexes.iter().find(|m| m.name == SUMMARY_METADATA_NAME).unwrap();
    let meta = mcap::read::metadata(&bytes, index).unwrap().metadata;
    assert_eq!(meta["stop_reason"], "finished");
    assert_eq!(meta["/fracsim/msd/state.count"], (N + 1).to_string());
    assert_eq!(meta["/fracsim/msd/state.gaps"], "0");
    println!("{summary}");
}

#[test]
fn gaps_are_counted_and_shutdown_finalises_uncompressed_small_chunks() {
    let out = out_path("half-car-gaps");
    let sc =
        scenario("half_car", "none", &out, "compression = \"none\"\nchunk_size_bytes = 1024\n", &[]).unwrap();
    let bus = LocalBus::new(4096);
    let rec = RecorderThread::start(&sc, &bus).unwrap();
    let mut state = bus.publisher::<HalfCarState>(HalfCarState::TOPIC).unwrap();
    let mut road = bus.publisher::<RoadInput>(RoadInput::TOPIC).unwrap();
    let skipped = [10, 11, 50];
    let mut sent = vec![];
    for k in 0..=200u64 {
        let u = (k as f64 * 0.1).sin();
        road.publish(&stamped(k, RoadInput { u1: u, u2: -u, du1: 1.0, du2: 2.0, ..Default::default() }))
            .unwrap();
        if !skipped.contains(&k) {
            sent.push(stamped(k, HalfCarState { y_c: u, phi: 0.1 * u, f1: k as f64, ..Default::default() }));
            state.publish(sent.last().unwrap()).unwrap();
        }
    }
    // Let the recorder drain, then stop it as SIGINT would: no final status was published.
    std::thread::sleep(Duration::from_millis(100));
    rec.shutdown.request();
    let summary = rec.join().unwrap();
    assert_eq!(summary.stop, StopReason::Shutdown);
    let s = summary.topic(HalfCarState::TOPIC).unwrap();
    assert_eq!((s.count, s.first_seq, s.last_seq, s.gaps), (198, Some(0), Some(200), 3));
    let r = summary.topic(RoadInput::TOPIC).unwrap();
    assert_eq!((r.count, r.gaps), (201, 0));
    assert_eq!(summary.topic(SimStatus::TOPIC).unwrap().count, 0);

    let bytes = std::fs::read(&out).unwrap();
    let file = mcap::Summary::read(&bytes).unwrap().expect("finalised on shutdown");
    // 1 kB chunks: a half-car state is 4 + 12 + 13·8 = 120 CDR bytes plus a 22-byte record
    // header, so 7 fit a chunk and 399 messages need well over 20 chunks.
    assert!(file.chunk_indexes.len() > 20, "{} chunks", file.chunk_indexes.len());
    assert!(file.chunk_indexes.iter().all(|c| c.compression.is_empty()), "uncompressed chunks");
    assert_eq!(
        decoded::<HalfCarState>(&bytes, HalfCarState::TOPIC).into_iter().map(|d| d.0).collect::<Vec<_>>(),
        sent
    );
    assert_eq!(decoded::<RoadInput>(&bytes, RoadInput::TOPIC).len(), 201);
    // Every topic of the graph has a channel even when nothing arrived on it.
    assert_eq!(file.channels.len(), 3);
}

#[test]
fn diverged_status_stops_the_recording() {
    let out = out_path("vdp-diverged");
    let sc = scenario("vdp", "none", &out, "", &[]).unwrap();
    let bus = LocalBus::new(4096);
    let rec = RecorderThread::start(&sc, &bus).unwrap();
    let mut stat = bus.publisher::<SimStatus>(SimStatus::TOPIC).unwrap();
    stat.publish(&status(3, STATUS_FLAG_DIVERGED)).unwrap();
    let summary = rec.join().unwrap();
    assert_eq!(summary.stop, StopReason::Diverged);
    let topics: Vec<_> = summary.topics.iter().map(|t| t.topic.as_str()).collect();
    assert_eq!(topics, ["/fracsim/vdp/state", "/fracsim/vdp/dac", "/fracsim/status"]);
    assert!(mcap::Summary::read(&std::fs::read(&out).unwrap()).unwrap().is_some());
}
