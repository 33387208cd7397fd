//! Bad input is refused before anything starts: the launcher runs every node's `--check`
//! (the scenario as that node would run it: controller design, road synthesis limits, transport
//! settings and `ROS_DOMAIN_ID`, the output path) and exits 2 naming the node and the field,
//! with no node started and no file made.

use fracsim_tests::graph::GraphRun;
use fracsim_tests::tmpfs::Tmpfs;

/// Runs `run` to its end and checks that it was refused by `node`'s check (by the first node
/// checked for `None`: a setting every node shares) with a message holding every one of
/// `words`, and that nothing ran and nothing was written.
fn refused_before_start(run: &GraphRun, env: &[(&str, &str)], node: Option<&str>, words: &[&str]) {
    let mut command = run.command();
    command.envs(env.iter().copied());
    let out = command.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let named = node.map_or("rejected the scenario".into(), |n| format!("node {n} rejected the scenario"));
    assert!(stderr.contains(&named), "{named:?} missing: {stderr}");
    for word in words {
        assert!(stderr.contains(word), "{word:?} missing: {stderr}");
    }
    assert!(stderr.contains("nothing started"), "{stderr}");
    assert!(!stderr.contains(" ready"), "a node was started: {stderr}");
    assert!(run.processes_left().is_empty(), "left running: {:?}", run.processes_left());
    assert!(!run.recording.exists(), "a recording was made: {}", run.recording.display());
    if let Some(dir) = run.recording.parent().filter(|d| d.exists()) {
        let left: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert!(left.is_empty(), "files left in {}: {left:?}", dir.display());
    }
}

#[test]
fn an_unstable_pole_is_refused_by_the_controller_before_any_node_starts() {
    let run = GraphRun::new("pf-poles", "msd-state-feedback").unwrap().set("controller.poles=[1.0, -2.0]");
    refused_before_start(&run, &[], Some("controller"), &["[controller] poles", "negative real part"]);
}

#[test]
fn too_many_road_harmonics_are_refused_by_the_road_before_any_node_starts() {
    let run = GraphRun::new("pf-harm", "half-car")
        .unwrap()
        .set("road.profile=\"iso8608\"")
        .set("road.iso8608.harmonics=200000");
    refused_before_start(&run, &[], Some("road"), &["[road.iso8608] harmonics = 200000", "1..=100000"]);
}

#[test]
fn a_ros_domain_id_that_is_not_a_number_is_refused_before_any_node_starts() {
    let run =
        GraphRun::new("pf-domain", "half-car").unwrap().set("transport.transports=[\"iceoryx2\", \"ros2\"]");
    refused_before_start(&run, &[("ROS_DOMAIN_ID", "abc")], None, &["ROS_DOMAIN_ID = \"abc\"", "0..=232"]);
}

#[test]
fn an_output_on_a_read_only_filesystem_is_refused_by_the_recorder_before_any_node_starts() {
    let mut run = GraphRun::new("pf-ro", "half-car").unwrap();
    let Some(ro) = Tmpfs::mount(&run.dir.join("read-only"), "ro,size=16k") else { return };
    run.recording = ro.dir().join("sub").join("run.mcap");
    refused_before_start(&run, &[], Some("recorder"), &["[recorder] out", "Read-only file system"]);
}
