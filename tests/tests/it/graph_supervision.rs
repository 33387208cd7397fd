//! Supervised runs: the launcher stops the whole graph and exits non-zero, naming the node, when
//! any node exits before the sim's final status — even with exit code 0; a sim stopped before its
//! last tick is never "finished" and its summary says "run incomplete" instead of metrics; a
//! closed terminal (SIGHUP) or `kill -9` of the launcher leaves no node running and the
//! recording finalised.

use std::time::Duration;

use fracsim_msgs::{SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_STOPPED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::{send_signal, wait_until, GraphProcess, GraphRun};

/// Real time, long enough that nothing ends by itself during a test.
fn long_run(tag: &str, scenario: &str) -> GraphRun {
    GraphRun::new(tag, scenario).unwrap().set("sim.mode=\"realtime\"").duration(60.0)
}

/// Starts `run` and waits until the sim has run about 1 s.
fn running(run: &GraphRun) -> GraphProcess {
    let graph = run.spawn().unwrap();
    let ready = wait_until(Duration::from_secs(30), || graph.output_so_far().1.contains("fracsim-sim ready"));
    assert!(ready, "the sim never got ready: {:?}", graph.output_so_far());
    std::thread::sleep(Duration::from_millis(1000));
    graph
}

/// The launcher's exit code, stdout and stderr once it has exited (at most 30 s).
fn ended(graph: GraphProcess) -> (Option<i32>, String, String) {
    let out = graph.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// Nothing of the run is left, and its recording is finalised and ends with a final status.
fn assert_clean_end(run: &GraphRun) -> SimStatus {
    let gone = wait_until(Duration::from_secs(10), || run.processes_left().is_empty());
    assert!(gone, "left running: {:?}", run.processes_left());
    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised, "recording not finalised");
    *by_tick::<SimStatus>(&rec).unwrap().last().expect("no status recorded")
}

fn node_exiting_0_mid_run_stops_the_graph(tag: &str, scenario: &str, node: &str) {
    let run = long_run(tag, scenario);
    let graph = running(&run);
    let pid = run.node_pid(node).unwrap_or_else(|| panic!("no {node} running"));
    // SIGTERM: the node stops cleanly and exits 0 — before the sim's final status.
    send_signal(pid, "TERM").unwrap();
    let (code, stdout, stderr) = ended(graph);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("{node} exited (status 0) before the sim's final status")),
        "the launcher must name {node}: {stderr}"
    );
    assert!(stdout.contains("RUN INCOMPLETE"), "{stdout}");
    assert!(!stdout.contains("steady state") && !stdout.contains("rise (10"), "metrics printed: {stdout}");
    let last = assert_clean_end(&run);
    assert_ne!(last.flags & STATUS_FLAG_STOPPED, 0, "{last:?}");
}

#[test]
fn a_controller_exiting_0_mid_run_stops_the_graph_and_is_named() {
    node_exiting_0_mid_run_stops_the_graph("svctl", "msd-state-feedback", "controller");
}

#[test]
fn a_road_exiting_0_mid_run_stops_the_graph_and_is_named() {
    node_exiting_0_mid_run_stops_the_graph("svroad", "half-car", "road");
}

#[test]
fn a_sim_stopped_before_its_last_tick_is_an_incomplete_run() {
    let run = long_run("svsim", "half-car");
    let graph = running(&run);
    send_signal(run.node_pid("sim").expect("no sim running"), "TERM").unwrap();
    let (code, stdout, stderr) = ended(graph);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("sim: stopped by signal 15 at tick"), "{stderr}");
    assert!(stdout.contains("RUN INCOMPLETE: the sim was stopped by a signal at tick"), "{stdout}");
    assert!(!stdout.contains("steady state"), "metrics printed for an incomplete run: {stdout}");
    let last = assert_clean_end(&run);
    assert_eq!(last.flags & STATUS_FLAGS_FINAL, STATUS_FLAG_STOPPED, "{last:?}");
    // About 1 s of the 60 s ran.
    assert!(last.seq > 500 && last.seq < 30_000, "{last:?}");
}

#[test]
fn a_closed_terminal_sighup_stops_every_node_and_finalises_the_recording() {
    let run = long_run("svhup", "half-car");
    let graph = running(&run);
    send_signal(graph.id(), "HUP").unwrap();
    let (code, stdout, stderr) = ended(graph);
    assert_eq!(code, Some(129), "{stderr}");
    assert!(stdout.contains("RUN INCOMPLETE"), "{stdout}");
    let last = assert_clean_end(&run);
    assert_ne!(last.flags & STATUS_FLAG_STOPPED, 0, "{last:?}");
}

#[test]
fn kill_9_of_the_launcher_leaves_no_node_running() {
    let run = long_run("svkill", "half-car");
    let graph = running(&run);
    let nodes: Vec<u32> =
        ["recorder", "road", "sim"].iter().map(|n| run.node_pid(n).expect("node running")).collect();
    // SIGKILL to the launcher alone (not its group): it cannot stop anything itself.
    send_signal(graph.id(), "KILL").unwrap();
    let gone = wait_until(Duration::from_secs(10), || {
        nodes.iter().all(|p| !std::path::Path::new(&format!("/proc/{p}")).exists())
    });
    assert!(gone, "nodes outlived the launcher: {:?}", run.processes_left());
    drop(graph);
    // Each node got SIGTERM from the kernel when the launcher died: the sim sent its final
    // status and the recorder finalised the file.
    let last = assert_clean_end(&run);
    assert_ne!(last.flags & STATUS_FLAG_STOPPED, 0, "{last:?}");
}

/// The launcher's timeouts come from the environment; anything but whole seconds is refused
/// before it is used (once, the value went into bash arithmetic and a `$(...)` in it ran), exit
/// 2 naming the variable, with nothing started and no recording made.
#[test]
fn environment_timeouts_that_are_not_whole_seconds_are_refused_before_anything_runs() {
    let run = GraphRun::new("env-timeouts", "half-car").unwrap();
    let witness = std::env::temp_dir().join(format!("fracsim-env-injection-{}", std::process::id()));
    let _ = std::fs::remove_file(&witness);
    let injected = format!("waited[$(touch {})]", witness.display());
    for (name, value) in [
        ("FRACSIM_STOP_TIMEOUT_S", injected.as_str()),
        ("FRACSIM_READY_TIMEOUT_S", injected.as_str()),
        ("FRACSIM_STOP_TIMEOUT_S", "1.5"),
        ("FRACSIM_STOP_TIMEOUT_S", "-3"),
        ("FRACSIM_READY_TIMEOUT_S", "1e3"),
    ] {
        let out = run.command().env(name, value).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}={value}: {stderr}");
        assert!(
            stderr.contains(name) && stderr.contains("whole number of seconds"),
            "{name}={value}: {stderr}"
        );
        assert!(!stderr.contains("fracsim-sim ready"), "nothing may start: {stderr}");
        assert!(!witness.exists(), "{name}={value}: the command in the value ran");
        assert!(!run.recording.exists(), "{name}={value}: a recording was made");
    }
}

/// A sim killed with SIGKILL sends no final status: the launcher stops the whole graph at once
/// (every other node gone within 1 s of the kill), calls the run incomplete and exits 1.
#[test]
fn a_sim_killed_with_sigkill_stops_the_graph_within_a_second() {
    let run = long_run("svsimkill", "half-car");
    let graph = running(&run);
    let others: Vec<u32> =
        ["recorder", "road"].iter().map(|n| run.node_pid(n).expect("node running")).collect();
    let sim = run.node_pid("sim").expect("no sim running");
    let killed = std::time::Instant::now();
    send_signal(sim, "KILL").unwrap();
    let gone = wait_until(Duration::from_secs(5), || {
        others.iter().all(|p| !std::path::Path::new(&format!("/proc/{p}")).exists())
    });
    let took = killed.elapsed();
    eprintln!("the other nodes were gone {took:?} after the sim's SIGKILL");
    assert!(gone && took < Duration::from_secs(1), "{took:?}: {:?}", run.processes_left());
    let (code, stdout, stderr) = ended(graph);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("sim exited (status 137, killed by signal 9 (SIGKILL)) without a final status"),
        "{stderr}"
    );
    assert!(stdout.contains("RUN INCOMPLETE"), "{stdout}");
}

/// The summary is made with the scenario exactly as the nodes ran it: `--duration` wins over a
/// `--set scenario.duration_s` for the nodes, and so for the summary too.
#[test]
fn the_summary_checks_the_scenario_the_nodes_ran() {
    let run = GraphRun::new("svdur", "half-car").unwrap().set("scenario.duration_s=-1").duration(2.0);
    let out = run.run().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let states = stdout.lines().find(|l| l.trim_start().starts_with("/fracsim/half_car/state"));
    assert!(states.is_some_and(|l| l.contains(" 2001 msgs")), "{stdout}");
    assert!(stdout.contains("steady state over"), "the metrics of the 2 s run: {stdout}");
}
