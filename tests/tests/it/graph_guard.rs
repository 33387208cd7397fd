//! A graph started by a test dies with it: dropping the [`GraphProcess`] of a long real-time run
//! (here inside a panicking closure, as a failing test would) leaves no process of the run, and
//! `GraphRun::run` past its timeout kills the graph and fails with the output so far.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use fracsim_tests::graph::{wait_until, GraphRun, STOP_GRACE_MS};

/// Real time at 1 kHz: 60 s cannot finish during the test.
fn long_realtime_run(tag: &str) -> GraphRun {
    GraphRun::new(tag, "half-car").unwrap().set("sim.mode=\"realtime\"").duration(60.0)
}

/// Waits until every node of `run` is up (the sim starts last, after the recorder and road;
/// the `--check` run of each node before the start does not count).
fn wait_for_sim(run: &GraphRun) {
    let up = wait_until(Duration::from_secs(30), || run.node_pid("sim").is_some());
    assert!(up, "the sim never started: {:?}", run.processes_left());
}

#[test]
fn a_panicking_test_leaves_no_process_of_its_graph() {
    let run = long_realtime_run("gpanic");
    let graph = run.spawn().unwrap();
    wait_for_sim(&run);
    let nodes = run.processes_left();
    assert!(nodes.len() >= 3, "recorder, road and sim (and the launcher): {nodes:?}");
    let dropped_at = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(move || {
        let _graph = graph;
        panic!("a test failing while its graph runs");
    }));
    assert!(result.is_err());
    // The guard waits up to STOP_GRACE_MS (3 s) after SIGTERM, then SIGKILLs: everything is gone
    // well within 5 s of the drop.
    assert!(
        wait_until(Duration::from_secs(5).saturating_sub(dropped_at.elapsed()), || run
            .processes_left()
            .is_empty()),
        "left running: {:?}",
        run.processes_left()
    );
    let took = dropped_at.elapsed();
    eprintln!("graph gone {took:?} after the drop");
    assert!(took < Duration::from_millis(STOP_GRACE_MS + 2000), "{took:?}");
}

#[test]
fn run_past_its_timeout_kills_the_graph_and_shows_the_output_so_far() {
    let run = long_realtime_run("gtime").timeout(Duration::from_secs(8));
    let start = Instant::now();
    let err = run.run().unwrap_err().to_string();
    let took = start.elapsed();
    assert!(err.contains("still running after 8s"), "{err}");
    // The launcher's own lines up to the kill: each node it started said ready.
    assert!(err.contains("fracsim-recorder ready"), "{err}");
    // 8 s timeout + at most the 3 s stop grace (+ scheduling slack).
    assert!(took < Duration::from_secs(8) + Duration::from_millis(STOP_GRACE_MS + 2000), "{took:?}");
    assert!(
        wait_until(Duration::from_secs(2), || run.processes_left().is_empty()),
        "left running: {:?}",
        run.processes_left()
    );
}
