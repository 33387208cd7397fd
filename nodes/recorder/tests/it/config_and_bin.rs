//! Bad recorder configuration is an error naming the field (exit code 2 from the binary), topic
//! filtering, overwrite protection, and the binary finalising its file on SIGTERM.

use std::io::{BufRead, BufReader};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use crate::common::{out_path, scenario, RecorderThread};
use fracsim_msgs::{Message, MsdState};
use fracsim_recorder::{NodeError, EXIT_CONFIG};
use fracsim_transport::local::LocalBus;

const BIN: &str = env!("CARGO_BIN_EXE_fracsim-recorder");

#[test]
fn out_must_be_mcap() {
    let out = out_path("x").with_extension("txt");
    let err = scenario("msd", "none", &out, "", &[]).unwrap_err();
    assert!(err.contains("[recorder] out") && err.contains(".mcap"), "{err}");
}

#[test]
fn unknown_topic_names_the_field_and_the_graph() {
    let out = out_path("unknown-topic");
    let sc = scenario("msd", "none", &out, "topics = [\"/fracsim/road\"]\n", &[]).unwrap();
    let err = RecorderThread::start(&sc, &LocalBus::new(16)).err().expect("rejected");
    assert!(matches!(err, NodeError::Config(_)));
    assert_eq!(err.exit_code(), EXIT_CONFIG);
    let text = err.to_string();
    // The road is not part of an MSD graph without a road node; the error lists what is.
    assert!(
        text.contains("[recorder] topics = /fracsim/road") && text.contains("/fracsim/msd/state"),
        "{text}"
    );
    assert!(!out.exists(), "no file is created for a bad config");
}

#[test]
fn topic_filter_records_only_the_listed_topics() {
    let out = out_path("filtered");
    let sc = scenario("msd", "pid", &out, "topics = [\"/fracsim/msd/state\"]\n", &[]).unwrap();
    let bus = LocalBus::new(64);
    let rec = RecorderThread::start(&sc, &bus).unwrap();
    let mut p = bus.publisher::<MsdState>(MsdState::TOPIC).unwrap();
    let mut m = MsdState::default();
    m.set_header(Default::default(), 0);
    fracsim_transport::Publisher::publish(&mut p, &m).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    rec.shutdown.request();
    let summary = rec.join().unwrap();
    assert_eq!(summary.topics.len(), 1);
    assert_eq!(summary.topics[0].count, 1);
}

#[test]
fn existing_file_is_refused_unless_overwrite() {
    let out = out_path("exists");
    std::fs::write(&out, b"precious").unwrap();
    let sc = scenario("msd", "none", &out, "", &[]).unwrap();
    let err = RecorderThread::start(&sc, &LocalBus::new(16)).err().expect("refused");
    assert!(err.to_string().contains("[recorder] out") && err.to_string().contains("exists"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    let sc = scenario("msd", "none", &out, "", &["recorder.overwrite=true"]).unwrap();
    let rec = RecorderThread::start(&sc, &LocalBus::new(16)).unwrap();
    rec.shutdown.request();
    rec.join().unwrap();
    assert!(mcap::Summary::read(&std::fs::read(&out).unwrap()).unwrap().is_some());
}

fn write_scenario(name: &str, recorder_lines: &str) -> std::path::PathBuf {
    let out = out_path(name);
    let path = out.with_extension("toml");
    // A process of its own: crossbeam alone is refused, so iceoryx2 in a namespace of its own.
    let namespace = format!("rec_bin_{}_{}", std::process::id(), name.replace('-', "_"));
    let text = format!(
        "[scenario]\nname = \"bin-test\"\nduration_s = 1.0\n[sim]\nmodel = \"msd\"\n\
         [transport]\ntransports = [\"iceoryx2\"]\nnamespace = \"{namespace}\"\n\
         [recorder]\nout = {out:?}\n{recorder_lines}"
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn binary_exits_2_on_bad_config() {
    for (name, lines, field) in
        [("bin-bad-out", "", "out"), ("bin-bad-topic", "topics = [\"/nope\"]\n", "topics")]
    {
        let file = write_scenario(name, lines);
        let mut cmd = Process::new(BIN);
        cmd.arg("--scenario").arg(&file);
        if name == "bin-bad-out" {
            cmd.args(["--out", "recording.txt"]);
        }
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(&format!("[recorder] {field}")), "{name}: {stderr}");
        assert!(!String::from_utf8_lossy(&out.stdout).contains("ready"));
    }
}

#[test]
fn binary_prints_ready_and_finalises_on_sigterm() {
    let file = write_scenario("bin-sigterm", "");
    let mcap_path = file.with_extension("mcap");
    let mut child = Process::new(BIN)
        .arg("--scenario")
        .arg(&file)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    assert_eq!(lines.next().unwrap().unwrap(), "fracsim-recorder ready");
    let status = Process::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let start = Instant::now();
    let code = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s.code();
        }
        assert!(start.elapsed() < Duration::from_secs(10), "recorder did not stop on SIGTERM");
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(code, Some(0));
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    assert!(
        rest[0].contains("stopped: shutdown") && rest[0].contains(mcap_path.to_str().unwrap()),
        "{rest:?}"
    );
    assert!(rest.iter().any(|l| l.contains("/fracsim/msd/state")), "{rest:?}");
    let summary = mcap::Summary::read(&std::fs::read(&mcap_path).unwrap()).unwrap().expect("finalised");
    assert_eq!(summary.channels.len(), 2, "msd state and status");
}
