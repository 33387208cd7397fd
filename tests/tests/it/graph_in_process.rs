//! The in-process graph (`run.sh --in-process`, `fracsim-run`): the same nodes as threads of
//! one process over crossbeam give the recording of the multi-process lockstep run over
//! iceoryx2 — the same topics, and on each the same payload at every tick, byte for byte (the
//! status but for its two wall-clock fields). A run it cannot do is refused, exit 2; Ctrl-C
//! stops it with the recording finalised.

use std::collections::BTreeMap;
use std::time::Duration;

use fracsim_msgs::{Command, Message, SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_STOPPED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::{send_signal, wait_until, GraphRun};

use crate::graph_ros2_only::payloads;

/// Runs `scenario` for `duration_s` in lockstep both ways; returns (multi-process, in-process).
fn both_ways(tag: &str, scenario: &str, duration_s: f64, sets: &[&str]) -> (Recording, Recording) {
    let run = |tag: String, in_process: bool| {
        let mut run = GraphRun::new(&tag, scenario).unwrap().duration(duration_s);
        for kv in sets {
            run = run.set(kv);
        }
        if in_process {
            run = run.in_process();
        }
        let out = run.run().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.contains("in-process (fracsim-run"), in_process, "{stderr}");
        Recording::open(&run.recording).unwrap()
    };
    (run(format!("{tag}mp"), false), run(format!("{tag}ip"), true))
}

/// The status of each tick with its wall-clock fields (step cost, real-time factor) cleared.
fn statuses(rec: &Recording) -> BTreeMap<u64, SimStatus> {
    by_tick::<SimStatus>(rec)
        .unwrap()
        .into_iter()
        .map(|s| (s.seq, SimStatus { step_cost_us: 0.0, rtf: 0.0, ..s }))
        .collect()
}

fn same_recording(multi: &Recording, single: &Recording, ticks: u32) {
    let topics: Vec<&String> = multi.topics.keys().collect();
    assert_eq!(single.topics.keys().collect::<Vec<_>>(), topics, "the same topics");
    for topic in topics.iter().filter(|t| t.as_str() != SimStatus::TOPIC) {
        let (want, got) = (payloads(multi, topic), payloads(single, topic));
        assert_eq!(want.len(), ticks as usize + 1, "{topic}: every tick of the multi-process run");
        assert_eq!(got.keys().collect::<Vec<_>>(), want.keys().collect::<Vec<_>>(), "{topic}: ticks");
        let diff = want.iter().find(|(k, v)| got.get(k) != Some(v)).map(|(k, _)| *k);
        assert_eq!(diff, None, "{topic}: in-process payload differs at tick {diff:?}");
    }
    let (want, got) = (statuses(multi), statuses(single));
    assert!(want.len() >= 10, "{} statuses", want.len());
    assert_eq!(got, want, "the statuses but for their wall-clock fields");
}

#[test]
fn half_car_in_process_records_the_payloads_of_the_multi_process_run() {
    let (multi, single) = both_ways("ipc_hc", "half-car", 2.0, &[]);
    same_recording(&multi, &single, 2000);
}

#[test]
fn closed_loop_in_process_records_the_payloads_of_the_multi_process_run() {
    // Sim, road, controller (LQR) and recorder: every tick the sim waits for the command of
    // its own state.
    let (multi, single) = both_ways("ipc_qc", "quarter-car-active", 2.0, &[]);
    same_recording(&multi, &single, 2000);
}

#[test]
fn a_fractional_msd_under_state_feedback_in_process_matches_too() {
    let (multi, single) = both_ways("ipc_msd", "msd-state-feedback", 2.0, &[]);
    same_recording(&multi, &single, 2000);
}

/// Runs `command` to its end; it must exit 2. Returns its stderr.
fn refused(mut command: std::process::Command) -> String {
    let out = command.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    stderr
}

#[test]
fn what_cannot_run_in_process_is_refused_with_exit_2() {
    // The live view of a real-time run serves clients outside the process.
    let run =
        GraphRun::new("ipc_fox", "half-car").unwrap().duration(0.5).set("sim.mode=\"realtime\"").in_process();
    let stderr = refused(run.command());
    assert!(stderr.contains("foxglove.enabled=false"), "{stderr}");
    assert!(!run.recording.exists(), "nothing recorded");
    // An external node could not join a graph of threads.
    let run = GraphRun::new("ipc_ext", "half-car").unwrap().duration(0.5).external("road").in_process();
    let stderr = refused(run.command());
    assert!(stderr.contains("--external road cannot join"), "{stderr}");
    // fracsim-run itself, given the live view: file, section, field and value named.
    let stderr = refused(half_car_run(&[
        "--set",
        "sim.mode=\"realtime\"",
        "--set",
        "foxglove.enabled=true",
        "--check",
    ]));
    assert!(
        stderr.contains("half-car.toml") && stderr.contains("foxglove") && stderr.contains("enabled"),
        "{stderr}"
    );
}

#[test]
fn ctrl_c_stops_the_in_process_graph_with_its_recording_finalised() {
    // Wall pace: 60 s of simulated time cannot finish before the signal.
    let run = GraphRun::new("ipc_int", "quarter-car-active")
        .unwrap()
        .set("sim.pace=\"wall\"")
        .duration(60.0)
        .in_process();
    let child = run.spawn().unwrap();
    let started = wait_until(Duration::from_secs(30), || {
        std::fs::metadata(&run.recording).map(|m| m.len() > 0).unwrap_or(false)
    });
    assert!(started, "recording never appeared");
    std::thread::sleep(Duration::from_millis(1500));
    send_signal(child.id(), "INT").unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "run.sh --in-process after SIGINT: {stderr}");
    assert!(run.processes_left().is_empty(), "left running: {:?}", run.processes_left());
    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised, "no footer/summary");
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!(last.flags & STATUS_FLAGS_FINAL, STATUS_FLAG_STOPPED, "{last:?}");
    // ≥ 1 s of wall-paced ticks, every one answered by the controller before the stop.
    let states = payloads(&rec, "/fracsim/quarter_car/state");
    assert!(states.len() > 1000, "{} states", states.len());
    assert!(payloads(&rec, Command::TOPIC).len() + 1 >= states.len(), "a command for every state");
}

#[test]
fn an_output_it_cannot_write_is_refused_naming_it_with_nothing_started() {
    let stderr = refused(half_car_run(&["--out", "/proc/fracsim-cannot-write/x.mcap", "--duration", "0.5"]));
    assert!(stderr.contains("/proc/fracsim-cannot-write"), "{stderr}");
    assert!(!stderr.contains("fracsim-sim final"), "nothing ran: {stderr}");
}

/// `fracsim-run --in-process --scenario half-car.toml ARGS`.
fn half_car_run(args: &[&str]) -> std::process::Command {
    let scenario = fracsim_tests::graph::repo_root().join("launch-scripts/scenarios/half-car.toml");
    let mut command = std::process::Command::new(fracsim_tests::graph::node_binary("run").unwrap());
    command.arg("--in-process").arg("--scenario").arg(&scenario).args(args);
    command
}
