//! The rig across two hosts: the sim and the recorder on host A, the controller under test on
//! host B, talking ROS 2 only over the one link between them (network namespaces joined by
//! veth and a link that drops and delays frames: [`fracsim_tests::two_hosts`]). Lockstep gives
//! one host's payloads, also over a link that loses 5 % of its frames (every lockstep stream is
//! reliable); real time over a lossy link counts what it lost; a 2 ms link shows in the age of
//! the commands the sim applies.

use std::time::Duration;

use fracsim_msgs::{
    Command, Message, MsdState, Reference, SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_FINISHED,
    STATUS_FLAG_INPUT_HELD,
};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::{kept_time, GraphRun};
use fracsim_tests::two_hosts::{LinkCounts, TwoHosts};

use crate::graph_ros2_only::{domain, payloads};

const SCENARIO: &str = "msd-state-feedback";
const ROS2_ONLY: &str = "transport.transports=[\"ros2\"]";

/// Runs SCENARIO with sim and recorder on host A and the controller on host B, over a link that
/// drops `loss` of the frames and delays the rest by `delay_ms`; returns the run (its
/// recording), the sim's last status and what the link did.
fn across(
    hosts: &mut TwoHosts,
    tag: &str,
    mode: &str,
    duration_s: f64,
    loss: f64,
    delay_ms: f64,
) -> (GraphRun, SimStatus, LinkCounts) {
    hosts.start_link(loss, delay_ms, 7).unwrap();
    let run = GraphRun::new(tag, SCENARIO)
        .unwrap()
        .set(ROS2_ONLY)
        .set(&format!("sim.mode=\"{mode}\""))
        .env("ROS_DOMAIN_ID", &domain())
        .duration(duration_s)
        .external("controller")
        .on_host(&hosts.a)
        .timeout(Duration::from_secs(150));
    let graph = run.spawn().unwrap();
    let mut controller = run.node_command("controller").unwrap();
    for (k, v) in &run.env {
        controller.env(k, v);
    }
    let mut controller = hosts.on(&hosts.b, &controller).spawn().unwrap();
    let out = graph.wait_with_output().unwrap();
    let controller_status = controller.wait().unwrap();
    let link = hosts.stop_link().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "host A: {stderr}\n{}", String::from_utf8_lossy(&out.stdout));
    assert!(controller_status.success(), "host B's controller: {controller_status}");
    let rec = Recording::open(&run.recording).unwrap();
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    eprintln!(
        "{tag}: link A→B {} frames ({} dropped), B→A {} ({} dropped); command age p50/p99/max {}/{}/{} ticks, \
         held {}, late {}; sim lateness p99 {:.0} µs",
        link.a_to_b.0, link.a_to_b.1, link.b_to_a.0, link.b_to_a.1,
        last.command_age_p50, last.command_age_p99, last.command_age_max, last.command_held, last.command_late,
        last.lateness_p99_us
    );
    (run, last, link)
}

fn finished(last: &SimStatus, ticks: u64) {
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (ticks, STATUS_FLAG_FINISHED), "{last:?}");
}

/// The one-host reference: the same lockstep run over iceoryx2.
fn one_host(tag: &str, duration_s: f64) -> Recording {
    let run = GraphRun::new(tag, SCENARIO).unwrap().duration(duration_s);
    run.run().unwrap();
    Recording::open(&run.recording).unwrap()
}

/// `topic` of `rec` holds the payloads of `reference` for ticks `0..=last`, every one.
fn same_as(rec: &Recording, reference: &Recording, topic: &str, last: u32) {
    let (got, want) = (payloads(rec, topic), payloads(reference, topic));
    let ticks: Vec<u32> = (0..=last).collect();
    assert_eq!(got.keys().copied().filter(|&k| k <= last).collect::<Vec<_>>(), ticks, "{topic}: ticks");
    let diff = ticks.iter().find(|k| got.get(k) != want.get(k));
    assert_eq!(diff, None, "{topic}: payload differs from one host's at tick {diff:?}");
}

#[test]
fn lockstep_across_two_hosts_over_ros2_gives_the_payloads_of_one_host() {
    let Some(mut hosts) = TwoHosts::create() else { return };
    let (run, last, link) = across(&mut hosts, "twoclean", "lockstep", 1.0, 0.0, 0.0);
    finished(&last, 1000);
    assert!(link.a_to_b.0 > 1000 && link.b_to_a.0 > 1000, "the graph's traffic crossed the link: {link:?}");
    let reference = one_host("twocleanref", 1.0);
    let rec = Recording::open(&run.recording).unwrap();
    for topic in [MsdState::TOPIC, Command::TOPIC, Reference::TOPIC] {
        same_as(&rec, &reference, topic, 1000);
    }
}

#[test]
fn lockstep_across_a_link_losing_5_percent_of_its_frames_still_gives_the_payloads_of_one_host() {
    let Some(mut hosts) = TwoHosts::create() else { return };
    // Each loss stalls the loop until the writer's next heartbeat (RustDDS: ≤ 1 s) asks for the
    // repair, so a short run: 100 ticks, ≈ 35 frames lost.
    let (run, last, link) = across(&mut hosts, "twoloss", "lockstep", 0.1, 0.05, 0.0);
    finished(&last, 100);
    assert!(link.a_to_b.1 > 0 && link.b_to_a.1 > 0, "the link lost frames both ways: {link:?}");
    let reference = one_host("twolossref", 0.1);
    let rec = Recording::open(&run.recording).unwrap();
    // The reliable command and reference topics arrived whole, so the sim stepped exactly as on
    // one host. (Command and reference 100, for a tick the sim never steps, may be lost after the
    // run: a frame of theirs lost on the link is resent only after the next heartbeat, up to 1 s
    // later, and the controller cannot wait for its acknowledgment through ros2-client; seen
    // once in a full test run.)
    same_as(&rec, &reference, MsdState::TOPIC, 100);
    same_as(&rec, &reference, Command::TOPIC, 99);
    same_as(&rec, &reference, Reference::TOPIC, 99);
    assert_eq!((last.command_held, last.dropped), (0, 0), "{last:?}");
}

#[test]
fn realtime_across_a_lossy_link_counts_the_states_the_controller_never_saw() {
    let Some(mut hosts) = TwoHosts::create() else { return };
    let (run, last, link) = across(&mut hosts, "twortloss", "realtime", 2.0, 0.05, 0.0);
    finished(&last, 2000);
    assert!(link.a_to_b.1 > 0, "{link:?}");
    let rec = Recording::open(&run.recording).unwrap();
    // Best-effort states lost on the way to B are never answered: the recording's command topic
    // has those ticks missing, counted, and the sim held the command at each of them.
    let commands = payloads(&rec, Command::TOPIC);
    let (first, end) = (*commands.keys().next().unwrap(), *commands.keys().last().unwrap());
    let missing = u64::from(end - first + 1) - commands.len() as u64;
    eprintln!("real time over a 5 % lossy link: {missing} of {} commands missing (states lost), the sim held {} ticks", end - first + 1, last.command_held);
    assert!(missing > 0 && missing < 400, "{missing} commands missing");
    assert!(last.command_held >= missing, "{missing} missing commands, {} ticks held", last.command_held);
    assert_ne!(last.flags & STATUS_FLAG_INPUT_HELD, 0, "{last:?}");
    assert_eq!(payloads(&rec, MsdState::TOPIC).len(), 2001, "host A's recorder has every state");
}

#[test]
fn realtime_across_a_2ms_link_the_command_age_grows_by_the_round_trip() {
    let Some(mut hosts) = TwoHosts::create() else { return };
    let (_fast, direct, _) = across(&mut hosts, "twort0", "realtime", 2.0, 0.0, 0.0);
    let (_slow, delayed, _) = across(&mut hosts, "twort2", "realtime", 2.0, 0.0, 2.0);
    finished(&direct, 2000);
    finished(&delayed, 2000);
    let growth = delayed.command_age_p50 - direct.command_age_p50;
    eprintln!(
        "2 ms each way: command age p50 {} → {} ticks (+{growth}; the round trip is 4 ms = 4 ticks at 1 kHz)",
        direct.command_age_p50, delayed.command_age_p50
    );
    // A command cannot come back before the 4 ms round trip: growth ≥ 3 with a tick of
    // rounding, stalls or not (they only age commands more, and p50 ignores a few of them).
    let ages = format!("command age p50 {} → {} ticks", direct.command_age_p50, delayed.command_age_p50);
    assert!(growth >= 3, "{ages}: grew by {growth} ticks only");
    if kept_time(&direct) && kept_time(&delayed) {
        // On time, the emulator's and the DDS threads' scheduling add at most ~4 ms on top.
        assert!(growth <= 8, "{ages}: grew by {growth} ticks");
    }
}
