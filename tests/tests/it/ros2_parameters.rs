//! ROS 2 parameters changed while a real-time graph runs, from an independent client: Eclipse
//! Cyclone DDS with the rcl_interfaces types (tests/python/ros2_parameters.py), speaking to the
//! nodes' `rcl_interfaces` services as `ros2 param` does. Each change must take effect at one
//! tick boundary, be recorded with that tick, and give exactly what the maths says from there on;
//! a refused value must change nothing and say why.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::{Command as Process, Stdio};
use std::time::Duration;

use fracsim_msgs::{
    Command, Message, MsdState, ParameterChange, RoadInput, PARAMETER_NODE_CONTROLLER, PARAMETER_NODE_ROAD,
};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_recording::decode_cdr;
use fracsim_tests::graph::{python, repo_root, wait_until, GraphRun, CYCLONE_LOOPBACK_URI};
use serde_json::Value;

/// A real-time run of `scenario` over iceoryx2 (the graph) and ROS 2 (the parameter services),
/// in a DDS domain of its own.
fn realtime_with_ros2(tag: &str, scenario: &str, duration_s: f64) -> (GraphRun, u16) {
    let domain = fracsim_transport::ros2::claim_domain().expect("a free DDS domain");
    let run = GraphRun::new(tag, scenario)
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set("transport.transports=[\"iceoryx2\", \"ros2\"]")
        .duration(duration_s)
        .env("ROS_DOMAIN_ID", &domain.to_string());
    (run, domain)
}

/// Runs the Cyclone DDS parameter client on `node` (fully qualified) with `steps`; its results.
fn param_client(domain: u16, node: &str, steps: &[&str]) -> Vec<Value> {
    let dir: PathBuf = repo_root().join("tests/python");
    let out = Process::new(python("the ROS 2 parameter test (Cyclone DDS)"))
        .arg(dir.join("ros2_parameters.py"))
        .args(["--domain", &domain.to_string(), "--node", node])
        .args(steps)
        .current_dir(&dir)
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK_URI)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "the parameter client failed: {text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text.lines().map(|l| serde_json::from_str::<Value>(l).unwrap()["result"].clone()).collect()
}

/// The changes a node applied, by name: (tick, values) in order.
fn changes_of(rec: &Recording, node: u8) -> BTreeMap<String, Vec<(u64, Vec<f64>)>> {
    let mut by_name: BTreeMap<String, Vec<(u64, Vec<f64>)>> = BTreeMap::new();
    // Every message, in order (several take effect at one tick).
    let all = rec.topics[ParameterChange::TOPIC]
        .messages
        .iter()
        .map(|m| decode_cdr::<ParameterChange>(&m.data).unwrap());
    for c in all.filter(|c| c.node == node) {
        by_name.entry(c.name()).or_default().push((c.seq, c.values().to_vec()));
    }
    by_name
}

/// (seq, name, values) of every `/fracsim/parameters` message, decoded by mcap_ros2, sorted.
fn python_decoded_changes(recording: &std::path::Path) -> Vec<(u64, String, Vec<f64>)> {
    let script = r#"
import json, sys
from mcap_ros2.reader import read_ros2_messages
out = []
for m in read_ros2_messages(sys.argv[1], topics=["/fracsim/parameters"]):
    r = m.ros_msg
    out.append([r.seq, bytes(r.name).rstrip(b"\0").decode(), list(r.value)[: r.count]])
print(json.dumps(sorted(out)))
"#;
    let out = Process::new(python("the ROS 2 parameter test (mcap_ros2)"))
        .args(["-c", script])
        .arg(recording)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn started(graph: &fracsim_tests::graph::GraphProcess) {
    let up = wait_until(Duration::from_secs(60), || graph.output_so_far().1.contains("fracsim-sim ready"));
    assert!(up, "{:?}", graph.output_so_far());
}

#[test]
fn a_road_speed_set_over_ros2_takes_effect_at_one_tick_where_the_car_is_on_the_road() {
    let (run, domain) = realtime_with_ros2("parroad", "half-car", 6.0);
    let graph = run.spawn().unwrap();
    started(&graph);
    let node = format!("/{}/fracsim_road", run.id);
    let results = param_client(
        domain,
        &node,
        &["list", "get:speed_kmh", "set:speed_kmh=30.0", "set:speed_kmh=-5.0", "get:speed_kmh", "nodes"],
    );
    let output = graph.wait_with_output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    // The summary does not hold the run against the configured 60 km/h.
    let summary = String::from_utf8_lossy(&output.stdout);
    assert!(
        summary.contains("parameters changed while running (ROS 2): road speed_kmh = [30.0]"),
        "{summary}"
    );
    assert!(!summary.contains("steady state over"), "no metrics at the configured values: {summary}");

    // What `ros2 param list/get/set` would show.
    let names: Vec<&str> = results[0].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(names, ["harmonic.amplitude_m", "speed_kmh", "use_sim_time"]);
    assert_eq!(results[1][0]["value"].as_f64(), Some(60.0));
    assert_eq!(results[2][0]["successful"].as_bool(), Some(true), "{}", results[2]);
    let refused = &results[3][0];
    assert_eq!(refused["successful"].as_bool(), Some(false));
    let reason = refused["reason"].as_str().unwrap();
    assert!(reason.contains("speed_kmh") && reason.contains("-5"), "{reason}");
    assert_eq!(results[4][0]["value"].as_f64(), Some(30.0), "the refused value changed nothing");
    // `ros2 node list`: each node of the graph once, named fracsim_<node> in the run's namespace.
    let nodes: Vec<&str> = results[5].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let ns = &run.id;
    let want = ["foxglove", "recorder", "road", "sim"].map(|n| format!("/{ns}/fracsim_{n}"));
    assert_eq!(nodes, want, "the domain's nodes");

    // Recorded: the start-up values at the first sample, then the one change, at tick j1.
    let rec = Recording::open(&run.recording).unwrap();
    let changes = changes_of(&rec, PARAMETER_NODE_ROAD);
    let speed = &changes["speed_kmh"];
    assert_eq!(speed.len(), 2, "{changes:?}");
    assert_eq!((speed[0].0, speed[0].1.as_slice()), (0, [60.0].as_slice()));
    assert_eq!(changes["harmonic.amplitude_m"], [(0, vec![0.05])]);
    let (j1, ref v) = speed[1];
    assert_eq!(v.as_slice(), [30.0]);
    assert!(j1 > 0 && j1 < 6000, "{j1}");
    // The same records through the reference Python reader and ROS 2 decoder (mcap_ros2), from
    // the schema in the file: the uint8[32] name and float64[16] value decode as ROS 2 does.
    assert_eq!(
        python_decoded_changes(&run.recording),
        [
            (0, "harmonic.amplitude_m".to_string(), vec![0.05]),
            (0, "speed_kmh".to_string(), vec![60.0]),
            (j1, "speed_kmh".to_string(), vec![30.0]),
        ]
    );

    // The road from the recording against seed 000's road in distance, x(t): 60 km/h up to
    // tick j1, 30 km/h after, the car where it was. u1 = A sin(2π x / L), u2 the same a
    // wheelbase behind. A change that restarted the profile's time or jumped the phase breaks
    // this by up to A.
    let sc =
        fracsim_scenario::Scenario::load(&repo_root().join("launch-scripts/scenarios/half-car.toml"), &[])
            .unwrap();
    let (a, l, wb, h) = (
        sc.road.harmonic.amplitude_m,
        sc.road.harmonic.wavelength_m,
        sc.sim.half_car.wheelbase_m(),
        sc.step_s(),
    );
    let (v1, v2) = (60.0 / 3.6, 30.0 / 3.6);
    let t1 = j1 as f64 * h;
    let roads = by_tick::<RoadInput>(&rec).unwrap();
    assert_eq!(roads.len(), 6001);
    let mut worst: f64 = 0.0;
    for r in &roads {
        let t = r.seq as f64 * h;
        let x = if r.seq < j1 { v1 * t } else { v1 * t1 + v2 * (t - t1) };
        let u = |x: f64| if x < 0.0 { 0.0 } else { a * (2.0 * std::f64::consts::PI * x / l).sin() };
        worst = worst.max((r.u1 - u(x)).abs()).max((r.u2 - u(x - wb)).abs());
    }
    assert!(worst < 1e-9 * a, "road off the distance-continuous profile by {worst:e} m");
    eprintln!(
        "road speed 60 → 30 km/h over ROS 2 at tick {j1}: u1, u2 within {worst:.1e} m of A sin(2π x/L)"
    );
}

#[test]
fn controller_poles_set_over_ros2_give_the_ackermann_gains_from_the_tick_they_are_recorded_at() {
    let (run, domain) = realtime_with_ros2("parctl", "msd-state-feedback", 5.0);
    let graph = run.spawn().unwrap();
    started(&graph);
    let node = format!("/{}/fracsim_controller", run.id);
    let results = param_client(
        domain,
        &node,
        &["list", "get:poles", "set:poles=[-4.0,-6.0]", "set:poles=[-4.0]", "get:poles"],
    );
    let output = graph.wait_with_output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let names: Vec<&str> = results[0].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(names, ["poles", "poles_im", "use_sim_time"]);
    assert_eq!(results[1][0]["value"], serde_json::json!([-10.0, -10.0]));
    assert_eq!(results[2][0]["successful"].as_bool(), Some(true), "{}", results[2]);
    assert_eq!(results[3][0]["successful"].as_bool(), Some(false), "one pole for two states: {}", results[3]);
    assert!(results[3][0]["reason"].as_str().unwrap().contains("poles"), "{}", results[3]);
    assert_eq!(results[4][0]["value"], serde_json::json!([-4.0, -6.0]));

    // Ackermann for m ÿ + d ẏ + k y = u by hand: (s − p1)(s − p2) = s² + (d + K2)/m s + (k + K1)/m,
    // so K1 = m p1 p2 − k, K2 = −m (p1 + p2) − d, and N̄ = k + K1 (unit DC gain).
    let sc = fracsim_scenario::Scenario::load(
        &repo_root().join("launch-scripts/scenarios/msd-state-feedback.toml"),
        &[],
    )
    .unwrap();
    let (m, d, k) = (sc.sim.msd.m, sc.sim.msd.d, sc.sim.msd.k);
    let gains = |p1: f64, p2: f64| (m * p1 * p2 - k, -m * (p1 + p2) - d);
    let (k_old, k_new) = (gains(-10.0, -10.0), gains(-4.0, -6.0));
    assert_eq!(k_old, (99.0, 18.0), "seed 001's K");

    let rec = Recording::open(&run.recording).unwrap();
    let changes = changes_of(&rec, PARAMETER_NODE_CONTROLLER);
    let poles = &changes["poles"];
    assert_eq!(poles.len(), 2, "{changes:?}");
    let (j1, ref p) = poles[1];
    assert_eq!(p.as_slice(), [-4.0, -6.0]);
    // One `gains` record per tick that took changes: start-up (poles and poles_im) and j1.
    let ticks: Vec<u64> = changes["gains"].iter().map(|(j, _)| *j).collect();
    assert_eq!(ticks, [0, j1], "{changes:?}");
    let recorded_k = changes["gains"].iter().find(|(j, _)| *j == j1).map(|(_, k)| k.clone()).unwrap();
    assert!(
        (recorded_k[0] - k_new.0).abs() < 1e-9 && (recorded_k[1] - k_new.1).abs() < 1e-9,
        "{recorded_k:?}"
    );

    // Every command: u = −K x + N̄ r with the old K before tick j1 and the new one from j1 on.
    let states: BTreeMap<u64, MsdState> =
        by_tick::<MsdState>(&rec).unwrap().into_iter().map(|s| (s.seq, s)).collect();
    let refs: BTreeMap<u64, f64> =
        by_tick::<fracsim_msgs::Reference>(&rec).unwrap().into_iter().map(|r| (r.seq, r.r)).collect();
    let mut checked = 0;
    for c in by_tick::<Command>(&rec).unwrap() {
        let (Some(s), Some(&r)) = (states.get(&c.seq), refs.get(&c.seq)) else { continue };
        let (k1, k2) = if c.seq < j1 { k_old } else { k_new };
        let want = -(k1 * s.y + k2 * s.dy) + (k + k1) * r;
        assert!((c.u1 - want).abs() <= 1e-9 * want.abs().max(1.0), "tick {}: u {} want {want}", c.seq, c.u1);
        checked += 1;
    }
    assert!(checked > 4500, "{checked} commands checked");
    eprintln!("poles −10,−10 → −4,−6 over ROS 2 at tick {j1}: K {k_old:?} → {k_new:?}, {checked} commands as designed");
}
