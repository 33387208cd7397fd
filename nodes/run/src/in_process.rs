//! The in-process graph: the same node code as the node binaries — sim, road, controller and
//! recorder, as the scenario needs them — run as threads of one process, their ports on one
//! [`LocalBus`] of crossbeam channels instead of iceoryx2 and ROS 2.
//!
//! It is for batch work (sweeps, reports, long lockstep runs): no process boundary and no
//! shared-memory hop, so a lockstep tick costs what the maths and the recording cost. What goes
//! over the bus is what goes over iceoryx2 in a multi-process run, so its recording holds the
//! same payloads on the same topics (`tests/tests/it/graph_in_process.rs` checks it tick by
//! tick). The bus delivers as the multi-process run's iceoryx2 ports would
//! ([`Iceoryx2Config::effective_delivery`]: back-pressure in lockstep, so nothing is lost).
//!
//! Not in-process: the live view (Foxglove: refused, see [`in_process_scenario`]) and anything
//! outside this process — ROS 2 and iceoryx2 are not opened, so no `/clock` or ROS 2 topic is
//! published and no external node or tool can join the run.
//!
//! [`Iceoryx2Config::effective_delivery`]: fracsim_transport::config::Iceoryx2Config::effective_delivery

use std::path::Path;
use std::thread::ScopedJoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};
use fracsim_controller::ControllerSummary;
use fracsim_recorder::summary::RecordingSummary;
use fracsim_road::RoadSummary;
use fracsim_scenario::{NodeKind, Scenario, ScenarioError};
use fracsim_transport::config::{IoxDelivery, TransportConfig, TransportKind};
use fracsim_transport::local::LocalBus;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;

use crate::launch::Launch;

/// How long the other nodes may go on after the sim has ended before they are stopped (s): as
/// run.sh's `FRACSIM_STOP_TIMEOUT_S` default.
pub const STOP_TIMEOUT_S: u64 = 10;

/// Why an in-process run failed.
#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    /// The sim node failed.
    #[error("sim: {0}")]
    Sim(#[from] fracsim_sim::NodeError),
    /// The road node failed.
    #[error("road: {0}")]
    Road(#[from] fracsim_road::NodeError),
    /// The controller node failed.
    #[error("controller: {0}")]
    Controller(#[from] fracsim_controller::NodeError),
    /// The recorder node failed.
    #[error("recorder: {0}")]
    Recorder(#[from] fracsim_recorder::NodeError),
    /// A node's in-process ports could not be opened.
    #[error("{node}: {source}")]
    Ports {
        /// The node.
        node: &'static str,
        /// Why.
        source: fracsim_transport::TransportError,
    },
    /// A signal stopped the run before the sim started.
    #[error("stopped by signal {0} before the sim started")]
    Interrupted(i32),
    /// A node's thread panicked (a bug): the run was stopped.
    #[error("{0}: its thread panicked; the run was stopped")]
    Panicked(&'static str),
}

impl GraphError {
    /// The process exit code: the failing node's own (2 for bad input), 1 for a panic, 128 +
    /// the signal for a stop before the sim started.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Sim(e) => e.exit_code(),
            Self::Road(e) => e.exit_code(),
            Self::Controller(e) => e.exit_code(),
            Self::Recorder(e) => e.exit_code(),
            Self::Ports { .. } | Self::Panicked(_) => 1,
            Self::Interrupted(signal) => u8::try_from(128 + signal).unwrap_or(1),
        }
    }
}

/// What every node of an in-process run did.
#[derive(Debug)]
pub struct GraphSummary {
    /// The sim's summary (its final status among it).
    pub sim: fracsim_sim::Summary,
    /// The road's, when the model has a road.
    pub road: Option<RoadSummary>,
    /// The controller's, when the scenario has one.
    pub controller: Option<ControllerSummary>,
    /// The recording's.
    pub recording: RecordingSummary,
}

/// `scenario` as it runs in-process: its transports replaced by crossbeam alone. Refuses a
/// scenario whose graph has the live view (it serves Foxglove clients outside this process).
pub fn in_process_scenario(scenario: &Scenario) -> Result<Scenario, ScenarioError> {
    if scenario.nodes().contains(&NodeKind::Foxglove) {
        return Err(ScenarioError::invalid(
            "foxglove",
            "enabled",
            scenario.foxglove.enabled.map_or("unset (on in real time)".to_string(), |e| e.to_string()),
            "the live view does not run in-process: set foxglove.enabled = false, or run the \
             graph as separate processes (without --in-process)",
        ));
    }
    let mut s = scenario.clone();
    s.transport = TransportConfig { transports: vec![TransportKind::Crossbeam], ..s.transport };
    Ok(s)
}

/// The bus of `scenario`'s run: `[transport.crossbeam] capacity` per subscriber, delivering as
/// its iceoryx2 ports would (back-pressure up to `backpressure_timeout_ms` in lockstep).
pub fn bus_of(scenario: &Scenario) -> LocalBus {
    let bus = LocalBus::new(scenario.transport.crossbeam.capacity);
    match scenario.transport.iceoryx2.effective_delivery() {
        IoxDelivery::Backpressure => {
            bus.with_backpressure(Duration::from_millis(scenario.transport.iceoryx2.backpressure_timeout_ms))
        }
        IoxDelivery::OverwriteOldest => bus,
    }
}

/// What a node thread reports as it starts.
enum Started {
    /// Its ports are open.
    Ready,
    /// It stopped before that.
    Exited,
}

/// The in-process transports of node `name` on `bus`.
fn transports(node: &'static str, scenario: &Scenario, bus: &LocalBus) -> Result<Transports, GraphError> {
    Transports::open(node, &scenario.transport, Some(bus.clone()))
        .map_err(|source| GraphError::Ports { node, source })
}

/// Runs `scenario` (as [`in_process_scenario`] made it) in this process: the recorder, the
/// controller and the road start in that order, each once the one before has opened its ports,
/// as `run.sh` starts them; then the sim runs on the calling thread. Every node stops on the
/// sim's final status; a node that fails requests `shutdown`, which stops the others.
/// `on_final` is called as the sim's final status goes out.
pub fn run(
    scenario: &Scenario,
    shutdown: &Shutdown,
    on_final: impl FnOnce(&fracsim_sim::FinalStatus),
) -> Result<GraphSummary, GraphError> {
    let bus = &bus_of(scenario);
    let nodes = scenario.nodes();
    let (started_tx, started_rx) = crossbeam_channel::unbounded::<Started>();
    std::thread::scope(|scope| {
        let recorder = spawn(scope, "recorder", shutdown, &started_tx, move |ready| {
            let t = transports(NodeKind::Recorder.name(), scenario, bus)?;
            Ok(fracsim_recorder::run(scenario, &t, shutdown, |r| {
                tracing::info!(path = %r.path().display(), topics = ?r.topics(), "recording");
                ready();
            })?)
        });
        let mut started = wait_started(&started_rx, shutdown);
        let controller = (started && nodes.contains(&NodeKind::Controller)).then(|| {
            spawn(scope, "controller", shutdown, &started_tx, move |ready| {
                let t = transports(NodeKind::Controller.name(), scenario, bus)?;
                Ok(fracsim_controller::run(scenario, &t, shutdown, ready)?)
            })
        });
        started = started && (controller.is_none() || wait_started(&started_rx, shutdown));
        let road = (started && nodes.contains(&NodeKind::Road)).then(|| {
            spawn(scope, "road", shutdown, &started_tx, move |ready| {
                let t = transports(NodeKind::Road.name(), scenario, bus)?;
                Ok(fracsim_road::run(scenario, &t, shutdown, ready)?)
            })
        });
        started = started && (road.is_none() || wait_started(&started_rx, shutdown));
        let sim = if started {
            let t = transports(fracsim_sim::NODE_NAME, scenario, bus)?;
            let sim = fracsim_sim::run(scenario, &t, shutdown, || {}, |fin, _| on_final(fin));
            if sim.is_err() {
                shutdown.request();
            }
            // The others stop on the final status; one that has not within STOP_TIMEOUT_S
            // (it never got it) is stopped, as run.sh stops a node that outlives the sim.
            let deadline = Instant::now() + Duration::from_secs(STOP_TIMEOUT_S);
            let running = || {
                !recorder.is_finished()
                    || controller.as_ref().is_some_and(|h| !h.is_finished())
                    || road.as_ref().is_some_and(|h| !h.is_finished())
            };
            while running() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(10));
            }
            if running() {
                tracing::warn!(
                    "in-process: a node still running {STOP_TIMEOUT_S} s after the sim ended; stopping it"
                );
                shutdown.request();
            }
            Some(sim)
        } else {
            None
        };
        let recording = joined(recorder, "recorder");
        let controller = controller.map(|h| joined(h, "controller")).transpose();
        let road = road.map(|h| joined(h, "road")).transpose();
        // The first failure in start order is the cause; the others stopped on it.
        let recording = recording?;
        let controller = controller?;
        let road = road?;
        let sim = sim.ok_or(GraphError::Interrupted(shutdown.signal().unwrap_or(0)))??;
        Ok(GraphSummary { sim, road, controller, recording })
    })
}

/// Runs `body` on a thread of `scope` named `fracsim-<name>`; `body` is given the callback that
/// says its ports are open. If it fails, or panics, before or after, `shutdown` is requested.
fn spawn<'scope, 'env, T: Send + 'scope>(
    scope: &'scope std::thread::Scope<'scope, 'env>,
    name: &'static str,
    shutdown: &'env Shutdown,
    started: &Sender<Started>,
    body: impl FnOnce(&dyn Fn()) -> Result<T, GraphError> + Send + 'scope,
) -> ScopedJoinHandle<'scope, Result<T, GraphError>> {
    let started = started.clone();
    let thread = std::thread::Builder::new().name(format!("fracsim-{name}"));
    let spawned = thread.spawn_scoped(scope, move || {
        // Requests shutdown when dropped by a failure or a panic.
        let guard = StopOnDrop { shutdown, armed: true };
        let ready = || {
            let _ = started.send(Started::Ready);
        };
        let result = body(&ready);
        let _ = started.send(Started::Exited);
        let mut guard = guard;
        guard.armed = result.is_err();
        result
    });
    match spawned {
        Ok(handle) => handle,
        // The OS refused a thread: run nothing, and say so from the join.
        Err(e) => {
            tracing::error!("cannot start the {name} thread: {e}");
            shutdown.request();
            scope.spawn(move || Err(GraphError::Panicked(name)))
        }
    }
}

/// Requests shutdown when dropped armed (a node thread that failed or panicked).
struct StopOnDrop<'a> {
    shutdown: &'a Shutdown,
    armed: bool,
}

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        if self.armed {
            self.shutdown.request();
        }
    }
}

/// Waits until the node just spawned has opened its ports (true) or stopped first (false).
fn wait_started(started: &Receiver<Started>, shutdown: &Shutdown) -> bool {
    loop {
        match started.recv_timeout(Duration::from_millis(100)) {
            Ok(Started::Ready) => return !shutdown.requested(),
            Ok(Started::Exited) | Err(crossbeam_channel::RecvTimeoutError::Disconnected) => return false,
            Err(crossbeam_channel::RecvTimeoutError::Timeout) if shutdown.requested() => return false,
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => {}
        }
    }
}

fn joined<T>(
    handle: ScopedJoinHandle<'_, Result<T, GraphError>>,
    name: &'static str,
) -> Result<T, GraphError> {
    handle.join().unwrap_or(Err(GraphError::Panicked(name)))
}

/// Every node's check of the in-process scenario (what each node binary's `--check` does).
pub fn check(scenario: &Scenario) -> Result<(), String> {
    fracsim_sim::check(scenario).map_err(|e| format!("sim: {e}"))?;
    let nodes = scenario.nodes();
    if nodes.contains(&NodeKind::Road) {
        fracsim_road::check(scenario).map_err(|e| format!("road: {e}"))?;
    }
    if nodes.contains(&NodeKind::Controller) {
        fracsim_controller::check(scenario).map_err(|e| format!("controller: {e}"))?;
    }
    fracsim_recorder::check(scenario).map_err(|e| format!("recorder: {e}"))
}

/// Runs `launch`'s graph in this process, its log (every node's tracing) in `log_dir/run.err`
/// and the recorder's report in `log_dir/run.out`, then prints the summary; returns the exit
/// code.
pub fn launch(launch: &Launch, log_dir: &Path, shutdown: &Shutdown) -> u8 {
    let me = &launch.env.me;
    let nodes: Vec<&str> = launch.plan.start_order.iter().map(|n| n.name()).collect();
    eprintln!(
        "{me}: running {} in-process (fracsim-run: {} as threads; logs in {}), recording to {}",
        launch.plan.name,
        nodes.join(" "),
        log_dir.display(),
        launch.out.display()
    );
    log_to(&log_dir.join("run.err"));
    let result = run(&launch.scenario, shutdown, |fin| tracing::info!("fracsim-sim final: {fin}"));
    let mut reports = Vec::new();
    let (code, signal) = match result {
        Ok(summary) => {
            reports.push(summary.sim.report.clone());
            if let Some(road) = &summary.road {
                reports.push(road.report(launch.scenario.ticks()));
            }
            fracsim_sim::log_summary(&summary.sim);
            let _ = std::fs::write(log_dir.join("run.out"), summary.recording.to_string());
            match summary.sim.final_status {
                fracsim_sim::FinalStatus::Finished { .. } => (0, None),
                fracsim_sim::FinalStatus::Stopped { signal: Some(s), .. } if shutdown.requested() => {
                    (0, Some(s))
                }
                fin => {
                    eprintln!("{me}: sim: {fin}");
                    (1, None)
                }
            }
        }
        Err(e) => {
            tracing::error!("{e}");
            eprintln!("{me}: the in-process graph failed: {e}");
            if e.exit_code() == 2 {
                return 2;
            }
            (1, shutdown.signal().filter(|_| shutdown.requested()))
        }
    };
    crate::launcher::finish(launch, log_dir, code, signal, &crate::report::sources_of(&reports))
}

/// Sends this process's tracing (every node thread's) to `path` instead of the terminal.
fn log_to(path: &Path) {
    let Ok(file) = std::fs::File::create(path) else { return };
    fracsim_transport::log::init_tracing_to(std::sync::Mutex::new(file), false);
}
