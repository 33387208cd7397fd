//! Running whole node graphs from tests: the `fracsim-*` binaries through
//! `launch-scripts/run.sh`, each run isolated by its own iceoryx2 namespace and file prefix,
//! its recording in its own temp directory.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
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
}

impl GraphRun {
    /// A run of `scenario` (a name in launch-scripts/scenarios) tagged `tag`, iceoryx2 only.
    pub fn new(tag: &str, scenario: &str) -> Result<Self> {
        let n = RUN_COUNTER.fetch_add(1, Ordering::Relaxed);
        let id = format!("fxg{}{tag}{n}", std::process::id());
        let dir = std::env::temp_dir().join(format!("fracsim-{id}"));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Self {
            recording: dir.join(format!("{tag}.mcap")),
            id,
            dir,
            scenario: scenario.to_string(),
            // The default iceoryx2 queue: in lockstep the sim is held back by the recorder
            // (back-pressure), so nothing is lost however fast it runs.
            sets: vec!["transport.transports=[\"iceoryx2\"]".to_string()],
            duration_s: None,
        })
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

    /// The launcher command for this run.
    pub fn command(&self) -> Command {
        let mut c = Command::new(repo_root().join("launch-scripts/run.sh"));
        c.arg(&self.scenario).arg("--out").arg(&self.recording);
        for kv in &self.sets {
            c.arg("--set").arg(kv);
        }
        if let Some(d) = self.duration_s {
            c.arg("--duration").arg(d.to_string());
        }
        c.env("FRACSIM_BIN_DIR", bin_dir())
            .env("FRACSIM_NAMESPACE", &self.id)
            .env("FRACSIM_IOX_PREFIX", format!("{}_", self.id))
            .env("FRACSIM_READY_TIMEOUT_S", "30")
            .stdin(Stdio::null());
        c
    }

    /// Runs the launcher to the end; fails (with its output) if it exits non-zero.
    pub fn run(&self) -> Result<Output> {
        node_binary("plot")?;
        let out = self.command().output().context("running launch-scripts/run.sh")?;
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

    /// Starts the launcher in the background (stdout and stderr piped).
    pub fn spawn(&self) -> Result<Child> {
        node_binary("plot")?;
        self.command().stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().context("spawning run.sh")
    }

    /// Processes whose command line mentions this run's id (its nodes), other than this one.
    pub fn processes_left(&self) -> Vec<String> {
        processes_mentioning(&self.id)
    }
}

impl Drop for GraphRun {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Command lines (of processes other than this one) containing `needle`, from /proc.
pub fn processes_mentioning(needle: &str) -> Vec<String> {
    let me = std::process::id().to_string();
    let Ok(entries) = std::fs::read_dir("/proc") else { return Vec::new() };
    entries
        .flatten()
        .filter(|e| e.file_name().to_str().is_some_and(|n| n.bytes().all(|b| b.is_ascii_digit()) && n != me))
        .filter_map(|e| std::fs::read(e.path().join("cmdline")).ok())
        .map(|raw| String::from_utf8_lossy(&raw).replace('\0', " "))
        .filter(|cmd| cmd.contains(needle))
        .collect()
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
