//! The live view from tests: the `fracsim-foxglove` node started by hand (for a run launched with
//! `--external foxglove`), and the independent JavaScript client of tests/js/ run with node.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

use crate::graph::{repo_root, GraphRun};

/// The JavaScript test clients and their `node_modules/` (filled by launch-scripts/test.sh from
/// tests/js/package-lock.json).
pub fn js_dir() -> PathBuf {
    repo_root().join("tests/js")
}

/// `node tests/js/<script>`; panics, saying how to install them, when the npm packages are missing.
pub fn node_script(script: &str, needed_for: &str) -> Command {
    let modules = js_dir().join("node_modules");
    assert!(
        modules.join("@foxglove/ws-protocol").is_dir(),
        "{needed_for} needs the npm packages of tests/js/package.json: {} is missing. Run \
         ./launch-scripts/test.sh (it installs them), or `npm ci --prefix tests/js`",
        modules.display()
    );
    let mut c = Command::new("node");
    c.arg(js_dir().join(script)).stdin(Stdio::null());
    c
}

/// A child process whose stdout lines are collected as they come.
pub struct LineChild {
    /// The process.
    pub child: Child,
    lines: Arc<Mutex<Vec<String>>>,
    reader: Option<JoinHandle<()>>,
    what: String,
}

impl LineChild {
    /// Spawns `command` with stdout piped (stderr to `stderr_to`).
    pub fn spawn(mut command: Command, what: &str, stderr_to: &std::path::Path) -> Result<Self> {
        let err =
            std::fs::File::create(stderr_to).with_context(|| format!("creating {}", stderr_to.display()))?;
        let mut child =
            command.stdout(Stdio::piped()).stderr(err).spawn().with_context(|| format!("spawning {what}"))?;
        let stdout = child.stdout.take().context("stdout")?;
        let lines = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&lines);
        let reader = std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                sink.lock().unwrap_or_else(PoisonError::into_inner).push(line);
            }
        });
        Ok(Self { child, lines, reader: Some(reader), what: what.to_string() })
    }

    /// The stdout lines so far.
    pub fn lines(&self) -> Vec<String> {
        self.lines.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    /// Waits at most `limit` for a line starting with `prefix`; returns it.
    pub fn wait_for_line(&mut self, prefix: &str, limit: Duration) -> Result<String> {
        let end = Instant::now() + limit;
        loop {
            if let Some(l) = self.lines().into_iter().find(|l| l.starts_with(prefix)) {
                return Ok(l);
            }
            if let Some(status) = self.child.try_wait()? {
                bail!("{} exited ({status}) before printing `{prefix}`: {:?}", self.what, self.lines());
            }
            if Instant::now() >= end {
                bail!("{} printed no `{prefix}` within {limit:?}: {:?}", self.what, self.lines());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits at most `limit` for the process to exit; kills it past that. Returns whether it
    /// exited 0 and its whole stdout.
    pub fn wait(mut self, limit: Duration) -> Result<(bool, Vec<String>)> {
        let end = Instant::now() + limit;
        let status = loop {
            if let Some(status) = self.child.try_wait()? {
                break status;
            }
            if Instant::now() >= end {
                let _ = self.child.kill();
                let _ = self.child.wait();
                bail!("{} still running after {limit:?}: killed; stdout {:?}", self.what, self.lines());
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
        Ok((status.success(), self.lines()))
    }
}

impl Drop for LineChild {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Starts `fracsim-foxglove` for `run` (launched with `--external foxglove`) and waits for it to
/// listen; returns it with the URL it printed.
pub fn start_live_view(run: &GraphRun) -> Result<(LineChild, String)> {
    let mut node =
        LineChild::spawn(run.node_command("foxglove")?, "fracsim-foxglove", &run.dir.join("foxglove.err"))?;
    let said = node.wait_for_line("fracsim-foxglove: live view at ", Duration::from_secs(60))?;
    node.wait_for_line("fracsim-foxglove ready", Duration::from_secs(10))?;
    let url = said.trim_start_matches("fracsim-foxglove: live view at ").trim().to_string();
    Ok((node, url))
}

/// Starts tests/js/foxglove_live_client.js on `url` for `topics`, writing its result to `out`,
/// and waits until it has subscribed to every topic.
pub fn start_live_client(
    url: &str,
    out: &std::path::Path,
    topics: &[&str],
    err: &std::path::Path,
) -> Result<LineChild> {
    let mut c = node_script("foxglove_live_client.js", "the live-view test");
    c.arg(url).arg(out).args(topics);
    let mut client = LineChild::spawn(c, "the Foxglove protocol client", err)?;
    client.wait_for_line(&format!("subscribed {}", topics.len()), Duration::from_secs(60))?;
    Ok(client)
}

/// One row of the live view's summary table: (received, served, lost before) of `topic`.
pub fn summary_row(stdout: &[String], topic: &str) -> Option<(u64, u64, u64)> {
    stdout.iter().find_map(|l| {
        let mut cols = l.split_whitespace();
        if cols.next() != Some(topic) {
            return None;
        }
        let n: Vec<u64> = cols.filter_map(|c| c.parse().ok()).collect();
        // received, served, lost before (then decimated).
        (n.len() >= 3).then(|| (n[0], n[1], n[2]))
    })
}
