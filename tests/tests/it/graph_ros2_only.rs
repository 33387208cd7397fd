//! Graphs whose nodes talk over ROS 2 only — the deployment across hosts, where iceoryx2 (one
//! host) cannot go. Each publisher waits for the graph's subscribers to match before its first
//! sample, and lockstep offers every stream reliable, so lockstep over DDS gives exactly the
//! payloads of lockstep over iceoryx2; real time runs to the end; a subscriber that never comes
//! and a transport set that cannot reach the other processes are named.

use std::collections::BTreeMap;

use fracsim_msgs::{SimStatus, CLOCK_TOPIC, STATUS_FLAGS_FINAL, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::{kept_time, GraphRun};

const ROS2_ONLY: &str = "transport.transports=[\"ros2\"]";

/// A DDS domain no other test process holds.
pub(crate) fn domain() -> String {
    fracsim_transport::ros2::claim_domain().expect("a free DDS domain").to_string()
}

/// Each topic's payloads by MCAP sequence (= tick), every tick once.
pub(crate) fn payloads(rec: &Recording, topic: &str) -> BTreeMap<u32, Vec<u8>> {
    let t = rec.topics.get(topic).unwrap_or_else(|| panic!("no {topic} in the recording"));
    let by_seq: BTreeMap<u32, Vec<u8>> = t.messages.iter().map(|m| (m.sequence, m.data.clone())).collect();
    assert_eq!(by_seq.len(), t.messages.len(), "{topic}: a tick recorded twice");
    by_seq
}

fn lockstep(tag: &str, scenario: &str, duration_s: f64, ros2: bool) -> (GraphRun, Recording) {
    let mut run = GraphRun::new(tag, scenario).unwrap().duration(duration_s);
    if ros2 {
        run = run.set(ROS2_ONLY).env("ROS_DOMAIN_ID", &domain());
    }
    let out = run.run().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    if ros2 {
        eprintln!(
            "{}",
            stderr.lines().filter(|l| l.contains("real-time factor")).collect::<Vec<_>>().join("\n")
        );
    }
    let rec = Recording::open(&run.recording).unwrap();
    (run, rec)
}

/// Lockstep over ROS 2 only and over iceoryx2 only record the same payloads, tick for tick, on
/// every topic the two graphs share (the ROS 2 one has `/clock` besides), and each holds every
/// tick: nothing published into the void at the start, nothing lost on the way.
fn same_payloads_across_transports(scenario: &str, duration_s: f64, topics: &[&str]) {
    let ticks = (duration_s * 1000.0).round() as u32;
    let (_a, iox) = lockstep(&format!("{scenario}-iox"), scenario, duration_s, false);
    let (_b, dds) = lockstep(&format!("{scenario}-dds"), scenario, duration_s, true);
    for &topic in topics {
        let (p_iox, p_dds) = (payloads(&iox, topic), payloads(&dds, topic));
        // Every topic runs 0..=N: the controller answers state N too (its last command, which
        // must not die queued with the process), the road leads the sim.
        let want: Vec<u32> = (0..=ticks).collect();
        assert_eq!(p_iox.keys().copied().collect::<Vec<_>>(), want, "{topic} over iceoryx2: ticks");
        assert_eq!(p_dds.keys().copied().collect::<Vec<_>>(), want, "{topic} over ROS 2: ticks");
        let first_diff = p_iox.iter().zip(&p_dds).find(|(a, b)| a != b).map(|(a, _)| *a.0);
        assert_eq!(first_diff, None, "{topic}: payloads differ from tick {first_diff:?}");
    }
    let last = *by_tick::<SimStatus>(&dds).unwrap().last().unwrap();
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (u64::from(ticks), STATUS_FLAG_FINISHED));
    // Nothing of the lockstep contract is dropped (the ticks above are whole); `/clock` is
    // best-effort even in lockstep (#15), so the only drops allowed are clock ticks the
    // recording lacks (seen under CI load: 2 of 1 001).
    let clock_missing = u64::from(ticks + 1).saturating_sub(payloads(&dds, CLOCK_TOPIC).len() as u64);
    assert!(
        last.dropped <= clock_missing,
        "dropped {} samples, only {clock_missing} of them /clock",
        last.dropped
    );
    eprintln!(
        "{scenario}: {} topics × {ticks} ticks identical over iceoryx2 and over ROS 2 only",
        topics.len()
    );
}

#[test]
fn lockstep_msd_over_ros2_only_records_the_payloads_of_iceoryx2() {
    // Sim, controller (command and reference, which the sim reads) and recorder.
    same_payloads_across_transports(
        "msd-state-feedback",
        1.0,
        &["/fracsim/msd/state", "/fracsim/command", "/fracsim/reference"],
    );
}

#[test]
fn lockstep_quarter_car_over_ros2_only_records_the_payloads_of_iceoryx2() {
    // Sim, road, controller (LQR) and recorder: every node of a vehicle graph, closed loop.
    same_payloads_across_transports(
        "quarter-car-active",
        1.0,
        &["/fracsim/quarter_car/state", "/fracsim/road", "/fracsim/command"],
    );
}

#[test]
fn realtime_half_car_over_ros2_only_runs_to_the_end_applying_its_road() {
    let run = GraphRun::new("rtdds", "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set(ROS2_ONLY)
        .env("ROS_DOMAIN_ID", &domain())
        .duration(2.0);
    run.run().unwrap();
    let rec = Recording::open(&run.recording).unwrap();
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (2000, STATUS_FLAG_FINISHED), "{last:?}");
    let states = payloads(&rec, "/fracsim/half_car/state").len();
    let roads = payloads(&rec, "/fracsim/road").len();
    eprintln!(
        "real time over ROS 2 only: {states} of 2001 states and {roads} of 2001 road samples recorded, \
         {} ticks held an input, sim lateness p99 {:.0} µs",
        last.stale_inputs, last.lateness_p99_us
    );
    // Best-effort streams lose only to stalls longer than the DDS histories (64 ticks): 90 %
    // tolerates a few and fails a graph whose road never reached the sim.
    assert!(states >= 1800 && roads >= 1800, "{states} states, {roads} road samples");
    if kept_time(&last) {
        // On time, the road (running `road.lookahead_ticks` = 32 ahead) is rarely held.
        assert!(last.stale_inputs <= 100, "{} ticks held an input", last.stale_inputs);
    }
}

#[test]
fn a_subscriber_that_never_matches_fails_the_run_naming_topic_and_nodes() {
    // The controller is left to the user (--external) and never started: the sim's state has
    // one of its two subscribers (recorder, not controller).
    let run = GraphRun::new("nomatch", "msd-state-feedback")
        .unwrap()
        .set(ROS2_ONLY)
        .set("transport.ros2.match_timeout_ms=1500")
        .env("ROS_DOMAIN_ID", &domain())
        .external("controller")
        .duration(1.0);
    let out = run.spawn().unwrap().wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let want = format!("ROS 2 topic /{}/fracsim/msd/state: 1 of 2 expected subscribers (controller, recorder) matched within 1500 ms", run.id);
    assert!(stderr.contains(&want), "{stderr}");
    // The recorder still finalised the file, ending on the sim's FAILED status at tick 0.
    let rec = Recording::open(&run.recording).unwrap();
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!((last.seq, last.flags & STATUS_FLAG_FAILED), (0, STATUS_FLAG_FAILED), "{last:?}");
    assert!(run.processes_left().is_empty(), "{:?}", run.processes_left());
}

#[test]
fn crossbeam_alone_across_processes_is_refused_before_anything_starts() {
    let run =
        GraphRun::new("xbeam", "msd-state-feedback").unwrap().set("transport.transports=[\"crossbeam\"]");
    let out = run.command().output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("[transport] transports = [\"crossbeam\"]") && stderr.contains("separate processes"),
        "{stderr}"
    );
    assert!(stderr.contains("nothing started") && !run.recording.exists(), "{stderr}");
    assert!(run.processes_left().is_empty());
}
