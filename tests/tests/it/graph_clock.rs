//! The sim's `/clock` through the whole graph: sim, controller and recorder processes over
//! iceoryx2 + ROS 2 (a DDS domain of this test's own), realtime at 1 kHz for 1 s. The recorder
//! subscribes to `/clock` because ros2 is selected and records it as channel `/clock` with the
//! Clock schema and hash; its ticks come from the stamps, and its gap count accounts for every
//! tick between the first and last sample received.

use fracsim_msgs::SimStatus;
use fracsim_msgs::{Clock, RosMessage, Time, CLOCK_TOPIC};
use fracsim_plot::recording::{decode_cdr, Recording};
use fracsim_plot::series::by_tick;
use fracsim_recorder::sink::{SUMMARY_METADATA_NAME, TYPE_HASH_METADATA_KEY};
use fracsim_recorder::type_hash::type_hash_of;
use fracsim_tests::graph::{kept_time, GraphRun};

const STEP_NS: u64 = 1_000_000;
/// Fraction of the stream (first to last tick received) the recorder must get. The sim's /clock
/// writer keeps 64 samples (`[transport.ros2] history_depth`), the recorder's reader 256, so
/// only a DDS thread stalled for > 64 ms loses samples; VM stalls are ≤ ~28 ms (DESIGN §8) when
/// the run keeps time (asserted only then: see `kept_time`).
const MIN_FRACTION: f64 = 0.95;

#[test]
fn realtime_graph_over_ros2_records_the_sims_clock() {
    let domain = fracsim_transport::ros2::claim_domain().expect("a free DDS domain");
    let run = GraphRun::new("clk", "msd-open-loop")
        .unwrap()
        .duration(1.0)
        .set("transport.transports=[\"iceoryx2\",\"ros2\"]")
        .set(&format!("transport.ros2.domain_id={domain}"))
        .set("sim.mode=\"realtime\"");
    run.run().unwrap();
    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised, "recording not finalised");
    let clock = rec.topics.get(CLOCK_TOPIC).expect("a /clock channel");
    assert_eq!(clock.schema_name, Clock::ROS_TYPE);
    let bytes = std::fs::read(&run.recording).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let channel = summary.channels.values().find(|c| c.topic == CLOCK_TOPIC).unwrap();
    assert_eq!(channel.metadata[TYPE_HASH_METADATA_KEY], type_hash_of::<Clock>().unwrap());
    // Every sample's MCAP sequence is its tick, and its stamp is tick · step, as the sim sent it.
    let ticks: Vec<u64> = clock
        .messages
        .iter()
        .map(|m| {
            let c: Clock = decode_cdr(&m.data).unwrap();
            assert_eq!(c.clock, Time::from_tick(u64::from(m.sequence), STEP_NS));
            u64::from(m.sequence)
        })
        .collect();
    assert!(ticks.windows(2).all(|w| w[0] < w[1]), "ticks increase");
    let (first, last) = (ticks[0], *ticks.last().unwrap());
    let index = summary.metadata_indexes.iter().find(|i| i.name == SUMMARY_METADATA_NAME).unwrap();
    let meta = mcap::read::metadata(&bytes, index).unwrap().metadata;
    let gaps: u64 = meta["/clock.gaps"].parse().unwrap();
    assert_eq!(meta["/clock.first_seq"], first.to_string());
    assert_eq!(ticks.len() as u64 + gaps, last - first + 1, "received + gaps = sent between first and last");
    let span = (last - first + 1) as f64;
    eprintln!(
        "/clock: {} samples, ticks {first}..={last}, gaps {gaps} ({:.1} % of the stream)",
        ticks.len(),
        100.0 * ticks.len() as f64 / span
    );
    let last_status = *by_tick::<SimStatus>(&rec).unwrap().last().expect("a sim status");
    if kept_time(&last_status) {
        assert!(ticks.len() as f64 >= MIN_FRACTION * span, "{} of {span}", ticks.len());
    }
    // 1 s at 1 kHz: the stream reaches the end of the run.
    assert!(last >= 990, "last tick {last}");
}

/// A lockstep run at pace max sends `/clock` every `rate_hz / max_pace_clock_rate_hz` ticks and
/// at the last, not every tick: the recorder gets that stream whole (no gap counted on its
/// stride) while the graph runs far faster than real time.
#[test]
fn lockstep_at_pace_max_decimates_the_clock_to_its_documented_rate() {
    let domain = fracsim_transport::ros2::claim_domain().expect("a free DDS domain");
    let run = GraphRun::new("clkmax", "msd-open-loop")
        .unwrap()
        .duration(10.0)
        .set("transport.transports=[\"iceoryx2\",\"ros2\"]")
        .set(&format!("transport.ros2.domain_id={domain}"))
        .set("sim.mode=\"lockstep\"")
        .set("sim.pace=\"max\"")
        .set("sim.max_pace_clock_rate_hz=20.0");
    run.run().unwrap();
    let rec = Recording::open(&run.recording).unwrap();
    let ticks: Vec<u64> = rec.topics[CLOCK_TOPIC].messages.iter().map(|m| u64::from(m.sequence)).collect();
    // 1 kHz / 20 Hz: every 50th tick of 0..=10 000.
    let every: Vec<u64> = (0..=10_000).step_by(50).collect();
    let bytes = std::fs::read(&run.recording).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let index = summary.metadata_indexes.iter().find(|i| i.name == SUMMARY_METADATA_NAME).unwrap();
    let meta = mcap::read::metadata(&bytes, index).unwrap().metadata;
    let gaps: u64 = meta["/clock.gaps"].parse().unwrap();
    eprintln!("/clock at pace max: {} samples, gaps {gaps}", ticks.len());
    assert!(ticks.iter().all(|k| k.is_multiple_of(50)), "a /clock sample off the 50-tick grid: {ticks:?}");
    assert_eq!(
        ticks.len() as u64 + gaps,
        ticks.last().unwrap() / 50 - ticks[0] / 50 + 1,
        "gaps on the stride"
    );
    // DDS may lose a sample of a run this fast; 95 % of the 201 arrive (the same bound as in
    // real time), and the stream reaches the last tick.
    assert!(ticks.len() as f64 >= MIN_FRACTION * every.len() as f64, "{} of {}", ticks.len(), every.len());
    assert_eq!(ticks.last(), Some(&10_000));
}
