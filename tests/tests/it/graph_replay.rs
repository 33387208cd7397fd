//! Record → replay → record again gives identical payloads: a lockstep MSD run (controller,
//! sim, recorder processes over iceoryx2) is recorded; `fracsim-replay` plays that file at
//! `--rate max` to a fresh `fracsim-recorder` of the same graph's topics, whose recording must
//! hold the same messages, per topic, in order, byte for byte (CDR payloads), none missing.
//! Then a looping replay at rate 1 stops cleanly on SIGTERM with its summary.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use fracsim_msgs::{Message, MsdState};
use fracsim_plot::recording::Recording;
use fracsim_tests::graph::{node_binary, repo_root, send_signal, GraphRun};

/// Recorded simulated time (s): 1001 states at 1 kHz, enough for the step response to settle.
const DURATION_S: f64 = 1.0;
const SCENARIO: &str = "msd-state-feedback";

/// The overrides that isolate `run` (what run.sh derives from FRACSIM_NAMESPACE and
/// FRACSIM_IOX_PREFIX), plus the run's own (iceoryx2 only, a queue deeper than the run).
fn isolation_sets(run: &GraphRun) -> Vec<String> {
    let mut sets = run.sets.clone();
    sets.push(format!("transport.namespace=\"{}\"", run.id));
    sets.push(format!("transport.iceoryx2.file_prefix=\"{}_\"", run.id));
    sets
}

/// A node process with its stdout lines arriving on a channel.
struct Node {
    child: Child,
    lines: Receiver<String>,
    seen: Vec<String>,
}

impl Node {
    fn spawn(name: &str, args: &[String]) -> Node {
        let mut child = Command::new(node_binary(name).unwrap())
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        let stdout = child.stdout.take().unwrap();
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Node { child, lines, seen: Vec::new() }
    }

    /// Waits for a stdout line equal to `want`.
    fn wait_line(&mut self, want: &str, limit: Duration) {
        let end = Instant::now() + limit;
        while let Some(left) = end.checked_duration_since(Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    let hit = line == want;
                    self.seen.push(line);
                    if hit {
                        return;
                    }
                }
                Err(_) => break,
            }
        }
        let _ = self.child.kill();
        panic!("no {want:?} within {limit:?}; stdout so far: {:?}", self.seen);
    }

    /// Waits for the process to exit (killing it after `limit`); returns its status and output.
    fn wait_exit(mut self, limit: Duration) -> (ExitStatus, String) {
        let end = Instant::now() + limit;
        let status = loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                break status;
            }
            if Instant::now() > end {
                let _ = self.child.kill();
                panic!("process did not exit within {limit:?}; stdout: {:?}", self.seen);
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        // The reader thread ends at EOF; take what it still holds.
        while let Ok(line) = self.lines.recv_timeout(Duration::from_millis(500)) {
            self.seen.push(line);
        }
        (status, self.seen.join("\n"))
    }
}

fn payloads(rec: &Recording, topic: &str) -> Vec<Vec<u8>> {
    rec.topics[topic].messages.iter().map(|m| m.data.clone()).collect()
}

/// Ticks missing between consecutive `sequence` numbers (= seq) of a per-tick topic.
fn seq_gaps(rec: &Recording, topic: &str) -> u64 {
    let seqs: Vec<u32> = rec.topics[topic].messages.iter().map(|m| m.sequence).collect();
    seqs.windows(2).map(|w| u64::from(w[1].saturating_sub(w[0]).saturating_sub(1))).sum()
}

fn replay_args(recording: &Path, extra: &[&str], sets: &[String]) -> Vec<String> {
    let mut args = vec![recording.display().to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    for kv in sets.iter().filter(|kv| kv.starts_with("transport.")) {
        args.push("--set".into());
        args.push(kv.clone());
    }
    args
}

#[test]
fn record_replay_record_gives_identical_payloads() {
    // 1. The original recording, through the launcher.
    let first = GraphRun::new("rpa", SCENARIO).unwrap().duration(DURATION_S);
    first.run().unwrap();
    let a = Recording::open(&first.recording).unwrap();
    assert!(a.finalised, "first recording not finalised");
    let states = a.topics[MsdState::TOPIC].messages.len();
    assert_eq!(states as f64, DURATION_S * 1000.0 + 1.0, "one state per tick 0..=N");

    // 2. A fresh recorder of the same graph's topics, in an isolation of its own.
    let second = GraphRun::new("rpb", SCENARIO).unwrap();
    let sets = isolation_sets(&second);
    let scenario = repo_root().join(format!("launch-scripts/scenarios/{SCENARIO}.toml"));
    let mut rec_args = vec![
        "--scenario".to_string(),
        scenario.display().to_string(),
        "--duration".into(),
        DURATION_S.to_string(),
        "--out".into(),
        second.recording.display().to_string(),
    ];
    for kv in &sets {
        rec_args.push("--set".into());
        rec_args.push(kv.clone());
    }
    let mut recorder = Node::spawn("recorder", &rec_args);
    recorder.wait_line("fracsim-recorder ready", Duration::from_secs(20));

    // 3. Replay as fast as possible: the recorder's iceoryx2 queue (16384 samples) holds the
    //    whole run, so nothing can be overwritten however far the recorder falls behind.
    let mut replay = Node::spawn("replay", &replay_args(&first.recording, &["--rate", "max"], &sets));
    replay.wait_line("fracsim-replay ready", Duration::from_secs(20));
    let (status, replay_out) = replay.wait_exit(Duration::from_secs(20));
    assert!(status.success(), "replay failed ({status}):\n{replay_out}");
    eprintln!("{replay_out}");
    // The recorded final SimStatus (FINISHED) ends the second recording, as it ended the first.
    let (status, out) = recorder.wait_exit(Duration::from_secs(20));
    assert!(status.success(), "recorder failed ({status}):\n{out}");
    eprintln!("{out}");

    // 4. Same topics; per topic the same payloads in the same order; no gaps.
    let b = Recording::open(&second.recording).unwrap();
    assert!(b.finalised, "second recording not finalised");
    let topics: Vec<&String> = a.topics.keys().collect();
    assert_eq!(topics, b.topics.keys().collect::<Vec<_>>(), "same topics");
    assert_eq!(topics.len(), 4, "state, reference, command, status: {topics:?}");
    let mut total = 0;
    for topic in topics {
        let (pa, pb) = (payloads(&a, topic), payloads(&b, topic));
        assert_eq!(pb.len(), pa.len(), "{topic}: message count");
        let first_diff = pa.iter().zip(&pb).position(|(x, y)| x != y);
        assert_eq!(first_diff, None, "{topic}: payloads differ at message {first_diff:?}");
        assert_eq!(seq_gaps(&b, topic), seq_gaps(&a, topic), "{topic}: seq gaps");
        total += pa.len();
        // The replay's summary counts what it published on the topic: all of them.
        assert_eq!(summary_count(&replay_out, topic), Some(pa.len() as u64), "{topic} in:\n{replay_out}");
        eprintln!("{topic}: {} messages identical", pa.len());
    }
    for per_tick in ["/fracsim/msd/state", "/fracsim/command", "/fracsim/reference"] {
        assert_eq!(seq_gaps(&b, per_tick), 0, "{per_tick}: gaps");
    }
    eprintln!("{total} messages identical over {} topics", a.topics.len());

    // 5. --loop at rate 1 runs until SIGTERM, then exits 0 with its summary. Waiting 1.5 passes
    //    (the recording's log span, plus start-up slack) means the second pass has begun.
    let first_log =
        a.topics.values().filter_map(|t| t.messages.first()).map(|m| m.log_time_ns).min().unwrap();
    let last_log = a.topics.values().filter_map(|t| t.messages.last()).map(|m| m.log_time_ns).max().unwrap();
    let span = Duration::from_nanos(last_log - first_log);
    let third = GraphRun::new("rpc", SCENARIO).unwrap();
    let args = replay_args(&first.recording, &["--loop"], &isolation_sets(&third));
    let mut looping = Node::spawn("replay", &args);
    looping.wait_line("fracsim-replay ready", Duration::from_secs(20));
    std::thread::sleep(span * 3 / 2 + Duration::from_millis(200));
    send_signal(looping.child.id(), "TERM").unwrap();
    let (status, out) = looping.wait_exit(Duration::from_secs(5));
    assert!(status.success(), "looping replay after SIGTERM ({status}):\n{out}");
    let passes = out
        .split(" pass(es)")
        .next()
        .and_then(|head| head.rsplit(' ').next())
        .and_then(|n| n.parse::<u64>().ok());
    eprintln!("loop: recording spans {span:?}; {out}");
    assert!(out.contains("stopped: shutdown") && passes.is_some_and(|p| p >= 2), "{out}");
}

/// The `published` column of `topic` in a replay summary.
fn summary_count(summary: &str, topic: &str) -> Option<u64> {
    summary.lines().find_map(|line| {
        let cols: Vec<&str> = line.split_whitespace().collect();
        (cols.first() == Some(&topic)).then(|| cols.get(2).and_then(|n| n.parse().ok())).flatten()
    })
}
