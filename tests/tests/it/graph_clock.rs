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
