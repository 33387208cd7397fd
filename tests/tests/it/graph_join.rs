//! Joining a real-time run from outside, as a HIL user does: the launcher leaves the road or the
//! controller to the user (`--external`) and prints the line to join with; the node started
//! from that line 0.5 s, 2 s or 4 s later sees state 0 (iceoryx2 keeps the newest state for
//! subscribers that open), the sim's first tick starts as soon as that node's first samples are
//! in, nothing is counted lost, and every tick applies the sample of its own tick (or holds an
//! earlier one, counted). A controller joins a ROS 2-only run the same way, and
//! `fracsim-replay --follow-sim` joins as the road from the same line. An outside iceoryx2
//! reader opened mid-run gets a state at once (~10 ms); an outside ROS 2 reader once DDS
//! discovery has matched it (100-120 ms after its reader opened, measured).

use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use fracsim_msgs::{
    Command as Cmd, HalfCarState, Message, MsdState, RoadInput, SimStatus, STATUS_FLAG_FINISHED,
};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::{node_binary, wait_until, GraphProcess, GraphRun};

/// The joiner's first samples must start the run within this long (the bound).
const FIRST_TICK_LIMIT: Duration = Duration::from_millis(100);
/// An outside ROS 2 reader's first state must come within this long of creating its node:
/// DDS discovery (SPDP then SEDP between the participants) comes first; measured below.
const ROS2_FIRST_STATE_LIMIT: Duration = Duration::from_millis(1000);
/// Simulated duration of each run (s).
const DURATION_S: f64 = 1.0;
const TICKS: u64 = 1000;

/// The `--set` values of the join line the launcher printed on stderr (`--set '...'` each).
fn join_sets(stderr: &str) -> Vec<String> {
    let line =
        stderr.lines().find(|l| l.contains("join this run with:")).unwrap_or_else(|| panic!("{stderr}"));
    line.split(" --set '").skip(1).map(|part| part.split('\'').next().unwrap().to_string()).collect()
}

/// The `ROS_DOMAIN_ID=<d>` the join line starts with, if it does.
fn join_domain(stderr: &str) -> Option<String> {
    let line = stderr.lines().find(|l| l.contains("join this run with:"))?;
    let rest = line.split("join this run with: ").nth(1)?;
    rest.strip_prefix("ROS_DOMAIN_ID=").and_then(|r| r.split(' ').next()).map(str::to_string)
}

/// The command of `node` from the printed join line alone (the ROS 2 domain, the scenario file,
/// its `--set`s): nothing of the test's own isolation is added, so a line missing the
/// namespace, the iceoryx2 prefix or the domain could not join.
fn join_command(run: &GraphRun, graph: &GraphProcess, node: &str) -> Command {
    let printed = graph.output_so_far().1;
    let scenario =
        fracsim_tests::graph::repo_root().join(format!("launch-scripts/scenarios/{}.toml", run.scenario));
    let mut c = Command::new(node_binary(node).unwrap());
    c.env_remove("ROS_DOMAIN_ID");
    if let Some(d) = join_domain(&printed) {
        c.env("ROS_DOMAIN_ID", d);
    }
    c.arg("--scenario").arg(scenario);
    for kv in join_sets(&printed) {
        c.arg("--set").arg(kv);
    }
    c.env_remove("FRACSIM_SUPERVISOR_PID").stdin(Stdio::null()).process_group(0);
    c
}

/// Starts `node` from the join line with the run's duration.
fn join(run: &GraphRun, graph: &GraphProcess, node: &str) -> Child {
    let mut c = join_command(run, graph, node);
    c.arg("--duration").arg(DURATION_S.to_string());
    c.stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap()
}

/// Starts the real-time `scenario` with `node` external and waits for its join line.
fn start_joinable(run: &GraphRun) -> GraphProcess {
    let graph = run.spawn().unwrap();
    let printed =
        wait_until(Duration::from_secs(30), || graph.output_so_far().1.contains("join this run with:"));
    assert!(printed, "no join line: {:?}", graph.output_so_far());
    graph
}

/// Runs `scenario` in real time with `node` external, started `after` the join line (over ROS 2
/// alone with `ros2_only`); returns the recording and the launcher's stderr.
fn joined_run(
    tag: &str,
    scenario: &str,
    node: &str,
    after: Duration,
    ros2_only: bool,
) -> (Recording, String) {
    let mut run = GraphRun::new(tag, scenario)
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .duration(DURATION_S)
        .external(node);
    if ros2_only {
        run = run
            .set("transport.transports=[\"ros2\"]")
            .env("ROS_DOMAIN_ID", &crate::graph_ros2_only::domain());
    }
    let graph = start_joinable(&run);
    std::thread::sleep(after);
    let mut joiner = join(&run, &graph, node);
    let out = graph.wait_with_output().unwrap();
    let joined = joiner.wait().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "run.sh: {stderr}\n{}", String::from_utf8_lossy(&out.stdout));
    assert!(joined.success(), "the joiner: {joined}");
    assert!(run.processes_left().is_empty(), "{:?}", run.processes_left());
    (Recording::open(&run.recording).unwrap(), stderr)
}

/// Publish time (ns) of the recorded message of `topic` whose tick is `seq`.
fn sent_at(rec: &Recording, topic: &str, seq: u64) -> u64 {
    let m = rec.topics[topic].messages.iter().find(|m| u64::from(m.sequence) == seq);
    m.unwrap_or_else(|| panic!("{topic}: no tick {seq}")).publish_time_ns
}

/// The run finished, counted nothing lost, and its first tick (state 1) went out within
/// [`FIRST_TICK_LIMIT`] of the joiner's first sample (`topic` tick 0).
fn started_at_once_and_lost_nothing(
    rec: &Recording,
    topic: &str,
    after: Duration,
    ros2_only: bool,
) -> SimStatus {
    let last = *by_tick::<SimStatus>(rec).unwrap().last().unwrap();
    assert_eq!((last.seq, last.flags & STATUS_FLAG_FINISHED), (TICKS, STATUS_FLAG_FINISHED), "{last:?}");
    assert_eq!((last.road_lost, last.command_lost, last.reference_lost), (0, 0, 0), "{last:?}");
    let joined = sent_at(rec, topic, 0);
    let first_tick =
        Duration::from_nanos(sent_at(rec, fracsim_scenario_state(rec), 1).saturating_sub(joined));
    eprintln!(
        "joined {after:?} after the join line: first tick {first_tick:?} after the joiner's first sample"
    );
    assert!(first_tick < FIRST_TICK_LIMIT, "first tick {first_tick:?} after the joiner's first sample");
    // State 0 went out before the joiner existed; the joiner saw it all the same. (Over ROS 2
    // alone the sim writes state 0 only once the joiner's reader matched: volatile DDS keeps
    // nothing for a reader matched later.)
    if !ros2_only {
        assert!(sent_at(rec, fracsim_scenario_state(rec), 0) + after.as_nanos() as u64 / 2 < joined);
    }
    last
}

/// The model state topic of the recording.
fn fracsim_scenario_state(rec: &Recording) -> &'static str {
    [HalfCarState::TOPIC, MsdState::TOPIC].into_iter().find(|t| rec.topics.contains_key(*t)).unwrap()
}

/// u₁ of the half-car scenario's harmonic road at tick k (A = 5 cm, L = 15 m, 60 km/h).
fn harmonic_u1(k: u64) -> f64 {
    0.05 * (2.0 * std::f64::consts::PI * (60.0 / 3.6) * (k as f64 * 1e-3) / 15.0).sin()
}

fn road_joins_after(tag: &str, after: Duration) {
    let (rec, _) = joined_run(tag, "half-car", "road", after, false);
    applied_the_road_of_each_tick(&rec, after);
}

/// The run started at once from the road's first sample, and every tick applied the road of
/// its own tick or held an earlier one, counted.
fn applied_the_road_of_each_tick(rec: &Recording, after: Duration) {
    let last = started_at_once_and_lost_nothing(rec, RoadInput::TOPIC, after, false);
    // Every road sample 0..=N was published (the road started at tick 0) and recorded.
    let roads = by_tick::<RoadInput>(rec).unwrap();
    assert_eq!(roads.len() as u64, TICKS + 1, "road samples");
    // State k + 1 applied road k + 1, or held an earlier sample and said so: never another
    // time's sample uncounted.
    let mut held = 0;
    for s in by_tick::<HalfCarState>(rec).unwrap().iter().filter(|s| s.seq > 0) {
        if (s.u1 - harmonic_u1(s.seq)).abs() > 1e-12 {
            let earlier = (0..s.seq).any(|j| (s.u1 - harmonic_u1(j)).abs() < 1e-12);
            assert!(earlier, "state {} applied u1 = {} of no earlier tick", s.seq, s.u1);
            held += 1;
        }
    }
    assert_eq!(held, last.road_held, "every tick that held its road is counted: {last:?}");
}

fn controller_joins_after(tag: &str, after: Duration, ros2_only: bool) {
    let (rec, _) = joined_run(tag, "msd-state-feedback", "controller", after, ros2_only);
    let last = started_at_once_and_lost_nothing(&rec, Cmd::TOPIC, after, ros2_only);
    let commands: std::collections::BTreeMap<u64, f64> =
        by_tick::<Cmd>(&rec).unwrap().iter().map(|c| (c.seq, c.u1)).collect();
    assert_eq!(commands.len() as u64, TICKS + 1, "the joiner answered every state");
    // State k + 1 shows the force of step k: Command k, or an earlier command held (counted).
    let mut held = 0;
    for s in by_tick::<MsdState>(&rec).unwrap().iter().filter(|s| s.seq > 0) {
        if s.u != commands[&(s.seq - 1)] {
            assert!(
                commands.range(..s.seq - 1).any(|(_, u)| *u == s.u),
                "state {}: force {} of no command",
                s.seq,
                s.u
            );
            held += 1;
        }
    }
    assert_eq!(held, last.command_held, "every tick that held its command is counted: {last:?}");
}

#[test]
fn a_road_joining_half_a_second_after_the_join_line_starts_the_run_at_once() {
    road_joins_after("jroad05", Duration::from_millis(500));
}

#[test]
fn a_road_joining_two_seconds_after_the_join_line_starts_the_run_at_once() {
    road_joins_after("jroad2", Duration::from_secs(2));
}

#[test]
fn a_road_joining_four_seconds_after_the_join_line_starts_the_run_at_once() {
    road_joins_after("jroad4", Duration::from_secs(4));
}

#[test]
fn a_controller_joining_half_a_second_after_the_join_line_starts_the_run_at_once() {
    controller_joins_after("jctl05", Duration::from_millis(500), false);
}

#[test]
fn a_controller_joining_two_seconds_after_the_join_line_starts_the_run_at_once() {
    controller_joins_after("jctl2", Duration::from_secs(2), false);
}

#[test]
fn a_controller_joining_four_seconds_after_the_join_line_starts_the_run_at_once() {
    controller_joins_after("jctl4", Duration::from_secs(4), false);
}

/// Over ROS 2 alone (what a HIL controller on another machine uses) the joiner is found by
/// discovery and matched before the sim writes state 0; the run starts from the joiner's first
/// command as over iceoryx2. (A state 0 lost on the way is written again while the sim waits:
/// `conformance_ros2::update_connections_reaches_a_reader_matched_after_the_sample_was_written`,
/// `graph_two_hosts`.)
#[test]
fn a_controller_joining_over_ros2_alone_two_seconds_after_the_join_line_starts_the_run_at_once() {
    controller_joins_after("jctlros2", Duration::from_secs(2), true);
}

/// `fracsim-replay --follow-sim` feeding the road from a recording, started from the join line
/// (as it is: replay takes every `--set` and uses the transport section) 2 s after it.
#[test]
fn a_replay_following_the_sim_joining_two_seconds_after_the_join_line_starts_the_run_at_once() {
    // The road samples to play: a lockstep run of the same scenario (the road is a function of
    // the tick).
    let source = GraphRun::new("jrepsrc", "half-car").unwrap().duration(DURATION_S);
    source.run().unwrap();
    let run = GraphRun::new("jreplay", "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .duration(DURATION_S)
        .external("road");
    let graph = start_joinable(&run);
    let after = Duration::from_secs(2);
    std::thread::sleep(after);
    let mut replay = join_command(&run, &graph, "replay");
    replay.arg(&source.recording).args(["--follow-sim", "--topics", RoadInput::TOPIC]);
    let replay = replay.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let out = graph.wait_with_output().unwrap();
    let replayed = replay.wait_with_output().unwrap();
    assert!(out.status.success(), "run.sh: {}", String::from_utf8_lossy(&out.stderr));
    let replay_err = String::from_utf8_lossy(&replayed.stderr);
    assert!(replayed.status.success(), "replay: {replay_err}");
    applied_the_road_of_each_tick(&Recording::open(&run.recording).unwrap(), after);
}

/// An outside ROS 2 reader (ros2-client, as `ros2 topic echo` would be) opened mid-run: its
/// first state comes once DDS discovery has matched it, measured here.
#[test]
fn an_outside_ros2_reader_opened_mid_run_gets_a_state_once_discovered() {
    use fracsim_transport::ros2::{Ros2Node, TopicQos};
    let domain = crate::graph_ros2_only::domain();
    let run = GraphRun::new("jrostap", "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set("transport.transports=[\"iceoryx2\", \"ros2\"]")
        .env("ROS_DOMAIN_ID", &domain)
        .duration(4.0);
    let graph = run.spawn().unwrap();
    assert!(wait_until(Duration::from_secs(30), || graph.output_so_far().1.contains("fracsim-sim ready")));
    std::thread::sleep(Duration::from_millis(1500));
    let opened = Instant::now();
    let node = Ros2Node::in_namespace("outside_ros2_tap", domain.parse().unwrap(), &run.id).unwrap();
    let states = node.create_subscriber::<HalfCarState>(HalfCarState::TOPIC, TopicQos::STATE, 64).unwrap();
    let ports_open = opened.elapsed();
    let mut first = None;
    while first.is_none() && opened.elapsed() < Duration::from_secs(5) {
        first = states.recv_timeout(Duration::from_millis(5)).unwrap().map(|s| (s.seq, opened.elapsed()));
    }
    let (seq, waited) = first.expect("no state within 5 s");
    eprintln!("outside ROS 2 reader: state {seq} {waited:?} after creating its node (its reader open after {ports_open:?})");
    assert!(waited < ROS2_FIRST_STATE_LIMIT && seq > 500, "state {seq} after {waited:?}");
    drop(states);
    drop(node);
    let out = graph.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn an_outside_iceoryx2_reader_opened_mid_run_gets_a_state_at_once() {
    use fracsim_transport::config::Iceoryx2Config;
    use fracsim_transport::iox::IoxNode;
    use fracsim_transport::Subscriber;
    let run = GraphRun::new("jtap", "half-car").unwrap().set("sim.mode=\"realtime\"").duration(3.0);
    let graph = run.spawn().unwrap();
    assert!(wait_until(Duration::from_secs(30), || graph.output_so_far().1.contains("fracsim-sim ready")));
    std::thread::sleep(Duration::from_millis(1500));
    let settings = Iceoryx2Config { file_prefix: Some(format!("{}_", run.id)), ..Iceoryx2Config::default() };
    let opened = Instant::now();
    let node = IoxNode::new("outside_tap", &run.id, &settings).unwrap();
    let mut states = node.subscriber::<HalfCarState>(HalfCarState::TOPIC).unwrap();
    let mut first = None;
    while first.is_none() && opened.elapsed() < Duration::from_secs(2) {
        first = states.try_recv().unwrap().map(|s| (s.seq, opened.elapsed()));
    }
    let (seq, waited) = first.expect("no state within 2 s");
    eprintln!("outside reader: state {seq} {waited:?} after opening its port");
    assert!(waited < FIRST_TICK_LIMIT && seq > 500, "state {seq} after {waited:?}");
    drop(states);
    drop(node);
    let out = graph.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
