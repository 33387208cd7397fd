//! The soak: a closed loop in real time (quarter-car-active: sim, recorder, live view, and a
//! road and a controller left to the soak, `--external`) for an hour or more, while the soak
//! kills a road or a controller at random about once a minute and starts it again from the
//! launcher's join line, a Foxglove client connects to the live view and leaves, and the
//! recording rotates. Every node's memory and descriptors are sampled every
//! [`SAMPLE_EVERY_S`]; at the end the recording is read back ([`analysis`]): each restart's
//! pick-up, the inputs applied tick for tick against the holds the status counted, and what is
//! missing outside the restarts' gaps.

pub mod analysis;
pub mod procs;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context, Result};
use fracsim_dynamics::road::SplitMix64;
use serde::Serialize;

use self::analysis::{Accounting, Pickup, Restart};
use self::procs::ProcSample;

/// How often every node's memory and descriptors are sampled (s).
pub const SAMPLE_EVERY_S: u64 = 10;
/// How long a killed node stays away before it is started again (ms).
pub const AWAY_MS: u64 = 1000;
/// How long each live-view client stays connected (s).
pub const CLIENT_SECONDS: u64 = 5;
/// A process's first seconds are not held against it (it opens its sockets and threads).
pub const WARM_UP_S: u64 = 20;

/// What to soak.
#[derive(Debug, Clone)]
pub struct SoakOptions {
    /// Simulated (and wall) duration (s).
    pub duration_s: u64,
    /// Mean time between restarts (s); each interval is drawn from 0.5–1.5 times it.
    pub restart_every_s: u64,
    /// How often a live-view client connects (s).
    pub client_every_s: u64,
    /// The recording rotates every this many seconds of simulated time.
    pub rotate_s: u64,
    /// Seed of the restart draws.
    pub seed: u64,
    /// The repository (launch-scripts/run.sh, tests/js).
    pub repo: PathBuf,
    /// The fracsim-* binaries.
    pub bin_dir: PathBuf,
    /// The recording (a bag directory `<stem>/` once it rotates).
    pub out: PathBuf,
    /// Where the nodes' logs go.
    pub log_dir: PathBuf,
}

/// What the soak measured.
#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    /// The options' duration (s).
    pub duration_s: u64,
    /// Every restart, picked up.
    pub pickups: Vec<Pickup>,
    /// Restarts made (some may not show a pick-up if the run ended first).
    pub restarts: usize,
    /// Live-view clients that connected and left.
    pub clients: u32,
    /// Clients that ended on an error before they were made to leave.
    pub clients_failed: u32,
    /// The accounting against the recording.
    pub accounting: Accounting,
    /// Per process (`sim`, `recorder`, `foxglove`, `road#1`, ...), its samples.
    pub samples: BTreeMap<String, Vec<ProcSample>>,
    /// Per process, whether it stayed flat (memory, descriptors).
    pub flat: BTreeMap<String, bool>,
    /// The recording's files.
    pub files: Vec<PathBuf>,
}

impl SoakReport {
    /// Whether the soak held: every restart picked up, the accounting holds, nothing grew.
    pub fn holds(&self) -> bool {
        self.pickups.len() == self.restarts
            && self.clients_failed == 0
            && self.accounting.holds()
            && self.flat.values().all(|f| *f)
    }

    /// The report as markdown: the restarts and their pick-up, the accounting, the processes.
    pub fn markdown(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let a = &self.accounting;
        let ms: Vec<f64> = self.pickups.iter().map(|p| p.pickup_ms).collect();
        let max = ms.iter().copied().fold(0.0, f64::max);
        let mean = if ms.is_empty() { 0.0 } else { ms.iter().sum::<f64>() / ms.len() as f64 };
        let _ = writeln!(
            s,
            "soak of {} s: {} restarts, {} picked up (pick-up mean {mean:.0} ms, max {max:.0} ms), {} live-view clients ({} failed), {} recording files",
            self.duration_s,
            self.restarts,
            self.pickups.len(),
            self.clients,
            self.clients_failed,
            self.files.len()
        );
        let _ = writeln!(
            s,
            "accounting over {} ticks: {} states recorded; road held {} (status {}), command held {} (status {}); \
             missing outside the restarts' gaps {}; lost {} / resumed {} — {}",
            a.ticks,
            a.states,
            a.road_held_recorded,
            a.road_held_counted,
            a.command_held_recorded,
            a.command_held_counted,
            a.missing_outside_gaps,
            a.lost,
            a.resumed,
            if a.holds() { "holds" } else { "DOES NOT HOLD" }
        );
        if !a.missing_state_runs.is_empty() {
            let runs: Vec<String> = a.missing_state_runs.iter().map(|(f, l)| format!("{f}..={l}")).collect();
            let _ = writeln!(s, "missing states (ticks, first runs): {}", runs.join(", "));
        }
        let _ = writeln!(s, "\n| restart | node | gap (ticks) | pick-up (ms) |\n|---:|---|---|---:|");
        for (i, p) in self.pickups.iter().enumerate() {
            let _ = writeln!(s, "| {} | {} | {}..{} | {:.0} |", i + 1, p.node, p.gap.0, p.gap.1, p.pickup_ms);
        }
        let _ = writeln!(s, "\n| process | samples | RSS first / last (MB) | fds first / last | flat |\n|---|---:|---|---|---|");
        for (name, v) in &self.samples {
            let (Some(first), Some(last)) = (v.first(), v.last()) else { continue };
            let _ = writeln!(
                s,
                "| {name} | {} | {:.1} / {:.1} | {} / {} | {} |",
                v.len(),
                first.rss_kb as f64 / 1024.0,
                last.rss_kb as f64 / 1024.0,
                first.fds,
                last.fds,
                if self.flat.get(name).copied().unwrap_or(true) { "yes" } else { "NO" }
            );
        }
        s
    }
}

fn unix_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

/// The launcher's stderr, collected as it comes.
fn collect_lines(child: &mut Child) -> Arc<Mutex<Vec<String>>> {
    let lines = Arc::new(Mutex::new(Vec::new()));
    if let Some(err) = child.stderr.take() {
        let sink = Arc::clone(&lines);
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if let Ok(mut l) = sink.lock() {
                    l.push(line);
                }
            }
        });
    }
    lines
}

fn find_line(lines: &Mutex<Vec<String>>, needle: &str) -> Option<String> {
    lines.lock().ok()?.iter().find(|l| l.contains(needle)).cloned()
}

/// The `--set` values of the launcher's join line.
pub fn join_sets(line: &str) -> Vec<String> {
    line.split(" --set '").skip(1).filter_map(|p| p.split('\'').next().map(String::from)).collect()
}

/// One external node started from the join line (its own process group; logs appended).
fn start_node(opts: &SoakOptions, scenario: &Path, node: &str, sets: &[String]) -> Result<Child> {
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(opts.log_dir.join(format!("{node}.soak.err")))?;
    let mut c = Command::new(opts.bin_dir.join(format!("fracsim-{node}")));
    c.arg("--scenario").arg(scenario).arg("--duration").arg(opts.duration_s.to_string());
    for kv in sets {
        c.arg("--set").arg(kv);
    }
    Ok(c.stdin(Stdio::null()).stdout(Stdio::null()).stderr(log).process_group(0).spawn()?)
}

/// Runs the soak and reads its recording back.
pub fn run(opts: &SoakOptions, progress: &mut dyn FnMut(&str)) -> Result<SoakReport> {
    let tag = format!("soak{}", std::process::id());
    std::fs::create_dir_all(&opts.log_dir)?;
    let scenario = opts.repo.join("launch-scripts/scenarios/quarter-car-active.toml");
    let sets = [
        "sim.mode=\"realtime\"".to_string(),
        "sim.overload=\"count\"".to_string(),
        "foxglove.port=0".to_string(),
        format!("recorder.rotate_duration_s={}", opts.rotate_s),
    ];
    let mut launcher = Command::new(opts.repo.join("launch-scripts/run.sh"));
    launcher.arg(&scenario).arg("--duration").arg(opts.duration_s.to_string()).arg("--out").arg(&opts.out);
    launcher.args(["--external", "road", "--external", "controller"]);
    for kv in &sets {
        launcher.arg("--set").arg(kv);
    }
    let mut launcher = launcher
        .env("FRACSIM_BIN_DIR", &opts.bin_dir)
        .env("FRACSIM_NAMESPACE", &tag)
        .env("FRACSIM_IOX_PREFIX", format!("{tag}_"))
        .env("FRACSIM_LOG_DIR", &opts.log_dir)
        .stdin(Stdio::null())
        .stdout(Stdio::from(std::fs::File::create(opts.log_dir.join("launcher.out"))?))
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()
        .context("starting run.sh")?;
    let lines = collect_lines(&mut launcher);
    let began = Instant::now();
    let join = loop {
        if let Some(l) = find_line(&lines, "join this run with:") {
            break l;
        }
        if began.elapsed() > Duration::from_secs(60) || launcher.try_wait()?.is_some() {
            bail!("no join line from run.sh: {:?}", lines.lock().map(|l| l.clone()).unwrap_or_default());
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let url = find_line(&lines, "live view at ").and_then(|l| {
        l.split("live view at ").nth(1).and_then(|r| r.split_whitespace().next().map(String::from))
    });
    let join = join_sets(&join);
    let mut road = start_node(opts, &scenario, "road", &join)?;
    let mut controller = start_node(opts, &scenario, "controller", &join)?;
    progress(&format!(
        "soak: {} s, restarts every ~{} s, live view {url:?}",
        opts.duration_s, opts.restart_every_s
    ));
    let mut rng = SplitMix64::new(opts.seed);
    let interval =
        |rng: &mut SplitMix64| Duration::from_secs_f64(opts.restart_every_s as f64 * (0.5 + rng.next_f64()));
    let (mut next_restart, mut next_sample) = (began + interval(&mut rng), began);
    let mut next_client = began + Duration::from_secs(opts.client_every_s);
    let mut client: Option<(Child, Instant)> = None;
    let (mut restarts, mut clients, mut clients_failed) = (Vec::new(), 0u32, 0u32);
    let mut samples: BTreeMap<String, Vec<ProcSample>> = BTreeMap::new();
    let mut generation = BTreeMap::from([("road", 1u32), ("controller", 1u32)]);
    while launcher.try_wait()?.is_none() {
        let now = Instant::now();
        let t_s = began.elapsed().as_secs();
        if now >= next_sample {
            for (node, pid) in procs::nodes_of_run(&tag) {
                let label = match node.as_str() {
                    "road" | "controller" => format!("{node}#{}", generation[node.as_str()]),
                    _ => node,
                };
                // The live view's descriptors count its clients' sockets: sampled between them.
                if label == "foxglove" && client.is_some() {
                    continue;
                }
                if let Some(s) = procs::sample(pid, t_s) {
                    samples.entry(label).or_default().push(s);
                }
            }
            next_sample = now + Duration::from_secs(SAMPLE_EVERY_S);
        }
        let ends_in = Duration::from_secs(opts.duration_s).saturating_sub(began.elapsed());
        if now >= next_restart && ends_in > Duration::from_secs(5) {
            let node = if rng.next_f64() < 0.5 { "road" } else { "controller" };
            let victim = if node == "road" { &mut road } else { &mut controller };
            let killed_ns = unix_ns();
            victim.kill()?;
            victim.wait()?;
            std::thread::sleep(Duration::from_millis(AWAY_MS));
            let started_ns = unix_ns();
            *victim = start_node(opts, &scenario, node, &join)?;
            *generation.entry(node).or_default() += 1;
            restarts.push(Restart { node, killed_ns, started_ns });
            progress(&format!(
                "soak: {t_s} s: {node} killed and started again ({} restarts)",
                restarts.len()
            ));
            next_restart = Instant::now() + interval(&mut rng);
        }
        if let (Some(url), None) = (&url, &client) {
            if now >= next_client && ends_in > Duration::from_secs(CLIENT_SECONDS + 2) {
                let js = opts.repo.join("tests/js/foxglove_live_client.js");
                let out = opts.log_dir.join("live-client.json");
                let spawned = Command::new("node")
                    .arg(js)
                    .arg(url)
                    .arg(out)
                    .arg("/fracsim/quarter_car/state")
                    .stdin(Stdio::null())
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .process_group(0)
                    .spawn();
                if let Ok(c) = spawned {
                    client = Some((c, now));
                    clients += 1;
                }
            }
        }
        if let Some((c, since)) = &mut client {
            if since.elapsed() >= Duration::from_secs(CLIENT_SECONDS) {
                // Still connected (it ends only when the server closes): made to leave.
                if let Ok(Some(status)) = c.try_wait() {
                    clients_failed += u32::from(!status.success());
                }
                let _ = c.kill();
                let _ = c.wait();
                client = None;
                next_client = Instant::now() + Duration::from_secs(opts.client_every_s);
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = road.wait();
    let _ = controller.wait();
    if let Some((mut c, _)) = client {
        let _ = c.kill();
        let _ = c.wait();
    }
    // A node killed with SIGKILL leaves its iceoryx2 files until a later node of the prefix
    // cleans them up; the graph is gone now, so one last node does, and /dev/shm is left clean.
    let settings = fracsim_transport::config::Iceoryx2Config {
        file_prefix: Some(format!("{tag}_")),
        ..fracsim_transport::config::Iceoryx2Config::default()
    };
    if let Ok(node) = fracsim_transport::iox::IoxNode::new("soak_cleanup", &tag, &settings) {
        node.cleanup_dead_nodes();
    }
    // iceoryx2 keeps a management file per prefix after its last node; no node of it is left.
    fracsim_transport::iox::remove_prefix_files(&format!("{tag}_"));
    let files = fracsim_run::report::recording_files(&opts.out);
    let streams = analysis::streams(&files)?;
    let pickups = streams.pickups(&restarts);
    let accounting = streams.accounting(&pickups);
    let flat = samples.iter().map(|(k, v)| (k.clone(), procs::flat(v, WARM_UP_S, 0.1))).collect();
    Ok(SoakReport {
        duration_s: opts.duration_s,
        pickups,
        restarts: restarts.len(),
        clients,
        clients_failed,
        accounting,
        samples,
        flat,
        files,
    })
}
