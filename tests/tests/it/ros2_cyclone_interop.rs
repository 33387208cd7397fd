//! ROS 2 interop with an independent DDS: Eclipse Cyclone DDS (PyPI `cyclonedds`) in Python.
//!
//! - Rust → Cyclone: `ros2_interop_pub` publishes every fracsim type and `/clock` at 1 kHz for
//!   2 s; `tests/python/ros2_cyclone_receive.py` decodes them with ROS 2 naming (`rt/...`,
//!   `pkg::msg::dds_::Name_`, IDL built from `msgs/msg/*.msg`) and checks every field.
//! - Cyclone → Rust: `tests/python/ros2_cyclone_publish.py` publishes `Command` at 1 kHz; our
//!   `Ros2Subscriber` receives it and checks every field.
//!
//! The interpreter is `$FRACSIM_PYTHON` or `<repo>/.venv/bin/python` with
//! `tests/python/requirements.txt` installed; the tests fail (not skip) without it. Each test
//! has its own ROS_DOMAIN_ID so they run in parallel with each other and with other test
//! binaries.

use std::{
    collections::{BTreeSet, HashMap},
    io::{BufRead, BufReader},
    path::PathBuf,
    process::{Child, Command as Process, ExitStatus, Stdio},
    sync::mpsc,
    thread,
    time::{Duration, Instant},
};

use fracsim_msgs::{
    BagleyTorvikState, Command, DacOutput, FaultStatus, HalfCarState, Message, MsdState, QuarterCarState,
    Reference, RoadInput, RosMessage, SimStatus, ThirdOrderState, VdpState,
};
use fracsim_tests::graph::CYCLONE_LOOPBACK_URI;
use fracsim_tests::ros2_pattern::Pattern;
use fracsim_transport::ros2::{Delivery, Ros2Node, TopicQos};

/// Samples per topic: 2 s at 1 kHz.
const COUNT: u64 = 2000;
/// Best-effort topics must deliver at least this fraction. On loopback nothing is lost on the
/// wire; what is lost is socket-buffer overflow while a reader thread is descheduled. This VM
/// stalls threads for up to ~12–28 ms (DESIGN §8) — a few such stalls in 2 s cost a few percent
/// at 11 streams × 1 kHz, so 90 % leaves room for a busy machine but catches a broken stream.
const BEST_EFFORT_MIN_FRACTION: f64 = 0.90;
/// Reliable topics repair losses; only a reader that falls more than the keep-last depth (10)
/// behind during a stall can lose samples, so they must deliver nearly everything.
const RELIABLE_MIN_FRACTION: f64 = 0.98;
/// `/clock` is keep-last 1 by design (only the newest time matters): RustDDS's writer keeps one
/// sample for its event-loop thread to send, so a tick written while the previous one still
/// waits replaces it. The fraction then measures how often that thread is ≥ 1 ms late on this
/// loaded VM (≈ 80 % measured with 11 streams at 1 kHz); half is the floor for "a live clock".
const CLOCK_MIN_FRACTION: f64 = 0.50;
/// Upper bound on any child process of these tests (s).
const CHILD_TIMEOUT_S: u64 = 40;

/// The Python interpreter of the test venv; panics with what to do when it is missing.
fn python() -> PathBuf {
    let path = fracsim_tests::graph::python("the ROS 2 interop tests (Cyclone DDS)");
    let import = Process::new(&path).args(["-c", "import cyclonedds"]).output();
    assert!(
        import.as_ref().is_ok_and(|o| o.status.success()),
        "{} cannot import cyclonedds: run `{} -m pip install -r tests/python/requirements.txt` \
         ({import:?})",
        path.display(),
        path.display()
    );
    path
}

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A domain id no other process holds (each call claims another; `slot` names the caller).
fn test_domain(_slot: u32) -> u16 {
    fracsim_transport::ros2::claim_domain().expect("a free DDS domain")
}

/// Starts a Python script of tests/python with Cyclone set up for loopback; stdout is piped.
fn spawn_python(script: &str, args: &[String]) -> Child {
    let dir = repo_root().join("tests/python");
    let python = python();
    Process::new(&python)
        .arg(dir.join(script))
        .args(args)
        .current_dir(&dir)
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK_URI)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {script} with {}: {e}", python.display()))
}

/// The child's stdout lines, as they come.
fn lines_of(child: &mut Child) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    let stdout = child.stdout.take().expect("stdout is piped");
    thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// Waits for the child to exit, killing it after `timeout`.
fn wait_exit(child: &mut Child, what: &str, timeout: Duration) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            return status;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            panic!("{what} did not finish within {timeout:?}");
        }
        thread::sleep(Duration::from_millis(20));
    }
}

/// `key=value` fields of a result line.
fn fields(line: &str) -> HashMap<&str, &str> {
    line.split_whitespace().filter_map(|kv| kv.split_once('=')).collect()
}

fn num(map: &HashMap<&str, &str>, key: &str) -> u64 {
    map.get(key).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("no {key} in {map:?}"))
}

/// `ROS_TYPE,TOPIC,QOS` argument of the receiver script for type `M`.
fn topic_arg<M: Message>() -> String {
    let qos = match TopicQos::for_type::<M>().delivery {
        Delivery::Reliable => "reliable",
        Delivery::BestEffort => "best_effort",
    };
    format!("{},{},{qos}", M::ROS_TYPE, M::TOPIC)
}

#[test]
fn cyclone_receives_and_decodes_every_type_and_clock() {
    let domain = test_domain(0);
    let topics = [
        topic_arg::<RoadInput>(),
        topic_arg::<HalfCarState>(),
        topic_arg::<QuarterCarState>(),
        topic_arg::<MsdState>(),
        topic_arg::<VdpState>(),
        topic_arg::<DacOutput>(),
        topic_arg::<ThirdOrderState>(),
        topic_arg::<BagleyTorvikState>(),
        topic_arg::<Command>(),
        topic_arg::<Reference>(),
        topic_arg::<SimStatus>(),
        topic_arg::<FaultStatus>(),
    ];
    let mut args = vec![
        "--domain".to_string(),
        domain.to_string(),
        "--msg-dir".to_string(),
        repo_root().join("msgs/msg").display().to_string(),
        "--clock".to_string(),
    ];
    for t in &topics {
        args.extend(["--topic".to_string(), t.clone()]);
    }
    let mut receiver = spawn_python("ros2_cyclone_receive.py", &args);
    let lines = lines_of(&mut receiver);
    let ready = lines.recv_timeout(Duration::from_secs(CHILD_TIMEOUT_S));
    assert_eq!(ready.as_deref(), Ok("READY"), "Cyclone receiver did not start");

    let publisher = Process::new(env!("CARGO_BIN_EXE_ros2_interop_pub"))
        // The domain through ROS_DOMAIN_ID: checks that our nodes honour it.
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["--count", &COUNT.to_string()])
        .args(["--rate-hz", "1000", "--match-timeout-s", "15"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn();
    let mut publisher = publisher.expect("start ros2_interop_pub");
    let pub_lines = lines_of(&mut publisher);
    let status = wait_exit(&mut publisher, "ros2_interop_pub", Duration::from_secs(CHILD_TIMEOUT_S));
    assert!(status.success(), "ros2_interop_pub failed: {status}");
    let rx_status = wait_exit(&mut receiver, "Cyclone receiver", Duration::from_secs(CHILD_TIMEOUT_S));

    // Our side: everything queued reached DDS (the queue holds 1 s, so nothing may drop).
    let stats: Vec<String> = pub_lines.try_iter().collect();
    assert_eq!(stats.len(), topics.len() + 1, "publisher stats: {stats:?}");
    for line in &stats {
        let f = fields(line);
        assert_eq!(num(&f, "written"), COUNT, "{line}");
        assert_eq!(num(&f, "dropped_full") + num(&f, "write_failures"), 0, "{line}");
    }

    let results: Vec<String> = lines.try_iter().filter(|l| l.starts_with("RESULT")).collect();
    for line in &results {
        println!("{line}");
    }
    assert!(rx_status.success(), "Cyclone receiver found field mismatches: {rx_status}");
    assert_eq!(results.len(), topics.len() + 1, "one RESULT per topic and /clock");
    for line in &results {
        let f = fields(line);
        let topic = f["topic"];
        let min_fraction = if topic == fracsim_msgs::CLOCK_TOPIC {
            // The final simulation time is never superseded, so it must arrive.
            assert_eq!(num(&f, "max"), COUNT, "last /clock sample missing: {line}");
            CLOCK_MIN_FRACTION
        } else if [Command::TOPIC, Reference::TOPIC].contains(&topic) {
            RELIABLE_MIN_FRACTION
        } else {
            BEST_EFFORT_MIN_FRACTION
        };
        assert_eq!(num(&f, "bad"), 0, "{line}");
        // Every seq is one we sent, each arrives at most once and in order.
        assert!(num(&f, "min") >= 1 && num(&f, "max") <= COUNT, "{line}");
        assert_eq!(num(&f, "received"), num(&f, "distinct"), "duplicates: {line}");
        assert_eq!(num(&f, "out_of_order"), 0, "{line}");
        let fraction = num(&f, "distinct") as f64 / COUNT as f64;
        assert!(fraction >= min_fraction, "received {fraction:.3} < {min_fraction}: {line}");
    }
}

/// Arguments of ros2_cyclone_publish.py for `count` reliable Commands on their topic, plus `extra`.
fn command_publisher_args(domain: u16, count: u64, extra: &[&str]) -> Vec<String> {
    publisher_args::<Command>(domain, count, extra)
}

/// Arguments of ros2_cyclone_publish.py for `count` samples of `M` on its topic.
fn publisher_args<M: Message>(domain: u16, count: u64, extra: &[&str]) -> Vec<String> {
    let fixed = [
        "--domain".to_string(),
        domain.to_string(),
        "--msg-dir".to_string(),
        repo_root().join("msgs/msg").display().to_string(),
        "--type".to_string(),
        M::ROS_TYPE.to_string(),
        "--topic".to_string(),
        M::TOPIC.to_string(),
        "--qos".to_string(),
        "reliable".to_string(),
        "--depth".to_string(),
        "10".to_string(),
        "--count".to_string(),
        count.to_string(),
    ];
    fixed.into_iter().chain(extra.iter().map(|s| s.to_string())).collect()
}

/// Malformed CDR on `M`'s topic: Cyclone publishes samples of `M`'s type name holding only
/// stamp and seq (an older layout of the same name). Our subscriber neither panics nor
/// delivers them: each is counted (decode error or wrong type) — and it goes on to deliver the
/// well-formed samples of the next publisher.
fn malformed_samples_are_counted_and_the_next_good_ones_delivered<M>(tag: &str)
where
    M: RosMessage + Pattern + PartialEq + std::fmt::Debug,
{
    const MALFORMED: u64 = 200;
    let domain = test_domain(2);
    let node = Ros2Node::with_domain(&format!("interop_bad_{tag}"), domain).expect("ROS 2 node");
    let sub = node.create_subscriber::<M>(M::TOPIC, TopicQos::for_type::<M>(), 2000).expect("subscriber");
    let mut short = spawn_python(
        "ros2_cyclone_publish.py",
        &publisher_args::<M>(domain, MALFORMED, &["--keep-fields", "2"]),
    );
    let status = wait_exit(&mut short, "malformed publisher", Duration::from_secs(CHILD_TIMEOUT_S));
    assert!(status.success(), "Cyclone publisher failed: {status}");
    let got = sub.recv_timeout(Duration::from_millis(500)).expect("subscriber alive");
    assert!(got.is_none(), "{}: a malformed sample was delivered: {got:?}", M::TOPIC);
    let refused = sub.counts().decode_errors + sub.counts().wrong_type;
    println!("{} malformed: {:?}", M::TOPIC, sub.counts());
    assert!(
        refused > 0 && refused <= MALFORMED,
        "{}: refused {refused} of {MALFORMED}: {:?}",
        M::TOPIC,
        sub.counts()
    );
    assert_eq!(sub.counts().received, 0);

    let mut good = spawn_python("ros2_cyclone_publish.py", &publisher_args::<M>(domain, MALFORMED, &[]));
    let status = wait_exit(&mut good, "well-formed publisher", Duration::from_secs(CHILD_TIMEOUT_S));
    assert!(status.success(), "Cyclone publisher failed: {status}");
    let mut received = 0;
    while let Some(msg) = sub.recv_timeout(Duration::from_millis(500)).expect("subscriber alive") {
        assert_eq!(msg, M::pattern(msg.seq()));
        received += 1;
    }
    assert!(
        received > MALFORMED / 2,
        "{}: after the malformed ones, received {received} of {MALFORMED}",
        M::TOPIC
    );
}

/// Every topic a node subscribes to: the sim's inputs, the status the others stop on, a state.
#[test]
fn our_subscriber_counts_malformed_commands_and_goes_on() {
    malformed_samples_are_counted_and_the_next_good_ones_delivered::<Command>("command");
}

#[test]
fn our_subscriber_counts_malformed_road_inputs_and_goes_on() {
    malformed_samples_are_counted_and_the_next_good_ones_delivered::<RoadInput>("road");
}

#[test]
fn our_subscriber_counts_malformed_references_and_goes_on() {
    malformed_samples_are_counted_and_the_next_good_ones_delivered::<Reference>("reference");
}

#[test]
fn our_subscriber_counts_malformed_statuses_and_goes_on() {
    malformed_samples_are_counted_and_the_next_good_ones_delivered::<SimStatus>("status");
}

#[test]
fn our_subscriber_counts_malformed_states_and_goes_on() {
    malformed_samples_are_counted_and_the_next_good_ones_delivered::<MsdState>("state");
}

#[test]
fn our_subscriber_receives_commands_from_cyclone() {
    let domain = test_domain(1);
    let node = Ros2Node::with_domain("interop_sub", domain).expect("ROS 2 node");
    // A 2000-sample queue: the whole run fits even if this test thread is descheduled.
    let sub = node
        .create_subscriber::<Command>(Command::TOPIC, TopicQos::for_type::<Command>(), 2000)
        .expect("subscriber");
    let mut cyclone = spawn_python("ros2_cyclone_publish.py", &command_publisher_args(domain, COUNT, &[]));
    let lines = lines_of(&mut cyclone);

    let mut seqs = BTreeSet::new();
    let mut mismatches = Vec::new();
    let start = Instant::now();
    let mut exited = None;
    loop {
        match sub.recv_timeout(Duration::from_millis(200)).expect("subscriber alive") {
            Some(cmd) => {
                if cmd != Command::pattern(cmd.seq) {
                    mismatches.push(cmd);
                }
                seqs.insert(cmd.seq);
            }
            // Queue idle and the publisher gone: everything that will come has come.
            None if exited.is_some() => break,
            None => {}
        }
        if exited.is_none() {
            exited = cyclone.try_wait().expect("try_wait");
        }
        assert!(start.elapsed() < Duration::from_secs(CHILD_TIMEOUT_S), "Cyclone publisher hung");
    }
    let status = exited.expect("exited");
    assert!(status.success(), "Cyclone publisher failed: {status}");
    let sent: Vec<String> = lines.try_iter().collect();
    println!("{sent:?}; received {} distinct, counts {:?}", seqs.len(), sub.counts());
    assert!(mismatches.is_empty(), "field mismatches: {:?}", &mismatches[..mismatches.len().min(5)]);
    assert!(seqs.first().is_some_and(|&s| s >= 1) && seqs.last().is_some_and(|&s| s <= COUNT));
    assert_eq!(sub.counts().dropped_full + sub.counts().decode_errors, 0);
    let fraction = seqs.len() as f64 / COUNT as f64;
    assert!(fraction >= RELIABLE_MIN_FRACTION, "received {fraction:.3} of {COUNT}");
}
