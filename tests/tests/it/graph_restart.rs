//! Restarts in real time, through the real graph: the road (SIGKILL) or the controller
//! (SIGTERM) goes away mid-run and a new one is started by hand with the same scenario (the
//! launcher leaves it to the test: `--external`). The sim holds the road / zeroes the force
//! after `sim.command_timeout_ms`, counts the loss, picks the new node up within 1 s and applies
//! its samples at the ticks they name; the recording shows the gap and the resumption, and the
//! summary reports them.

use std::process::Child;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use fracsim_msgs::{
    Command, HalfCarState, Message, MsdState, RoadInput, SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_FINISHED,
    STATUS_FLAG_INPUT_LOST,
};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_scenario::SimSection;
use fracsim_tests::graph::{kept_time, send_signal, wait_until, GraphProcess, GraphRun};

const STEP_S: f64 = 1e-3;
/// A restarted node must be applied within this long of its start (the bound).
const PICKUP_LIMIT: Duration = Duration::from_secs(1);

fn unix_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_nanos() as u64
}

/// Starts the external node `name` of `run` (its own process group; the test kills it).
fn start_node(run: &GraphRun, name: &str) -> Child {
    use std::os::unix::process::CommandExt;
    run.node_command(name)
        .unwrap()
        .process_group(0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits for the launcher to say the sim is ready, then `after` more.
fn wait_sim_running(graph: &GraphProcess, after: Duration) {
    let ready = wait_until(Duration::from_secs(30), || graph.output_so_far().1.contains("fracsim-sim ready"));
    assert!(ready, "the sim never got ready: {:?}", graph.output_so_far());
    std::thread::sleep(after);
}

/// The first gap in sorted `seqs`: (last seq before it, first after it).
/// The longest gap in a stream's seqs (a node away), not a few ticks a stalled node skipped.
fn gap(seqs: &[u64]) -> (u64, u64) {
    let w = seqs
        .windows(2)
        .filter(|w| w[1] > w[0] + 1)
        .max_by_key(|w| w[1] - w[0])
        .expect("no gap in the stream");
    (w[0], w[1])
}

/// Log time (ns) of the recorded message of `topic` with MCAP sequence `seq`.
fn log_time(rec: &Recording, topic: &str, seq: u64) -> u64 {
    rec.topics[topic].messages.iter().find(|m| u64::from(m.sequence) == seq).unwrap().log_time_ns
}

/// The road's lead on the sim (`road.lookahead_ticks`, default).
const LOOKAHEAD: u64 = fracsim_scenario::DEFAULT_LOOKAHEAD_TICKS;

/// u₁ of the half-car scenario's harmonic road at tick k (A = 5 cm, L = 15 m, 60 km/h).
fn harmonic_u1(k: u64) -> f64 {
    let v = 60.0 / 3.6;
    0.05 * (2.0 * std::f64::consts::PI * v * (k as f64 * STEP_S) / 15.0).sin()
}

#[test]
fn a_road_killed_and_started_again_is_held_flagged_and_picked_up_at_the_right_ticks() {
    const DURATION_S: f64 = 7.0;
    let n = (DURATION_S / STEP_S).round() as u64;
    let run = GraphRun::new("rsroad", "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .duration(DURATION_S)
        .external("road");
    let mut road = start_node(&run, "road");
    let graph = run.spawn().unwrap();
    wait_sim_running(&graph, Duration::from_millis(2000));
    road.kill().unwrap(); // SIGKILL
    road.wait().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let restarted_at = unix_ns();
    let mut road = start_node(&run, "road");
    let out = graph.wait_with_output().unwrap();
    let _ = road.wait();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "run.sh: {stderr}\n{stdout}");
    assert!(run.processes_left().is_empty(), "{:?}", run.processes_left());

    let rec = Recording::open(&run.recording).unwrap();
    let roads = by_tick::<RoadInput>(&rec).unwrap();
    let seqs: Vec<u64> = roads.iter().map(|r| r.seq).collect();
    let (last_old, first_new) = gap(&seqs);
    // The recording shows the gap: about the 1.5 s the road was away.
    assert!(first_new - last_old > 1000, "gap {last_old}..{first_new}");
    let pickup =
        Duration::from_nanos(log_time(&rec, RoadInput::TOPIC, first_new).saturating_sub(restarted_at));
    assert!(pickup < PICKUP_LIMIT, "new road's first sample {pickup:?} after its start");
    let held = roads.iter().find(|r| r.seq == last_old).unwrap().u1;
    let states = by_tick::<HalfCarState>(&rec).unwrap();
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    let on_time = kept_time(&last);
    let mut late_outside_gap = 0;
    let mut resumed = false;
    for s in &states {
        let want = if s.seq > last_old && s.seq < first_new { held } else { harmonic_u1(s.seq) };
        if (s.u1 - want).abs() < 1e-12 {
            resumed |= s.seq >= first_new;
            continue;
        }
        // The new road's first samples may come late (a process just started: page faults on
        // its first publishes), even when the sim kept time: the old road's last sample is
        // then held on (counted) until one of them is applied, within its lookahead.
        let held_on =
            !resumed && s.seq >= first_new && s.seq < first_new + LOOKAHEAD && (s.u1 - held).abs() < 1e-12;
        if held_on {
            late_outside_gap += 1;
            continue;
        }
        // A stalled road's sample came late: the newest earlier one was held (counted), never
        // one from the future.
        let earlier = (s.seq.saturating_sub(64)..s.seq).any(|j| (s.u1 - harmonic_u1(j)).abs() < 1e-12);
        assert!(
            !on_time && earlier,
            "tick {}: applied {}, want {want} (gap {last_old}..{first_new})",
            s.seq,
            s.u1
        );
        late_outside_gap += 1;
    }
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (n, STATUS_FLAG_FINISHED), "{last:?}");
    assert_ne!(last.flags & STATUS_FLAG_INPUT_LOST, 0, "{last:?}");
    assert_eq!((last.road_lost, last.road_resumed), (1, 1), "{last:?}");
    assert_eq!(last.road_held, first_new - last_old - 1 + late_outside_gap, "{last:?}");
    assert!(stdout.contains("lost 1, resumed 1") && stdout.contains("INPUT LOST"), "{stdout}");
    eprintln!(
        "road restart: recorded gap {last_old}..{first_new}, picked up {pickup:?} after the restart, held {} ticks",
        last.road_held
    );
}

#[test]
fn a_controller_stopped_and_started_again_zeroes_the_force_then_is_picked_up() {
    const DURATION_S: f64 = 6.0;
    let run = GraphRun::new("rsctl", "msd-state-feedback")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .duration(DURATION_S)
        .external("controller");
    let mut controller = start_node(&run, "controller");
    let graph = run.spawn().unwrap();
    wait_sim_running(&graph, Duration::from_millis(1500));
    send_signal(controller.id(), "TERM").unwrap();
    assert!(controller.wait().unwrap().success(), "a controller stopped by SIGTERM exits 0");
    std::thread::sleep(Duration::from_millis(1500));
    let restarted_at = unix_ns();
    let mut controller = start_node(&run, "controller");
    let out = graph.wait_with_output().unwrap();
    let _ = controller.wait();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "run.sh: {stderr}\n{stdout}");
    assert!(run.processes_left().is_empty(), "{:?}", run.processes_left());

    let rec = Recording::open(&run.recording).unwrap();
    let commands = by_tick::<Command>(&rec).unwrap();
    let seqs: Vec<u64> = commands.iter().map(|c| c.seq).collect();
    let (last_old, first_new) = gap(&seqs);
    assert!(first_new - last_old > 1000, "gap {last_old}..{first_new}");
    let pickup = Duration::from_nanos(log_time(&rec, Command::TOPIC, first_new).saturating_sub(restarted_at));
    assert!(pickup < PICKUP_LIMIT, "new controller's first command {pickup:?} after its start");
    let force = |seq: u64| commands.binary_search_by_key(&seq, |c| c.seq).ok().map(|i| commands[i].u1);
    let states = by_tick::<MsdState>(&rec).unwrap();
    let timeout_ticks = (SimSection::default().command_timeout_ms as f64 * 1e-3 / STEP_S) as u64;
    let (mut exact, mut outside_gap) = (0, 0);
    for s in states.iter().filter(|s| s.seq > 0) {
        let k = s.seq;
        if k > last_old + timeout_ticks + 50 && k <= first_new {
            // Away past the timeout (plus scheduling slack): the safe force.
            assert_eq!(s.u, 0.0, "tick {k}: force {} while the controller was away", s.u);
            continue;
        }
        // Otherwise the force is a command of an earlier tick (its own, or one held): never a
        // later one, never one of another time.
        let applied = (k.saturating_sub(200)..k).rev().find(|&j| force(j) == Some(s.u));
        assert!(applied.is_some() || s.u == 0.0, "tick {k}: force {} is no command of ticks before it", s.u);
        if k <= last_old + 1 || k > first_new {
            outside_gap += 1;
            exact += usize::from(force(k - 1) == Some(s.u));
        }
    }
    // The command of tick k−1 drives step k−1 → k unless it was late (held one tick).
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    if kept_time(&last) {
        assert!(exact * 100 >= outside_gap * 95, "{exact} of {outside_gap} ticks applied their own command");
    }
    // Every tick that did not apply its own command was counted held.
    assert!((outside_gap - exact) as u64 <= last.command_held, "{exact} of {outside_gap} own, {last:?}");
    assert_ne!(last.flags & STATUS_FLAG_INPUT_LOST, 0, "{last:?}");
    assert_eq!((last.command_lost, last.command_resumed), (1, 1), "{last:?}");
    assert_eq!((last.reference_lost, last.reference_resumed), (1, 1), "{last:?}");
    assert!(stdout.contains("input /fracsim/command") && stdout.contains("lost 1, resumed 1"), "{stdout}");
    eprintln!(
        "controller restart: gap {last_old}..{first_new}, picked up {pickup:?} after the restart, {exact}/{outside_gap} \
         ticks with their own command, command age p99 {} max {}",
        last.command_age_p99, last.command_age_max
    );
}
