//! Stopping a graph: SIGTERM or SIGINT (Ctrl-C) to the launcher mid-run stops every node, finalises the recording
//! (readable, with footer and summary) and leaves no process behind; a bad scenario is refused
//! with exit code 2, naming node, section and field, before anything starts.

use std::time::Duration;

use fracsim_plot::recording::Recording;
use fracsim_tests::graph::{send_signal, wait_until, GraphRun};

/// Stops a wall-paced run with `signal` after ~1.5 s; the launcher must exit with `code`.
fn stop_mid_run(tag: &str, signal: &str, code: i32) {
    // Wall pace: 60 s of simulated time cannot finish before the signal.
    let run = GraphRun::new(tag, "half-car").unwrap().set("sim.pace=\"wall\"").duration(60.0);
    let child = run.spawn().unwrap();
    // Wait until the recorder has written something, i.e. the graph is running.
    let started = wait_until(Duration::from_secs(30), || {
        std::fs::metadata(&run.recording).map(|m| m.len() > 0).unwrap_or(false)
    });
    assert!(started, "recording never appeared");
    std::thread::sleep(Duration::from_millis(1500));
    send_signal(child.id(), signal).unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // 128 + the signal: every node stopped cleanly after it.
    assert_eq!(out.status.code(), Some(code), "run.sh after SIG{signal}: {stderr}");
    assert!(run.processes_left().is_empty(), "left running: {:?}", run.processes_left());
    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised, "no footer/summary");
    assert_eq!(rec.truncated, None);
    let states = &rec.topics["/fracsim/half_car/state"].messages;
    // ≥ 1 s of wall-paced ticks at 1 kHz were recorded before the signal (minus start-up).
    assert!(states.len() > 500, "{} states", states.len());
}

#[test]
fn sigterm_mid_run_finalises_the_recording_and_leaves_nothing_running() {
    stop_mid_run("term", "TERM", 143);
}

#[test]
fn ctrl_c_mid_run_finalises_the_recording_and_leaves_nothing_running() {
    // What Ctrl-C in a terminal sends (to the launcher; run.sh forwards the stop in order).
    stop_mid_run("int", "INT", 130);
}

#[test]
fn bad_scenario_is_refused_before_anything_starts() {
    let run = GraphRun::new("bad", "half-car").unwrap().set("sim.half_car.m1=-80");
    let out = run.command().output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("node: sim") && stderr.contains("sim.half_car") && stderr.contains("m1"),
        "{stderr}"
    );
    assert!(run.processes_left().is_empty());
    assert!(!run.recording.exists());
    let run = GraphRun::new("unk", "no-such-scenario").unwrap();
    let out = run.command().output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}
