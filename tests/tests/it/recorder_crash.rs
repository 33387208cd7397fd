//! A recorder killed with SIGKILL mid-run (real-time half-car graph over iceoryx2): a streaming
//! reader gets every message of every complete chunk of the cut file, `fracsim-recorder recover`
//! turns it into a file rosbags opens and decodes, and the loss is bounded by the flush interval.
//!
//! Python (the reference `mcap` streaming reader, `mcap-ros2-support`, `rosbags`) is
//! `$FRACSIM_PYTHON` or `<repo>/.venv/bin/python` (made by launch-scripts/test.sh).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use fracsim_plot::recording::Recording;
use fracsim_tests::graph::{bin_dir, repo_root, send_signal, wait_until, GraphRun};

const STATE_TOPIC: &str = "/fracsim/half_car/state";
/// The recorder's default flush interval (`recorder.flush_interval_ms`).
const FLUSH_INTERVAL_MS: u64 = 100;
/// Allowance beyond the flush interval for the kill instant against the last flushed message:
/// the recorder's idle sleep (0.5 ms) and one drain pass (< 1 ms at these rates), the `kill`
/// command's own start-up (a few ms; the instant is taken after it returns, so this only
/// overestimates the loss) and the VM's scheduling stalls (up to ~28 ms measured, DESIGN §8).
const LOSS_MARGIN_MS: u64 = 50;

fn python() -> PathBuf {
    fracsim_tests::graph::python("the recorder crash tests (mcap, rosbags)")
}

/// Per topic (count, last log time ns) and the other lines of tests/python/mcap_crash_check.py.
struct PyRead {
    topics: BTreeMap<String, (u64, u64)>,
    lines: Vec<String>,
}

fn py_read(mode: &str, file: &Path) -> PyRead {
    let script = repo_root().join("tests/python/mcap_crash_check.py");
    let out = Command::new(python()).arg(script).arg(mode).arg(file).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{mode}: {stdout}{}", String::from_utf8_lossy(&out.stderr));
    let mut topics = BTreeMap::new();
    let mut lines = Vec::new();
    for line in stdout.lines() {
        let parts: Vec<&str> = line.split_whitespace().collect();
        if parts.first() == Some(&"topic") {
            topics.insert(parts[1].to_string(), (parts[2].parse().unwrap(), parts[3].parse().unwrap()));
        } else {
            lines.push(line.to_string());
        }
    }
    PyRead { topics, lines }
}

/// The pid of the process whose command line contains both needles.
fn pid_of(a: &str, b: &str) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let raw = std::fs::read(e.path().join("cmdline")).ok()?;
        let cmd = String::from_utf8_lossy(&raw).replace('\0', " ");
        (cmd.contains(a) && cmd.contains(b) && !cmd.contains("run.sh")).then_some(pid)
    })
}

fn unix_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

#[test]
fn sigkill_loses_at_most_a_flush_interval_and_recover_makes_a_rosbags_readable_file() {
    // Real time at 1 kHz (wall clock): 60 s cannot finish before the kill.
    let run = GraphRun::new("crash", "half-car").unwrap().set("sim.mode=\"realtime\"").duration(60.0);
    let mut child = run.spawn().unwrap();
    let started = wait_until(Duration::from_secs(30), || {
        std::fs::metadata(&run.recording).map(|m| m.len() > 0).unwrap_or(false)
    });
    assert!(started, "recording never appeared");
    // The recorder starts first; the graph runs once the sim is up.
    assert!(wait_until(Duration::from_secs(30), || pid_of("fracsim-sim", &run.id).is_some()), "no sim");
    let recorder = pid_of("fracsim-recorder", &run.id).expect("recorder process");
    // ~2.5 s of data: about 25 timed flushes.
    std::thread::sleep(Duration::from_millis(2500));
    send_signal(recorder, "KILL").unwrap();
    let kill_ns = unix_ns();
    // run.sh sees the recorder die and stops the other nodes itself (sim first).
    let status = child.wait().unwrap();
    assert!(!status.success(), "a killed recorder is a failed run");
    assert!(
        wait_until(Duration::from_secs(10), || run.processes_left().is_empty()),
        "{:?}",
        run.processes_left()
    );

    // The cut file: not finalised; the mcap crate's stream stops at the cut.
    let cut = Recording::open(&run.recording).unwrap();
    assert!(!cut.finalised, "a SIGKILLed recording has no footer");
    let rust_counts: BTreeMap<String, u64> =
        cut.topics.iter().map(|(t, r)| (t.clone(), r.messages.len() as u64)).collect();

    // Independent streaming reader: the same messages, every complete chunk.
    let stream = py_read("stream", &run.recording);
    let stream_counts: BTreeMap<String, u64> = stream.topics.iter().map(|(t, c)| (t.clone(), c.0)).collect();
    assert_eq!(stream_counts, rust_counts, "python stream vs mcap crate: {:?}", stream.lines);

    // recover → a finalised file rosbags opens and decodes.
    let recovered = run.dir.join("recovered.mcap");
    let out = Command::new(bin_dir().join("fracsim-recorder"))
        .arg("recover")
        .arg(&run.recording)
        .arg(&recovered)
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{report}{}", String::from_utf8_lossy(&out.stderr));
    let bags = py_read("rosbags", &recovered);
    let bag_counts: BTreeMap<String, u64> = bags.topics.iter().map(|(t, c)| (t.clone(), c.0)).collect();
    assert_eq!(bag_counts, rust_counts, "recovered (rosbags) vs the cut file's complete chunks\n{report}");
    let states = bag_counts[STATE_TOPIC];
    // ≥ 2.5 s of 1 kHz states minus start-up and the last flush interval.
    assert!(states > 1500, "{states} states\n{report}");
    assert!(rust_counts.contains_key("/fracsim/road") && rust_counts.contains_key("/fracsim/status"));

    // Loss: the last recovered state was received within a flush interval (+ margin) of the kill.
    let last_state_ns = bags.topics[STATE_TOPIC].1;
    let lag_ms = kill_ns.saturating_sub(last_state_ns) as f64 * 1e-6;
    eprintln!(
        "recorder_crash: kill − last recovered state = {lag_ms:.1} ms; {states} states recovered; \
         bound {FLUSH_INTERVAL_MS} + {LOSS_MARGIN_MS} ms\n{report}"
    );
    assert!(last_state_ns < kill_ns, "log times are receive times before the kill");
    assert!(lag_ms <= (FLUSH_INTERVAL_MS + LOSS_MARGIN_MS) as f64, "lost {lag_ms:.1} ms of data\n{report}");
}
