//! Two graphs started on one iceoryx2 namespace by mistake: each recorder records the other
//! graph's controller answering its sim. The summary must not call that a finished run: run.sh
//! exits non-zero and says the streams of more than one run are mixed, with no metrics.

use std::time::Duration;

use fracsim_tests::graph::{wait_until, GraphRun};

#[test]
fn two_graphs_on_one_namespace_are_reported_as_mixed_streams_and_fail() {
    let a = GraphRun::new("mixed", "msd-open-loop").unwrap().set("sim.mode=\"realtime\"").duration(3.0);
    // The same id: the same namespace and iceoryx2 file prefix; another recording, another
    // plant and step (so its samples of a tick differ from the first graph's: identical ones
    // could be one sample written again, which subscribers deliver once).
    let mut b = a.clone().set("sim.msd.k=2.0").set("controller.reference.amplitude=2.0");
    b.recording = a.dir.join("second.mcap");
    let first = a.spawn().unwrap();
    let started =
        wait_until(Duration::from_secs(30), || first.output_so_far().1.contains("fracsim-sim ready"));
    assert!(started, "{:?}", first.output_so_far());
    let second = b.spawn().unwrap();
    let out = first.wait_with_output().unwrap();
    drop(second.wait_with_output());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_ne!(out.status.code(), Some(0), "a mixed recording passed as a run: {stdout}");
    assert!(stdout.contains("RUN INCOMPLETE: streams of more than one run are mixed"), "{stdout}");
    assert!(stdout.contains("/fracsim/command") && stdout.contains("repeated"), "{stdout}");
    assert!(!stdout.contains("rise (10"), "metrics printed for a mixed recording: {stdout}");
}
