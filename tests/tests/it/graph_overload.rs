//! A real-time run that misses its deadlines, or runs without its inputs, did not do what was
//! asked: under `sim.overload = "fail"` (the default) it stops at the tick that broke its budget
//! with a final status FAILED and OVERLOADED (or INPUT_STARVED), the launcher exits 1 naming the
//! budget, and the summary prints no metrics; under `"count"` it runs on, flagged, and the
//! summary says so. The overload is made certain, not left to the VM: the half-car on its
//! full-memory L1 operator at 50 kHz costs O(n) per step, and after 0.2 s every step takes
//! longer than the 20 µs tick (the step alone reached 26 µs at tick 10 000 here).

use std::time::Duration;

use fracsim_msgs::{
    SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED, STATUS_FLAG_INPUT_STARVED,
    STATUS_FLAG_OVERLOADED,
};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::{wait_until, GraphRun};

/// The half-car on full memory at 50 kHz: an overload no machine of ours can hold.
fn overloading(tag: &str, policy: &str, duration_s: f64) -> GraphRun {
    GraphRun::new(tag, "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set("sim.rate_hz=50000")
        .set("sim.status_rate_hz=100")
        .set("sim.operator=\"l1\"")
        .set(&format!("sim.overload=\"{policy}\""))
        .duration(duration_s)
}

fn last_status(run: &GraphRun) -> SimStatus {
    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised, "recording not finalised");
    *by_tick::<SimStatus>(&rec).unwrap().last().expect("no status recorded")
}

/// Runs `run` to its end: (exit code, stdout, stderr), nothing left running.
fn ended(run: &GraphRun) -> (Option<i32>, String, String) {
    let out = run.spawn().unwrap().wait_with_output().unwrap();
    let gone = wait_until(Duration::from_secs(10), || run.processes_left().is_empty());
    assert!(gone, "left running: {:?}", run.processes_left());
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn an_overloaded_run_fails_at_the_tick_that_broke_its_budget_and_prints_no_metrics() {
    let run = overloading("ovfail", "fail", 2.0);
    let (code, stdout, stderr) = ended(&run);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("overloaded at tick") && stderr.contains("sim.max_overrun_fraction = 0.01"),
        "the launcher must name the budget: {stderr}"
    );
    assert!(stdout.contains("RUN INCOMPLETE: the run was overloaded at tick"), "{stdout}");
    assert!(!stdout.contains("steady state"), "metrics printed for an overloaded run: {stdout}");
    let last = last_status(&run);
    assert_eq!(
        last.flags & (STATUS_FLAGS_FINAL | STATUS_FLAG_OVERLOADED),
        STATUS_FLAG_FAILED | STATUS_FLAG_OVERLOADED
    );
    // It stopped there: 1 % of 100 000 ticks overran, and one more.
    assert_eq!(last.overruns, 1001, "{last:?}");
    assert!(last.seq < 100_000, "{last:?}");
}

#[test]
fn under_count_an_overloaded_run_goes_to_its_end_flagged_and_says_so() {
    let run = overloading("ovcount", "count", 0.5);
    let (code, stdout, stderr) = ended(&run);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("WARNING: OVERLOADED (sim.overload = \"count\")"), "{stdout}");
    assert!(stdout.contains("flags: finished") && stdout.contains("OVERLOADED"), "{stdout}");
    let last = last_status(&run);
    assert_eq!(
        last.flags & (STATUS_FLAGS_FINAL | STATUS_FLAG_OVERLOADED),
        STATUS_FLAG_FINISHED | STATUS_FLAG_OVERLOADED
    );
    assert_eq!(last.seq, 25_000);
    assert!(last.overruns > 250, "{last:?}");
}

#[test]
fn a_real_time_run_whose_road_never_comes_fails_at_the_start_naming_it() {
    let run = GraphRun::new("ovnoroad", "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set("sim.overload=\"fail\"")
        .set("sim.start_timeout_ms=1000")
        .duration(3.0)
        .external("road");
    let (code, stdout, stderr) = ended(&run);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("no /fracsim/road sample for tick 0 within sim.start_timeout_ms = 1000"),
        "{stderr}"
    );
    assert!(stdout.contains("RUN INCOMPLETE: the sim failed at tick 0"), "{stdout}");
    assert!(!stdout.contains("steady state"), "{stdout}");
    let last = last_status(&run);
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (0, STATUS_FLAG_FAILED), "{last:?}");
}

#[test]
fn a_road_gone_for_most_of_the_run_starves_it() {
    use std::os::unix::process::CommandExt;
    // The held budget alone: missed deadlines (the tests share two CPUs) do not end this run.
    let run = GraphRun::new("ovstarve", "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set("sim.overload=\"fail\"")
        .set("sim.max_overrun_fraction=1.0")
        .set("sim.max_lateness_ms=3600000")
        .duration(2.0)
        .external("road");
    let graph = run.spawn().unwrap();
    assert!(wait_until(Duration::from_secs(30), || graph.output_so_far().1.contains("join this run with:")));
    let mut road = run.node_command("road").unwrap().process_group(0).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    road.kill().unwrap();
    road.wait().unwrap();
    let out = graph.wait_with_output().unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("input starved at tick") && stderr.contains("sim.max_held_fraction = 0.5"),
        "{stderr}"
    );
    assert!(stdout.contains("RUN INCOMPLETE: an input was missing"), "{stdout}");
    let last = last_status(&run);
    assert_eq!(
        last.flags & (STATUS_FLAGS_FINAL | STATUS_FLAG_INPUT_STARVED),
        STATUS_FLAG_FAILED | STATUS_FLAG_INPUT_STARVED
    );
    // The budget is half the run's 2 000 ticks: it broke one tick past it.
    assert_eq!(last.road_held, 1001, "{last:?}");
}
