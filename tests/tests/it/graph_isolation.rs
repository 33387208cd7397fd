//! Two rigs on one host and one ROS 2 domain, both started with the launcher's defaults (no
//! namespace, the default iceoryx2 file prefix), the second while the first runs: run.sh gives
//! each run a namespace of its own, so neither graph hears the other, over iceoryx2 or ROS 2,
//! and each recording holds exactly its own run.

use std::time::Duration;

use fracsim_msgs::{HalfCarState, RoadInput, SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_FINISHED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::{kept_time, wait_until, GraphRun};

fn rig(tag: &str, duration_s: f64, speed_kmh: f64) -> GraphRun {
    GraphRun::new(tag, "half-car")
        .unwrap()
        .launcher_isolation()
        .set("sim.mode=\"realtime\"")
        .set("transport.transports=[\"iceoryx2\", \"ros2\"]")
        .set(&format!("road.speed_kmh={speed_kmh}"))
        .duration(duration_s)
}

/// The namespace run.sh says it chose.
fn namespace(stderr: &str) -> String {
    let line = stderr.lines().find(|l| l.contains(" in namespace ")).unwrap_or_else(|| panic!("{stderr}"));
    line.split(" in namespace ").nth(1).unwrap().split_whitespace().next().unwrap().to_string()
}

/// The checks on one rig's recording: its own ticks only, each once, its own road applied.
fn holds_exactly_its_own_run(run: &GraphRun, ticks: u64) {
    let rec = Recording::open(&run.recording).unwrap();
    // Events (parameter changes) may share a tick; every other topic has one sample per tick.
    for (topic, t) in
        rec.topics.iter().filter(|(topic, _)| !fracsim_msgs::EVENT_TOPICS.contains(&topic.as_str()))
    {
        let mut seqs: Vec<u32> = t.messages.iter().map(|m| m.sequence).collect();
        seqs.sort_unstable();
        let n = seqs.len();
        seqs.dedup();
        assert_eq!(n, seqs.len(), "{}: {topic} holds repeated ticks", run.recording.display());
        assert!(seqs.last().is_some_and(|s| u64::from(*s) <= ticks), "{topic} beyond tick {ticks}");
    }
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (ticks, STATUS_FLAG_FINISHED), "{last:?}");
    // Every state applied this rig's road: the sample its road published for that tick (or, in
    // a run the VM stalled, an earlier one of its own).
    let roads: std::collections::BTreeMap<u64, (f64, f64)> =
        by_tick::<RoadInput>(&rec).unwrap().iter().map(|r| (r.seq, (r.u1, r.u2))).collect();
    let on_time = kept_time(&last);
    let states = by_tick::<HalfCarState>(&rec).unwrap();
    assert!(states.len() as u64 > ticks * 9 / 10, "{} of {ticks} states", states.len());
    for s in &states {
        let applied = (s.u1, s.u2);
        if roads.get(&s.seq).is_none_or(|r| *r == applied) {
            continue;
        }
        let earlier = roads.range(s.seq.saturating_sub(64)..s.seq).any(|(_, r)| *r == applied);
        assert!(!on_time && earlier, "tick {}: applied {applied:?}, not this rig's road", s.seq);
    }
}

#[test]
fn two_rigs_started_with_defaults_on_one_host_and_domain_each_record_exactly_their_own_run() {
    let domain = fracsim_transport::ros2::claim_domain().expect("a free DDS domain");
    let a = rig("isoa", 3.0, 60.0).env("ROS_DOMAIN_ID", &domain.to_string());
    let b = rig("isob", 1.5, 35.0).env("ROS_DOMAIN_ID", &domain.to_string());
    let first = a.spawn().unwrap();
    let started =
        wait_until(Duration::from_secs(30), || first.output_so_far().1.contains("fracsim-sim ready"));
    assert!(started, "{:?}", first.output_so_far());
    let second = b.spawn().unwrap();
    let (out_a, out_b) = (first.wait_with_output().unwrap(), second.wait_with_output().unwrap());
    let (err_a, err_b) = (String::from_utf8_lossy(&out_a.stderr), String::from_utf8_lossy(&out_b.stderr));
    assert!(out_a.status.success(), "first rig: {err_a}\n{}", String::from_utf8_lossy(&out_a.stdout));
    assert!(out_b.status.success(), "second rig: {err_b}\n{}", String::from_utf8_lossy(&out_b.stdout));
    let (ns_a, ns_b) = (namespace(&err_a), namespace(&err_b));
    assert!(ns_a.starts_with("run_") && ns_b.starts_with("run_") && ns_a != ns_b, "{ns_a} {ns_b}");
    holds_exactly_its_own_run(&a, 3000);
    holds_exactly_its_own_run(&b, 1500);
    eprintln!("two rigs at once: namespaces {ns_a} and {ns_b}, each recording its own run only");
}
