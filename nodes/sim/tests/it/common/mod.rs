//! Shared helpers: scenarios from TOML text, a sim node run on its own thread over a shared
//! crossbeam [`LocalBus`], and the other nodes played by the test with real bus ports.
#![allow(dead_code)]

use std::path::Path;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use fracsim_msgs::{Message, SimStatus, STATUS_FLAG_DIVERGED, STATUS_FLAG_FINISHED};
use fracsim_scenario::Scenario;
use fracsim_sim::{run, NodeError, Summary};
use fracsim_transport::local::{LocalBus, LocalSubscriber};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::Subscriber;

/// Channel depth of the test bus: every sample of a run fits, so no consumer ever drops.
pub const BUS_CAPACITY: usize = 1 << 15;
/// How long a test waits for the next sample before it calls the run stuck.
pub const SAMPLE_WAIT: Duration = Duration::from_secs(10);

/// A scenario from `[scenario]`-less TOML body text, on crossbeam only.
pub fn scenario(body: &str) -> Scenario {
    let text = format!(
        "[scenario]\nname = \"test\"\nduration_s = 1.0\n{body}\n[transport]\ntransports = [\"crossbeam\"]\n"
    );
    Scenario::from_toml_str(&text, Path::new("test.toml"), &[]).unwrap()
}

/// A scenario with `--set`-style overrides applied to `body`.
pub fn scenario_with(body: &str, overrides: &[&str]) -> Scenario {
    let text = format!("{body}\n[transport]\ntransports = [\"crossbeam\"]\n");
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(&text, Path::new("test.toml"), &overrides).unwrap()
}

/// The sim node running on its own thread.
pub struct SimThread {
    /// The run's result.
    pub handle: JoinHandle<Result<Summary, NodeError>>,
    /// Ask it to stop.
    pub shutdown: Shutdown,
}

/// Starts `run` on `bus` and returns once it is ready (all its ports open).
pub fn start_sim(scenario: &Scenario, bus: &LocalBus) -> SimThread {
    let (scenario, bus) = (scenario.clone(), bus.clone());
    let shutdown = Shutdown::manual();
    let flag = shutdown.clone();
    let (ready_tx, ready_rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        let transports = Transports::open("sim", &scenario.transport, Some(bus))?;
        run(
            &scenario,
            &transports,
            &flag,
            move || {
                let _ = ready_tx.send(());
            },
            |_, _| {},
        )
    });
    // A run that fails before it is ready drops the sender: join and show the error.
    if ready_rx.recv_timeout(SAMPLE_WAIT).is_err() {
        let result = handle.join().unwrap();
        panic!("sim never became ready: {result:?}");
    }
    SimThread { handle, shutdown }
}

impl SimThread {
    /// Waits for the run to end.
    pub fn join(self) -> Result<Summary, NodeError> {
        self.handle.join().unwrap()
    }
}

/// Next sample or panic after [`SAMPLE_WAIT`].
pub fn next<M: Message>(sub: &mut LocalSubscriber<M>) -> M {
    sub.recv_timeout(SAMPLE_WAIT).unwrap().unwrap_or_else(|| panic!("no {} within {SAMPLE_WAIT:?}", M::TOPIC))
}

/// Every state sample until seq `last` (inclusive), in order.
pub fn collect<M: Message>(sub: &mut LocalSubscriber<M>, last: u64) -> Vec<M> {
    let mut out = Vec::with_capacity(last as usize + 1);
    loop {
        let s = next(sub);
        assert_eq!(s.seq(), out.len() as u64, "{}: gap or reorder", M::TOPIC);
        out.push(s);
        if s.seq() == last {
            return out;
        }
    }
}

/// Every status already queued (the run has ended).
pub fn drain_status(sub: &mut LocalSubscriber<SimStatus>) -> Vec<SimStatus> {
    let mut out = Vec::new();
    while let Some(s) = sub.try_recv().unwrap() {
        out.push(s);
    }
    out
}

/// The last status is the final one: FINISHED, not DIVERGED, and the only one of its tick.
pub fn assert_finished(statuses: &[SimStatus], ticks: u64) {
    let last = statuses.last().expect("no status");
    assert_eq!(last.seq, ticks);
    assert_ne!(last.flags & STATUS_FLAG_FINISHED, 0, "{last:?}");
    assert_eq!(last.flags & STATUS_FLAG_DIVERGED, 0, "{last:?}");
    // One status per tick: the final one replaces the periodic status of the last tick.
    assert_eq!(statuses.iter().filter(|s| s.seq == ticks).count(), 1, "statuses at tick {ticks}");
}
