//! Lockstep is deterministic: two runs of the same scenario record identical message payloads
//! on every topic (the sim's status in every field but its two wall-clock measurements, step
//! cost and real-time factor).

use fracsim_msgs::{Message, SimStatus};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::GraphRun;

fn record(tag: &str) -> (GraphRun, Recording) {
    // The quarter-car with LQR exercises road, controller, sim and recorder.
    let run = GraphRun::new(tag, "quarter-car-active").unwrap().duration(1.5);
    run.run().unwrap();
    let rec = Recording::open(&run.recording).unwrap();
    (run, rec)
}

#[test]
fn two_lockstep_runs_give_identical_payloads() {
    let (_ra, a) = record("deta");
    let (_rb, b) = record("detb");
    let topics: Vec<&String> = a.topics.keys().collect();
    assert_eq!(topics, b.topics.keys().collect::<Vec<_>>(), "same topics");
    assert!(topics.len() >= 4, "road, state, command, reference, status: {topics:?}");
    for topic in topics {
        if topic == SimStatus::TOPIC {
            // Everything but the two wall-clock measurements (step cost, real-time factor):
            // unpaced lockstep has no deadlines, so overruns and lateness are 0 in both runs.
            let key = |r: &Recording| -> Vec<SimStatus> {
                by_tick::<SimStatus>(r)
                    .unwrap()
                    .into_iter()
                    .map(|s| SimStatus { step_cost_us: 0.0, rtf: 0.0, ..s })
                    .collect()
            };
            assert_eq!(key(&a), key(&b), "status, apart from step cost and real-time factor");
            continue;
        }
        // Order-independent of receive timing: sort payloads by the record's sequence.
        let sorted = |r: &Recording| {
            let mut v: Vec<(u32, Vec<u8>)> =
                r.topics[topic].messages.iter().map(|m| (m.sequence, m.data.clone())).collect();
            v.sort();
            v
        };
        let (pa, pb) = (sorted(&a), sorted(&b));
        assert!(!pa.is_empty(), "{topic} empty");
        assert_eq!(pa.len(), pb.len(), "{topic}: message count");
        let first_diff = pa.iter().zip(&pb).position(|(x, y)| x != y);
        assert_eq!(first_diff, None, "{topic}: payloads differ at message {first_diff:?}");
    }
}
