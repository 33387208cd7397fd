//! The two worked examples of docs/hil.md, controllers written outside fracsim, close the loop
//! on msd-state-feedback in real time as a HIL user would run them: the launcher leaves the
//! controller to them (`--external controller`) and they join from the printed namespace.
//! - `msgs/examples/msd_controller_iox.rs`: Rust on iceoryx2, with only fracsim-msgs;
//! - `tests/python/hil_msd_controller.py`: Python on the ROS 2 topics with Eclipse Cyclone DDS.
//!
//! Each must answer every state, give the step response of the built-in controller (rise and
//! settling within 1 %, the built-in one run in lockstep at the same rate as the reference), and
//! have no command late at p99 (the command applied at each tick is that tick's own).

use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use fracsim_msgs::{Command as Cmd, SimStatus, STATUS_FLAG_FINISHED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_plot::summary::{summarize, ModelMetrics};
use fracsim_tests::graph::{bin_dir, python, repo_root, wait_until, GraphRun, CYCLONE_LOOPBACK_URI};

/// Rise and settling time of the recorded step response (s).
fn step_times(run: &GraphRun) -> (f64, f64) {
    let summary = summarize(&run.recording, None).unwrap();
    let Some(ModelMetrics::Msd(step)) = summary.metrics else { panic!("no step response: {summary}") };
    (step.metrics.rise_time_s.unwrap(), step.metrics.settling_time_s.unwrap())
}

/// The built-in controller's step response at `rate_hz`, in lockstep (deterministic).
fn built_in(tag: &str, rate_hz: u32) -> (f64, f64) {
    let run = GraphRun::new(tag, "msd-state-feedback")
        .unwrap()
        .set(&format!("sim.rate_hz={rate_hz}"))
        .duration(2.0);
    run.run().unwrap();
    step_times(&run)
}

/// Runs msd-state-feedback in real time at `rate_hz` with `sets`, its controller started by
/// `controller(namespace, iceoryx2 prefix, ROS 2 domain)` once the join line is out; checks the
/// run and returns its step times.
fn joined_by(
    tag: &str,
    rate_hz: u32,
    sets: &[&str],
    controller: impl FnOnce(&str, &str, u16) -> Child,
) -> (f64, f64) {
    let domain = fracsim_transport::ros2::claim_domain().expect("a free DDS domain");
    let mut run = GraphRun::new(tag, "msd-state-feedback")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set(&format!("sim.rate_hz={rate_hz}"))
        .duration(2.0)
        .external("controller")
        .env("ROS_DOMAIN_ID", &domain.to_string())
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK_URI);
    for kv in sets {
        run = run.set(kv);
    }
    let graph = run.spawn().unwrap();
    assert!(
        wait_until(Duration::from_secs(30), || graph.output_so_far().1.contains("join this run with:")),
        "{:?}",
        graph.output_so_far()
    );
    let mut child = controller(&run.id, &format!("{}_", run.id), domain);
    let out = graph.wait_with_output().unwrap();
    let ended = child.wait().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}\n{}", String::from_utf8_lossy(&out.stdout));
    assert!(ended.success(), "the controller: {ended}");
    let rec = Recording::open(&run.recording).unwrap();
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    let ticks = u64::from(rate_hz) * 2;
    assert_eq!((last.seq, last.flags & STATUS_FLAG_FINISHED), (ticks, STATUS_FLAG_FINISHED), "{last:?}");
    assert_eq!(by_tick::<Cmd>(&rec).unwrap().len() as u64, ticks + 1, "a command for every state");
    eprintln!(
        "{tag}: command age p50 / p99 / max {} / {} / {} ticks, held {}, lateness p99 {:.0} µs",
        last.command_age_p50,
        last.command_age_p99,
        last.command_age_max,
        last.command_held,
        last.lateness_p99_us
    );
    assert_eq!((last.command_age_p99, last.command_lost), (0, 0), "no command late at p99: {last:?}");
    step_times(&run)
}

fn within_1_percent(what: &str, got: (f64, f64), want: (f64, f64)) {
    eprintln!(
        "{what}: rise {:.4} s, settling {:.4} s; built-in {:.4} s, {:.4} s",
        got.0, got.1, want.0, want.1
    );
    assert!((got.0 / want.0 - 1.0).abs() < 0.01, "rise {} against {}", got.0, want.0);
    assert!((got.1 / want.1 - 1.0).abs() < 0.01, "settling {} against {}", got.1, want.1);
}

#[test]
fn a_rust_controller_on_iceoryx2_with_only_the_msgs_crate_closes_the_loop_like_the_built_in_one() {
    let want = built_in("hilrsref", 1000);
    let got = joined_by("hilrs", 1000, &[], |namespace, prefix, _| {
        Command::new(bin_dir().join("examples/msd_controller_iox"))
            .args(["--namespace", namespace, "--iox-prefix", prefix])
            .stdin(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("msgs/examples/msd_controller_iox built (launch-scripts/test.sh builds the examples)")
    });
    within_1_percent("Rust on iceoryx2", got, want);
}

/// Over ROS 2 a state and its command cross DDS twice and a Python loop once: a round trip
/// takes most of a 1 ms tick here (1.1–1.8 ms at p99 for one Rust→Rust hop, docs/ros2.md), so
/// this rig ticks at 200 Hz, with 5 ms for the answer.
#[test]
fn a_python_controller_on_ros2_with_cyclone_dds_closes_the_loop_like_the_built_in_one() {
    const RATE_HZ: u32 = 200;
    let want = built_in("hilpyref", RATE_HZ);
    let sets = ["transport.transports=[\"ros2\"]", "transport.ros2.stream_delivery=\"reliable\""];
    let got = joined_by("hilpy", RATE_HZ, &sets, |namespace, _, domain| {
        Command::new(python("the Python HIL example"))
            .arg(repo_root().join("tests/python/hil_msd_controller.py"))
            .args(["--domain", &domain.to_string(), "--namespace", namespace, "--msg-dir"])
            .arg(repo_root().join("msgs/msg"))
            .current_dir(repo_root().join("tests/python"))
            .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK_URI)
            .stdin(Stdio::null())
            .process_group(0)
            .spawn()
            .unwrap()
    });
    within_1_percent("Python on ROS 2 (Cyclone DDS)", got, want);
}
