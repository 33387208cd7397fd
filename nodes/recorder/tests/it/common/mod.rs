//! Shared helpers of the recorder tests: scenarios, an in-process recorder thread, MCAP reading.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use byteorder::LittleEndian;
use fracsim_msgs::Message;
use fracsim_recorder::sink::CDR_LE_HEADER;
use fracsim_recorder::{NodeError, RecordingSummary};
use fracsim_scenario::Scenario;
use fracsim_transport::local::LocalBus;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;

/// A fresh output path under cargo's per-test temporary directory.
pub fn out_path(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fracsim-recorder-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.mcap"));
    let _ = std::fs::remove_file(&path);
    path
}

/// A scenario for `model` with crossbeam transport, recording to `out`, plus `extra` TOML lines
/// (whole sections) and `overrides`.
pub fn scenario(
    model: &str,
    controller: &str,
    out: &Path,
    extra: &str,
    overrides: &[&str],
) -> Result<Scenario, String> {
    let text = format!(
        "[scenario]\nname = \"rec-test\"\nduration_s = 1.0\n[sim]\nmodel = \"{model}\"\n\
         [controller]\nmode = \"{controller}\"\n[transport]\ntransports = [\"crossbeam\"]\n\
         [recorder]\nout = {out:?}\n{extra}"
    );
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(&text, Path::new("test.toml"), &overrides).map_err(|e| e.to_string())
}

/// The recorder running on its own thread over `bus`.
pub struct RecorderThread {
    /// Requests shutdown.
    pub shutdown: Shutdown,
    handle: JoinHandle<Result<RecordingSummary, NodeError>>,
}

impl RecorderThread {
    /// Starts the recorder and waits for its ready callback (every subscriber open); returns
    /// the error instead if it fails before that.
    pub fn start(scenario: &Scenario, bus: &LocalBus) -> Result<Self, NodeError> {
        let (tx, rx) = mpsc::channel();
        let shutdown = Shutdown::manual();
        let (scenario, bus, flag) = (scenario.clone(), bus.clone(), shutdown.clone());
        let handle = std::thread::spawn(move || {
            let transports = Transports::open("recorder", &scenario.transport, Some(bus))?;
            fracsim_recorder::run(&scenario, &transports, &flag, |_| tx.send(()).unwrap())
        });
        match rx.recv_timeout(Duration::from_secs(10)) {
            Ok(()) => Ok(Self { shutdown, handle }),
            Err(_) => Err(handle.join().unwrap().expect_err("the recorder neither got ready nor failed")),
        }
    }

    /// Waits for the recorder to finish (it must stop on its own or after `shutdown`).
    pub fn join(self) -> Result<RecordingSummary, NodeError> {
        self.handle.join().unwrap()
    }
}

/// Every message of `M` on `topic` in the file: (decoded message, MCAP sequence, log time).
pub fn decoded<M: Message>(bytes: &[u8], topic: &str) -> Vec<(M, u32, u64)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| {
            assert_eq!(m.data[..4], CDR_LE_HEADER, "encapsulation header on {topic}");
            let (msg, used) = cdr_encoding::from_bytes::<M, LittleEndian>(&m.data[4..]).unwrap();
            assert_eq!(used, m.data.len() - 4, "whole payload decoded on {topic}");
            // publishTime is the send time the transport carried: on one host's clock it comes
            // before the receive time (logTime), and never lags it by more than the test's run.
            assert!(m.publish_time > 0 && m.publish_time <= m.log_time, "{topic}: {m:?}");
            assert!(m.log_time - m.publish_time < 60_000_000_000, "{topic}: {m:?}");
            (msg, m.sequence, m.log_time)
        })
        .collect()
}

/// The profile in the file's header record.
pub fn header_profile(bytes: &[u8]) -> String {
    let first = mcap::read::LinearReader::new(bytes).unwrap().next().unwrap().unwrap();
    match first {
        mcap::records::Record::Header(h) => h.profile,
        other => panic!("first record is not a header: {other:?}"),
    }
}
