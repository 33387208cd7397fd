//! The node processes of one run, supervised: started in order, each once the one before has
//! said it is ready; watched until the sim's final status; stopped in order (SIGTERM, then
//! SIGKILL after the stop timeout) so the recording is finalised. Readiness and the final
//! status come through each node's stdout pipe ([`crate::protocol`]); every line also goes to
//! the node's log. A node that exits before the sim's final status, whatever its exit code,
//! stops the whole graph; so does a sim that dies without one, at once.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};
use fracsim_scenario::NodeKind;
use fracsim_transport::cli::SUPERVISOR_PID_ENV;
use fracsim_transport::shutdown::Shutdown;
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

use crate::exit::Ended;
use crate::launch::Launch;
use crate::protocol::{self, NodeLine};

/// How often the supervisor looks at its nodes (ms).
pub const POLL_MS: u64 = 10;
/// How long after the sim's exit its stdout may still be read (its final line) (ms).
pub const FINAL_LINE_GRACE_MS: u64 = 500;

/// A line read from a node's stdout.
#[derive(Debug)]
struct Heard {
    node: NodeKind,
    line: Option<NodeLine>,
}

/// One node process.
#[derive(Debug)]
pub struct NodeProcess {
    /// Which node.
    pub kind: NodeKind,
    child: Child,
    /// How it ended, once it has.
    pub ended: Option<Ended>,
    /// Its stdout has ended.
    stdout_closed: bool,
}

impl NodeProcess {
    /// Whether it still runs (reaps it when it has exited).
    pub fn alive(&mut self) -> bool {
        if self.ended.is_none() {
            if let Ok(Some(status)) = self.child.try_wait() {
                self.ended = Some(Ended::of(status));
            }
        }
        self.ended.is_none()
    }

    /// Its pid.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    fn signal(&self, signal: Signal) {
        if let Ok(pid) = i32::try_from(self.child.id()) {
            let _ = kill(Pid::from_raw(pid), signal);
        }
    }
}

/// What the supervision of a run saw.
#[derive(Debug, Default)]
pub struct Seen {
    /// The sim's final status text, if it sent one.
    pub final_text: Option<String>,
    /// The live view's address.
    pub live_view: Option<String>,
    /// Each node's report line (JSON).
    pub reports: BTreeMap<&'static str, String>,
}

/// The supervised nodes of one run.
pub struct Graph<'a> {
    launch: &'a Launch,
    log_dir: PathBuf,
    nodes: Vec<NodeProcess>,
    heard_tx: Sender<Heard>,
    heard: Receiver<Heard>,
    /// What was heard so far.
    pub seen: Seen,
}

/// How starting the graph went.
#[derive(Debug, PartialEq, Eq)]
pub enum Started {
    /// Every node said it is ready.
    All,
    /// This node exited, or did not get ready in time, first.
    Failed(NodeKind),
    /// A signal came first.
    Interrupted,
}

/// How the run went, once the graph stopped.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The sim ended (with or without a final status).
    SimEnded,
    /// This node exited before the sim's final status.
    Died(NodeKind),
    /// A signal to the launcher stopped it.
    Interrupted,
}

impl<'a> Graph<'a> {
    /// A graph of `launch`'s nodes, their logs in `log_dir` (nothing started yet).
    pub fn new(launch: &'a Launch, log_dir: &Path) -> Self {
        let (heard_tx, heard) = crossbeam_channel::unbounded();
        Self {
            launch,
            log_dir: log_dir.to_path_buf(),
            nodes: Vec::new(),
            heard_tx,
            heard,
            seen: Seen::default(),
        }
    }

    fn me(&self) -> &str {
        &self.launch.env.me
    }

    /// The node process of `kind`, if started.
    pub fn node(&mut self, kind: NodeKind) -> Option<&mut NodeProcess> {
        self.nodes.iter_mut().find(|n| n.kind == kind)
    }

    /// The nodes started, in start order.
    pub fn nodes(&mut self) -> &mut [NodeProcess] {
        &mut self.nodes
    }

    /// Starts `kind`: its stdout read line by line into its log and the supervisor's channel,
    /// its stderr into its log, in a process group of its own (a terminal's Ctrl-C reaches the
    /// launcher only, which stops the nodes in order), told to die with the launcher.
    fn spawn(&mut self, kind: NodeKind) -> Result<(), String> {
        let name = kind.name();
        let err_log = File::create(self.log_dir.join(format!("{name}.err")))
            .map_err(|e| format!("cannot create {}/{name}.err: {e}", self.log_dir.display()))?;
        let mut out_log = File::create(self.log_dir.join(format!("{name}.out")))
            .map_err(|e| format!("cannot create {}/{name}.out: {e}", self.log_dir.display()))?;
        let mut child = Command::new(self.launch.binary(kind))
            .args(self.launch.node_args())
            .env(SUPERVISOR_PID_ENV, std::process::id().to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(err_log))
            .process_group(0)
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", self.launch.binary(kind).display()))?;
        if let Some(stdout) = child.stdout.take() {
            let tx = self.heard_tx.clone();
            std::thread::Builder::new()
                .name(format!("{name}-stdout"))
                .spawn(move || {
                    for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                        let _ = writeln!(out_log, "{line}");
                        let _ = tx.send(Heard { node: kind, line: Some(protocol::parse(kind, &line)) });
                    }
                    let _ = tx.send(Heard { node: kind, line: None });
                })
                .map_err(|e| format!("cannot read {name}'s output: {e}"))?;
        }
        self.nodes.push(NodeProcess { kind, child, ended: None, stdout_closed: false });
        Ok(())
    }

    /// Takes what the nodes said so far; returns whether `ready` said it is ready.
    fn listen(&mut self, wait: Duration, ready: Option<NodeKind>) -> bool {
        let mut got_ready = false;
        let mut timeout = wait;
        while let Ok(h) = self.heard.recv_timeout(timeout) {
            timeout = Duration::ZERO;
            match h.line {
                Some(NodeLine::Ready) => got_ready |= Some(h.node) == ready,
                Some(NodeLine::Final(text)) => {
                    self.seen.final_text.get_or_insert(text);
                }
                Some(NodeLine::LiveView(url)) => self.seen.live_view = Some(url),
                Some(NodeLine::Report(json)) => {
                    self.seen.reports.insert(h.node.name(), json);
                }
                Some(NodeLine::Other) => {}
                None => {
                    if let Some(n) = self.node(h.node) {
                        n.stdout_closed = true;
                    }
                }
            }
        }
        got_ready
    }

    /// Starts every supervised node in order, each once the one before is ready (at most the
    /// ready timeout each).
    pub fn start(&mut self, shutdown: &Shutdown) -> Started {
        let me = self.me().to_string();
        for kind in self.launch.supervised() {
            if let Err(e) = self.spawn(kind) {
                eprintln!("{me}: {e}");
                return Started::Failed(kind);
            }
            let began = Instant::now();
            loop {
                if self.listen(Duration::from_millis(POLL_MS), Some(kind)) {
                    break;
                }
                if shutdown.requested() {
                    return Started::Interrupted;
                }
                if !self.node(kind).is_some_and(NodeProcess::alive) {
                    return Started::Failed(kind);
                }
                if began.elapsed() >= self.launch.env.ready_timeout {
                    eprintln!(
                        "{me}: {} not ready after {}s",
                        kind.name(),
                        self.launch.env.ready_timeout.as_secs()
                    );
                    return Started::Failed(kind);
                }
            }
            let pid = self.node(kind).map_or(0, |n| n.pid());
            eprintln!("{me}: fracsim-{} ready (pid {pid})", kind.name());
            if kind == NodeKind::Foxglove {
                let url = self.seen.live_view.clone().unwrap_or_default();
                eprintln!(
                    "{me}: live view at {url} (Foxglove: Open connection → Foxglove WebSocket; layouts in launch-scripts/foxglove/)"
                );
            }
        }
        Started::All
    }

    /// Watches the graph until the sim ends, a node exits before the sim's final status, or a
    /// signal comes.
    pub fn watch(&mut self, shutdown: &Shutdown) -> Outcome {
        loop {
            self.listen(Duration::from_millis(POLL_MS), None);
            if shutdown.requested() {
                return Outcome::Interrupted;
            }
            let final_sent = self.seen.final_text.is_some();
            for n in &mut self.nodes {
                if !n.alive() {
                    if n.kind == NodeKind::Sim {
                        return Outcome::SimEnded;
                    }
                    if !final_sent {
                        return Outcome::Died(n.kind);
                    }
                }
            }
        }
    }

    /// After the sim's exit: reads the rest of its stdout (its final line comes just before its
    /// exit), at most [`FINAL_LINE_GRACE_MS`].
    pub fn read_sim_to_end(&mut self) {
        let until = Instant::now() + Duration::from_millis(FINAL_LINE_GRACE_MS);
        while Instant::now() < until && !self.node(NodeKind::Sim).is_none_or(|n| n.stdout_closed) {
            self.listen(Duration::from_millis(POLL_MS), None);
        }
        self.listen(Duration::ZERO, None);
    }

    /// Gives the nodes `limit` to exit by themselves (they stop on the sim's final status).
    pub fn let_finish(&mut self, limit: Duration) {
        let until = Instant::now() + limit;
        while Instant::now() < until && self.nodes.iter_mut().any(NodeProcess::alive) {
            self.listen(Duration::from_millis(POLL_MS), None);
        }
    }

    /// Stops `kind`: SIGTERM, then SIGKILL after the stop timeout.
    fn stop(&mut self, kind: NodeKind) {
        let (me, limit) = (self.me().to_string(), self.launch.env.stop_timeout);
        let Some(n) = self.node(kind) else { return };
        if !n.alive() {
            return;
        }
        n.signal(Signal::SIGTERM);
        let began = Instant::now();
        while began.elapsed() < limit {
            std::thread::sleep(Duration::from_millis(POLL_MS));
            let Some(n) = self.node(kind) else { return };
            if !n.alive() {
                return;
            }
        }
        eprintln!("{me}: {} did not stop within {}s of SIGTERM; killing it", kind.name(), limit.as_secs());
        if let Some(n) = self.node(kind) {
            n.signal(Signal::SIGKILL);
            if let Ok(status) = n.child.wait() {
                n.ended = Some(Ended::of(status));
            }
        }
    }

    /// Stops every node in the plan's stop order (sim, road, controller, live view, recorder:
    /// the recorder sees everything), each once the one before has exited, then reads what they
    /// said last.
    pub fn stop_all(&mut self) {
        for kind in self.launch.plan.stop_order() {
            self.stop(kind);
        }
        self.read_to_end();
    }

    /// Stops every node at once when the sim is gone without a final status: nothing else
    /// would tell them to stop, and there is no last sample to keep in order. They get
    /// [`fracsim_transport::shutdown::SIM_GONE_SIGNAL`], so the recorder does not wait for a
    /// final status; then each is waited for in stop order.
    pub fn stop_all_at_once(&mut self) {
        let gone = Signal::try_from(fracsim_transport::shutdown::SIM_GONE_SIGNAL).unwrap_or(Signal::SIGTERM);
        for kind in self.launch.plan.stop_order() {
            if let Some(n) = self.node(kind) {
                if n.alive() {
                    n.signal(gone);
                }
            }
        }
        self.stop_all();
    }

    /// Reads what the nodes still print, until each has closed its stdout (at most
    /// [`FINAL_LINE_GRACE_MS`]).
    fn read_to_end(&mut self) {
        let until = Instant::now() + Duration::from_millis(FINAL_LINE_GRACE_MS);
        while Instant::now() < until && self.nodes.iter().any(|n| !n.stdout_closed) {
            self.listen(Duration::from_millis(POLL_MS), None);
        }
    }

    /// Prints `kind`'s own error lines (`fracsim-<node>: ...`, what it prints as it fails),
    /// then the last lines of its stderr log, which may be DDS noise.
    pub fn show_log(&self, kind: NodeKind) {
        let me = self.me();
        let path = self.log_dir.join(format!("{}.err", kind.name()));
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let own = format!("fracsim-{}: ", kind.name());
        let said: Vec<&str> = text.lines().filter(|l| l.starts_with(&own)).collect();
        for line in said.iter().skip(said.len().saturating_sub(3)) {
            eprintln!("{me}: {} error: {line}", kind.name());
        }
        eprintln!("---- {} stderr (last lines; all in {}) ----", kind.name(), path.display());
        let lines: Vec<&str> = text.lines().collect();
        for line in lines.iter().skip(lines.len().saturating_sub(15)) {
            eprintln!("{line}");
        }
    }
}
