//! A publisher process killed with SIGKILL and restarted: the subscriber (this process) keeps
//! running, receives again within 1 s of the restart, the restarted node cleans the dead one up,
//! and no shared memory of this test is left once everyone has exited.
//!
//! Isolation: every iceoryx2 file of this test carries the file prefix `fxk<pid>_`, so the files
//! checked are this test's only (other iceoryx2 users on the host use other prefixes).

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

use fracsim_msgs::{Message, RoadInput};
use fracsim_transport::config::Iceoryx2Config;
use fracsim_transport::iox::IoxNode;
use fracsim_transport::Subscriber;

const RESTART_SEQ: u64 = 1_000_000;

fn spawn(prefix: &str, ns: &str, first_seq: u64) -> (Child, BufReader<ChildStdout>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_iox_publisher"))
        .args([prefix, ns, "1000", &first_seq.to_string()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let out = BufReader::new(child.stdout.take().unwrap());
    (child, out)
}

fn line(out: &mut BufReader<ChildStdout>) -> String {
    let mut s = String::new();
    out.read_line(&mut s).unwrap();
    s.trim().to_string()
}

/// Receives until a sample with `seq >= min_seq` arrives; returns it and the time it took.
fn wait_for_seq(
    sub: &mut impl Subscriber<RoadInput>,
    min_seq: u64,
    limit: Duration,
) -> Option<(u64, Duration)> {
    let start = Instant::now();
    while start.elapsed() < limit {
        if let Some(m) = sub.recv_timeout(Duration::from_millis(5)).unwrap() {
            if m.seq >= min_seq {
                return Some((m.seq, start.elapsed()));
            }
        }
    }
    None
}

fn our_files(prefix: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut stack = vec![Path::new("/dev/shm").to_path_buf(), Path::new("/tmp/iceoryx2").to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for e in entries.flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
            } else if e.file_name().to_string_lossy().starts_with(prefix) {
                found.push(path.display().to_string());
            }
        }
    }
    found
}

#[test]
fn kill_9_and_restart_publisher() {
    let prefix = format!("fxk{}_", std::process::id());
    let ns = format!("kill-{}", std::process::id());
    let settings = Iceoryx2Config { file_prefix: Some(prefix.clone()), ..Iceoryx2Config::default() };
    let node = IoxNode::new("fracsim_test_subscriber", &ns, &settings).unwrap();
    let mut sub = node.subscriber::<RoadInput>(RoadInput::TOPIC).unwrap();

    // First publisher: runs, is received, then SIGKILL.
    let (mut first, mut out) = spawn(&prefix, &ns, 0);
    assert_eq!(line(&mut out), "dead_nodes_cleaned=0");
    assert_eq!(line(&mut out), "publishing");
    let (seq, _) = wait_for_seq(&mut sub, 100, Duration::from_secs(5)).expect("first publisher not received");
    assert!(seq < RESTART_SEQ);
    first.kill().unwrap(); // SIGKILL
    first.wait().unwrap();
    while sub.try_recv().unwrap().is_some() {}
    // The killed process left its resources behind (its node and publisher data segment).
    let stale = our_files(&prefix);
    assert!(stale.len() > 1, "expected stale files of the killed node: {stale:?}");

    // Restart: the new node removes the dead one and the subscriber receives again within 1 s.
    let spawned = Instant::now();
    let (mut second, mut out) = spawn(&prefix, &ns, RESTART_SEQ);
    assert_eq!(line(&mut out), "dead_nodes_cleaned=1");
    let (seq, _) = wait_for_seq(&mut sub, RESTART_SEQ, Duration::from_secs(3))
        .expect("restarted publisher not received");
    let to_first_sample = spawned.elapsed();
    assert!(seq >= RESTART_SEQ);
    assert!(to_first_sample < Duration::from_secs(1), "first sample {to_first_sample:?} after restart");
    eprintln!("restart → first sample: {:.1} ms", to_first_sample.as_secs_f64() * 1e3);
    // The subscriber keeps receiving the new stream: 200 more samples, in order. (A stall of
    // this test process longer than the 64-sample buffer overwrites samples — counted as a gap
    // here, and by the subscriber's `missed()` — so losses are reported, not asserted away.)
    let mut last = seq;
    let mut gaps = 0;
    for _ in 0..200 {
        let (s, _) = wait_for_seq(&mut sub, last + 1, Duration::from_secs(1)).expect("stream stalled");
        assert!(s > last, "out of order: {s} after {last}");
        gaps += s - last - 1;
        last = s;
    }
    eprintln!("samples overwritten while this test was descheduled: {gaps}");

    // Clean shutdown of the restarted publisher (close its stdin), then of this subscriber.
    drop(second.stdin.take());
    assert!(second.wait().unwrap().success());
    drop(sub);
    drop(node);
    // Nothing of this test remains but iceoryx2's per-prefix global management segment, which
    // iceoryx2 keeps by design (it is not a service resource); remove it too.
    let left: Vec<String> = our_files(&prefix).into_iter().filter(|f| !f.ends_with(".global_mgmt")).collect();
    assert!(left.is_empty(), "stale iceoryx2 files: {left:?}");
    for f in our_files(&prefix) {
        let _ = std::fs::remove_file(f);
    }
}
