//! Running whole node graphs from tests: the `fracsim-*` binaries through
//! `launch-scripts/run.sh`, each run isolated by its own iceoryx2 namespace and file prefix,
//! its recording in its own temp directory.

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

/// The repository root (this crate lives in `<repo>/tests`).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Where the `fracsim-*` binaries are: next to the test executable's directory
/// (`target/<profile>/deps/<test>` → `target/<profile>`), the directory `cargo build` of the
/// same profile writes binaries to. `launch-scripts/test.sh` builds them before the tests.
pub fn bin_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().and_then(Path::parent).map(Path::to_path_buf))
        .unwrap_or_else(|| repo_root().join("target/debug"))
}

/// Path of `fracsim-<name>`; fails with a hint when it has not been built.
pub fn node_binary(name: &str) -> Result<PathBuf> {
    let p = bin_dir().join(format!("fracsim-{name}"));
    if !p.is_file() {
        bail!("{} not built: run launch-scripts/test.sh (it builds the binaries first)", p.display());
    }
    Ok(p)
}

static RUN_COUNTER: AtomicU32 = AtomicU32::new(0);

/// The Python of the tests' independent tools (mcap, mcap_ros2, rosbags, Cyclone DDS, the link
/// emulator), with its reason for being needed in the panic when it is missing:
/// `$FRACSIM_PYTHON` (test.sh sets it to the `.venv/` it fills from
/// tests/python/requirements.txt), else `<repo>/.venv/bin/python`.
pub fn python(needed_for: &str) -> PathBuf {
    let path = std::env::var_os("FRACSIM_PYTHON")
        .map_or_else(|| repo_root().join(".venv/bin/python"), PathBuf::from);
    assert!(
        path.exists(),
        "{needed_for} needs Python with tests/python/requirements.txt: {} does not exist. Run \
         ./launch-scripts/test.sh (it makes .venv/), or `python3 -m venv .venv && .venv/bin/pip install \
         -r tests/python/requirements.txt` at the repository root, or set FRACSIM_PYTHON",
        path.display()
    );
    path
}

/// Cyclone on loopback only (DESIGN §8): without this it wants a multicast-capable interface.
pub const CYCLONE_LOOPBACK_URI: &str = "<CycloneDDS><Domain id=\"any\"><General><Interfaces>\
<NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>\
<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>\
<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";

/// Default [`GraphRun::timeout`] (s): far above the longest graph test (a 12 s real-time run
/// plus start-up and the summary).
pub const DEFAULT_RUN_TIMEOUT_S: u64 = 120;

/// One isolated graph run: a unique id (namespace and iceoryx2 file prefix) and a temp dir.
#[derive(Debug, Clone)]
pub struct GraphRun {
    /// Unique per process and run; also the iceoryx2 namespace.
    pub id: String,
    /// Temp directory holding the recording.
    pub dir: PathBuf,
    /// The recording path passed as `--out`.
    pub recording: PathBuf,
    /// Scenario name or path.
    pub scenario: String,
    /// `--set` overrides (besides the isolation ones).
    pub sets: Vec<String>,
    /// `--duration`.
    pub duration_s: Option<f64>,
    /// Nodes the launcher leaves to the test (`--external NODE`).
    pub external: Vec<String>,
    /// Longest wait for the launcher to finish before the graph is killed.
    pub timeout: Duration,
    /// Whether the launcher gets this run's namespace and iceoryx2 file prefix (the default);
    /// without, run.sh chooses the namespace and the default prefix is used, as for a user.
    pub isolated: bool,
    /// Environment variables the launcher gets besides (e.g. `ROS_DOMAIN_ID`).
    pub env: Vec<(String, String)>,
    /// The network namespace the launcher runs in (`ip netns exec`), if not this process's.
    pub netns: Option<String>,
    /// Whether the launcher runs the graph in one process (`--in-process`).
    pub in_process: bool,
}

impl GraphRun {
    /// A run of `scenario` (a name in launch-scripts/scenarios) tagged `tag`, iceoryx2 only.
    pub fn new(tag: &str, scenario: &str) -> Result<Self> {
        let n = RUN_COUNTER.fetch_add(1, Ordering::Relaxed);
        let id = format!("fxg{}{tag}{n}", std::process::id()).replace('-', "_");
        let dir = std::env::temp_dir().join(format!("fracsim-{id}"));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Self {
            recording: dir.join(format!("{tag}.mcap")),
            id,
            dir,
            scenario: scenario.to_string(),
            // The default iceoryx2 queue: in lockstep the sim is held back by the recorder
            // (back-pressure), so nothing is lost however fast it runs.
            // The live view of a real-time run on any free port: tests run side by side.
            // A real-time run that misses its deadlines goes on, flagged (`sim.overload =
            // "count"`): the tests share two CPUs, and a 2 s run beside them overran 21 of
            // its ticks, past the default budget of 1 % that ends a user's run. What the
            // tests assert holds under any stall; the budget itself is graph_overload's.
            sets: vec![
                "transport.transports=[\"iceoryx2\"]".to_string(),
                "foxglove.port=0".to_string(),
                "sim.overload=\"count\"".to_string(),
            ],
            duration_s: None,
            external: Vec::new(),
            timeout: Duration::from_secs(DEFAULT_RUN_TIMEOUT_S),
            isolated: true,
            env: Vec::new(),
            netns: None,
            in_process: false,
        })
    }

    /// Sets an environment variable of the launcher.
    pub fn env(mut self, key: &str, value: &str) -> Self {
        self.env.push((key.to_string(), value.to_string()));
        self
    }

    /// Runs with the launcher's defaults: no namespace and no iceoryx2 file prefix from the test.
    pub fn launcher_isolation(mut self) -> Self {
        self.isolated = false;
        self
    }

    /// Runs the launcher (and so every node it starts) in network namespace `ns`: a host of
    /// [`crate::two_hosts::TwoHosts`].
    pub fn on_host(mut self, ns: &str) -> Self {
        self.netns = Some(ns.to_string());
        self
    }

    /// Runs the graph as threads of one process (`run.sh --in-process`, `fracsim-run`).
    pub fn in_process(mut self) -> Self {
        self.in_process = true;
        self
    }

    /// Adds an override.
    pub fn set(mut self, kv: &str) -> Self {
        self.sets.push(kv.to_string());
        self
    }

    /// Sets the duration.
    pub fn duration(mut self, s: f64) -> Self {
        self.duration_s = Some(s);
        self
    }

    /// Leaves `node` (road or controller) to the test: the launcher does not start it
    /// (`--external`); start it with [`GraphRun::node_command`].
    pub fn external(mut self, node: &str) -> Self {
        self.external.push(node.to_string());
        self
    }

    /// The command line of node `name` (`fracsim-<name>`) as the launcher would start it for
    /// this run — same scenario, overrides, isolation, duration and recording path — for a node
    /// the test starts (and restarts) by hand. Not a child of the launcher: it does not die with
    /// it, so the test must stop it.
    pub fn node_command(&self, name: &str) -> Result<Command> {
        let scenario = if Path::new(&self.scenario).is_file() {
            PathBuf::from(&self.scenario)
        } else {
            repo_root().join("launch-scripts/scenarios").join(format!("{}.toml", self.scenario))
        };
        let mut c = Command::new(node_binary(name)?);
        c.arg("--scenario").arg(scenario).arg("--out").arg(&self.recording);
        for kv in self.isolation_sets().iter().chain(&self.sets) {
            c.arg("--set").arg(kv);
        }
        if let Some(d) = self.duration_s {
            c.arg("--duration").arg(d.to_string());
        }
        c.env_remove("FRACSIM_SUPERVISOR_PID").stdin(Stdio::null());
        Ok(c)
    }

    /// The `transport.*` overrides of this run as every node gets them (its isolation and the
    /// test's own), for a tool that takes only those (`fracsim-replay --set`).
    pub fn transport_sets(&self) -> Vec<String> {
        self.isolation_sets()
            .into_iter()
            .chain(self.sets.iter().filter(|kv| kv.starts_with("transport.")).cloned())
            .collect()
    }

    /// The overrides the launcher derives from the run's environment (namespace, file prefix).
    fn isolation_sets(&self) -> [String; 2] {
        [
            format!("transport.namespace=\"{}\"", self.id),
            format!("transport.iceoryx2.file_prefix=\"{}_\"", self.id),
        ]
    }

    /// Pid of the running `fracsim-<node>` of this run (not its `--check`), if there is one.
    pub fn node_pid(&self, node: &str) -> Option<u32> {
        let binary = format!("fracsim-{node} ");
        // run.sh first runs every node with `--check` (briefly): that one is not the node.
        pids_mentioning(&self.id)
            .into_iter()
            .find(|(_, cmd)| cmd.contains(&binary) && !cmd.contains(" --check"))
            .map(|(pid, _)| pid)
    }

    /// Sets how long [`GraphRun::run`] (and [`GraphProcess::wait_with_output`]) wait for the
    /// launcher before killing the graph ([`DEFAULT_RUN_TIMEOUT_S`] unless set).
    pub fn timeout(mut self, limit: Duration) -> Self {
        self.timeout = limit;
        self
    }

    /// The launcher command for this run (in its network namespace, if it has one).
    pub fn command(&self) -> Command {
        let mut c = match &self.netns {
            Some(ns) => {
                let mut c = Command::new("ip");
                c.args(["netns", "exec", ns]).arg(repo_root().join("launch-scripts/run.sh"));
                c
            }
            None => Command::new(repo_root().join("launch-scripts/run.sh")),
        };
        c.arg(&self.scenario).arg("--out").arg(&self.recording);
        for kv in &self.sets {
            c.arg("--set").arg(kv);
        }
        if let Some(d) = self.duration_s {
            c.arg("--duration").arg(d.to_string());
        }
        for node in &self.external {
            c.arg("--external").arg(node);
        }
        if self.in_process {
            c.arg("--in-process");
        }
        if self.isolated {
            c.env("FRACSIM_NAMESPACE", &self.id).env("FRACSIM_IOX_PREFIX", format!("{}_", self.id));
        } else {
            c.env_remove("FRACSIM_NAMESPACE").env_remove("FRACSIM_IOX_PREFIX");
        }
        for (k, v) in &self.env {
            c.env(k, v);
        }
        c.env("FRACSIM_BIN_DIR", bin_dir())
            .env("FRACSIM_READY_TIMEOUT_S", "30")
            .env("FRACSIM_LOG_DIR", self.dir.join("logs"))
            .stdin(Stdio::null());
        c
    }

    /// Runs the launcher to the end; fails (with its output) if it exits non-zero or does not
    /// finish within [`GraphRun::timeout`] (then the whole graph is killed first and the error
    /// shows the output so far).
    pub fn run(&self) -> Result<Output> {
        let graph = self.spawn()?;
        let out = graph.wait_with_output()?;
        if !out.status.success() {
            bail!(
                "run.sh {} failed ({}):\n{}\n{}",
                self.scenario,
                out.status,
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        Ok(out)
    }

    /// Starts the launcher in the background in its own process group, its stdout and stderr
    /// collected by the returned [`GraphProcess`], which kills the whole graph when dropped.
    pub fn spawn(&self) -> Result<GraphProcess> {
        node_binary("plot")?;
        let child = self
            .command()
            .process_group(0)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .context("spawning run.sh")?;
        Ok(GraphProcess::new(child, &self.id, &self.scenario, self.timeout))
    }

    /// Processes whose command line mentions this run's id (its nodes), other than this one.
    pub fn processes_left(&self) -> Vec<String> {
        processes_mentioning(&self.id)
    }
}

impl Drop for GraphRun {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
        // iceoryx2 leaves the run's file-prefix management file (`<prefix>…global_mgmt`, 16 B)
        // in /dev/shm after its last node is gone; remove what the run's prefix left once none
        // of its processes is alive.
        if self.processes_left().is_empty() {
            fracsim_transport::iox::remove_prefix_files(&format!("{}_", self.id));
        }
    }
}

/// How long [`GraphProcess::kill_graph`] gives the graph to stop after SIGTERM (the launcher
/// stops its nodes in order) before it SIGKILLs what is left.
pub const STOP_GRACE_MS: u64 = 3000;
/// Longest wait for the output readers once the launcher has exited (they end at end of file;
/// a process that kept the pipes open must not hang the test).
const READER_JOIN_MS: u64 = 2000;
/// Poll period of the waits below.
const POLL_MS: u64 = 20;

/// Bytes read so far from one of the launcher's pipes.
type Collected = Arc<Mutex<Vec<u8>>>;

/// A launcher started by [`GraphRun::spawn`], in its own process group, with its stdout and
/// stderr collected as they come. Dropping it (a test that returns, fails or panics) kills the
/// whole graph: see [`GraphProcess::kill_graph`].
#[derive(Debug)]
pub struct GraphProcess {
    child: Child,
    run_id: String,
    scenario: String,
    timeout: Duration,
    stdout: Collected,
    stderr: Collected,
    readers: Vec<JoinHandle<()>>,
    exited: Option<ExitStatus>,
}

/// Reads `pipe` to its end into a shared buffer on a thread of its own.
fn collect<P: Read + Send + 'static>(pipe: Option<P>, readers: &mut Vec<JoinHandle<()>>) -> Collected {
    let buf = Collected::default();
    if let Some(mut pipe) = pipe {
        let sink = Arc::clone(&buf);
        readers.push(std::thread::spawn(move || {
            let mut chunk = [0u8; 4096];
            while let Ok(n @ 1..) = pipe.read(&mut chunk) {
                sink.lock().unwrap_or_else(PoisonError::into_inner).extend_from_slice(&chunk[..n]);
            }
        }));
    }
    buf
}

fn text(buf: &Collected) -> String {
    String::from_utf8_lossy(&buf.lock().unwrap_or_else(PoisonError::into_inner)).into_owned()
}

impl GraphProcess {
    fn new(mut child: Child, run_id: &str, scenario: &str, timeout: Duration) -> Self {
        let mut readers = Vec::new();
        let stdout = collect(child.stdout.take(), &mut readers);
        let stderr = collect(child.stderr.take(), &mut readers);
        Self {
            child,
            run_id: run_id.to_string(),
            scenario: scenario.to_string(),
            timeout,
            stdout,
            stderr,
            readers,
            exited: None,
        }
    }

    /// The launcher's pid (also the id of its process group).
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// The launcher's stdout and stderr so far.
    pub fn output_so_far(&self) -> (String, String) {
        (text(&self.stdout), text(&self.stderr))
    }

    /// The launcher's exit status if it has exited (reaps it).
    fn poll_exit(&mut self) -> Option<ExitStatus> {
        if self.exited.is_none() {
            self.exited = self.child.try_wait().ok().flatten();
        }
        self.exited
    }

    /// Waits at most `limit` for the launcher to exit; `None` if it still runs.
    pub fn wait_timeout(&mut self, limit: Duration) -> Option<ExitStatus> {
        let start = Instant::now();
        loop {
            if let Some(status) = self.poll_exit() {
                return Some(status);
            }
            if start.elapsed() >= limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(POLL_MS));
        }
    }

    /// Waits for the launcher to exit, at most the run's [`GraphRun::timeout`]; past it the
    /// graph is killed and the error shows the output so far.
    pub fn wait(&mut self) -> Result<ExitStatus> {
        if let Some(status) = self.wait_timeout(self.timeout) {
            return Ok(status);
        }
        self.kill_graph();
        let (out, err) = self.output_so_far();
        bail!(
            "run.sh {} still running after {:?}: killed the graph; output so far:\n{out}\n{err}",
            self.scenario,
            self.timeout
        )
    }

    /// [`GraphProcess::wait`], then the launcher's whole output.
    pub fn wait_with_output(mut self) -> Result<Output> {
        let status = self.wait()?;
        let end = Instant::now() + Duration::from_millis(READER_JOIN_MS);
        while self.readers.iter().any(|r| !r.is_finished()) && Instant::now() < end {
            std::thread::sleep(Duration::from_millis(POLL_MS));
        }
        let take = |buf: &Collected| std::mem::take(&mut *buf.lock().unwrap_or_else(PoisonError::into_inner));
        Ok(Output { status, stdout: take(&self.stdout), stderr: take(&self.stderr) })
    }

    /// Stops the graph and everything it started: SIGTERM to the launcher's process group (the
    /// launcher then stops its nodes in order); after [`STOP_GRACE_MS`], SIGKILL to the group,
    /// to the launcher's descendants and to every process whose command line names the run id.
    /// The launcher runs its nodes under `set -m`, each in a process group of its own, so the
    /// group signal alone would leave them running once the launcher is killed. Reaps the
    /// launcher. Idempotent.
    pub fn kill_graph(&mut self) {
        let group = self.child.id();
        if self.poll_exit().is_none() {
            let _ = send_signal_to_group(group, "TERM");
        } else {
            // The launcher is gone; anything of the run still alive is an orphan.
            for (pid, _) in pids_mentioning(&self.run_id) {
                let _ = send_signal(pid, "TERM");
            }
        }
        let end = Instant::now() + Duration::from_millis(STOP_GRACE_MS);
        while (self.poll_exit().is_none() || !pids_mentioning(&self.run_id).is_empty())
            && Instant::now() < end
        {
            std::thread::sleep(Duration::from_millis(POLL_MS));
        }
        let mut left: Vec<u32> = pids_mentioning(&self.run_id).into_iter().map(|(pid, _)| pid).collect();
        if self.poll_exit().is_none() {
            left.extend(descendants(group));
            let _ = send_signal_to_group(group, "KILL");
        }
        for pid in left {
            let _ = send_signal(pid, "KILL");
        }
        if self.exited.is_none() {
            self.exited = self.child.wait().ok();
        }
    }
}

impl Drop for GraphProcess {
    fn drop(&mut self) {
        self.kill_graph();
    }
}

/// Pids of the processes (other than this one) whose command line contains `needle`, with
/// their command lines, from /proc.
pub fn pids_mentioning(needle: &str) -> Vec<(u32, String)> {
    let me = std::process::id();
    proc_pids()
        .into_iter()
        .filter(|&pid| pid != me)
        .filter_map(|pid| {
            let raw = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
            let cmd = String::from_utf8_lossy(&raw).replace('\0', " ");
            cmd.contains(needle).then_some((pid, cmd))
        })
        .collect()
}

/// Every pid in /proc.
fn proc_pids() -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else { return Vec::new() };
    entries.flatten().filter_map(|e| e.file_name().to_str().and_then(|n| n.parse().ok())).collect()
}

/// The parent pid of `pid`, from /proc/<pid>/stat (the field after the parenthesised name).
fn parent_of(pid: u32) -> Option<u32> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after_name = &stat[stat.rfind(')')? + 1..];
    after_name.split_whitespace().nth(1)?.parse().ok()
}

/// Every descendant of `root` (children, their children, ...), from /proc.
pub fn descendants(root: u32) -> Vec<u32> {
    let parents: Vec<(u32, u32)> = proc_pids().into_iter().filter_map(|p| Some((p, parent_of(p)?))).collect();
    let mut found = vec![root];
    let mut i = 0;
    while i < found.len() {
        let parent = found[i];
        found.extend(
            parents
                .iter()
                .filter(|&&(p, pp)| pp == parent && !found.contains(&p))
                .map(|&(p, _)| p)
                .collect::<Vec<_>>(),
        );
        i += 1;
    }
    found.remove(0);
    found
}

/// Sends `signal` (e.g. "TERM") to every process of the process group `group` with kill(1).
pub fn send_signal_to_group(group: u32, signal: &str) -> Result<()> {
    let st = Command::new("kill").arg(format!("-{signal}")).arg("--").arg(format!("-{group}")).status()?;
    if !st.success() {
        bail!("kill -{signal} -- -{group} failed");
    }
    Ok(())
}

/// Command lines (of processes other than this one) containing `needle`, from /proc.
pub fn processes_mentioning(needle: &str) -> Vec<String> {
    pids_mentioning(needle).into_iter().map(|(_, cmd)| cmd).collect()
}

/// Sends `signal` (e.g. "TERM") to `pid` with kill(1).
pub fn send_signal(pid: u32, signal: &str) -> Result<()> {
    let st = Command::new("kill").arg(format!("-{signal}")).arg(pid.to_string()).status()?;
    if !st.success() {
        bail!("kill -{signal} {pid} failed");
    }
    Ok(())
}

/// Polls `cond` every 20 ms until it holds or `limit` passes; returns whether it held.
pub fn wait_until(limit: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    cond()
}

/// The time at which a continuous f crosses `level` on [lo, hi] (f(lo) < level ≤ f(hi)),
/// by bisection to 1e-12 s.
pub fn bisect(f: impl Fn(f64) -> f64, level: f64, mut lo: f64, mut hi: f64) -> f64 {
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Start lateness p99 (µs) below which a real-time run counts as having kept time: one 1 kHz
/// tick. Above it the VM stalled the sim (measured 2026-12-19: p99 13–18 ms, max 33 ms at 40 %
/// CPU steal), and quality figures — own samples applied, /clock samples kept — are for the
/// benchmark (`bench.sh realtime`), not for a test: the tests then check only what holds under
/// any stall (nothing from the future, every late or lost sample counted).
pub const KEPT_TIME_P99_US: f64 = 1000.0;

/// Whether a real-time run kept time, by its sim's last status; says so on stderr when not.
pub fn kept_time(last: &fracsim_msgs::SimStatus) -> bool {
    let kept = last.lateness_p99_us < KEPT_TIME_P99_US;
    if !kept {
        eprintln!(
            "the VM stalled this run (sim lateness p99 {:.0} µs, max {:.0} µs, {} overruns): quality \
             figures not asserted, accounting still checked",
            last.lateness_p99_us, last.lateness_max_us, last.overruns
        );
    }
    kept
}
