//! Everything a run is settled on before anything starts: the command line and the
//! environment read and checked, the scenario found, loaded and validated with every override,
//! its namespace and recording chosen, the node binaries found. A bad value of any of them is
//! [`LaunchError::BadInput`] (exit 2), named, with nothing started and no file made.

use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::{Parser, ValueEnum};
use fracsim_scenario::plan::GraphPlan;
use fracsim_scenario::{graph, NodeKind, Scenario, ScenarioError};

/// Environment: the run's namespace (else the scenario's, else a new `run_<pid>_<n>`).
pub const NAMESPACE_ENV: &str = "FRACSIM_NAMESPACE";
/// Environment: the iceoryx2 file prefix (`transport.iceoryx2.file_prefix`).
pub const IOX_PREFIX_ENV: &str = "FRACSIM_IOX_PREFIX";
/// Environment: the directory of the `fracsim-*` node binaries (default: this executable's).
pub const BIN_DIR_ENV: &str = "FRACSIM_BIN_DIR";
/// Environment: how long a node may take to say it is ready (whole seconds, default 60).
pub const READY_TIMEOUT_ENV: &str = "FRACSIM_READY_TIMEOUT_S";
/// Environment: how long a node may take to stop after SIGTERM (whole seconds, default 10).
pub const STOP_TIMEOUT_ENV: &str = "FRACSIM_STOP_TIMEOUT_S";
/// Environment: where the nodes' stdout and stderr go (default a new temp directory).
pub const LOG_DIR_ENV: &str = "FRACSIM_LOG_DIR";
/// Environment: the repository whose `launch-scripts/scenarios/` names a scenario and whose
/// `recordings/` holds the recording by default (run.sh sets it; default: the working
/// directory).
pub const REPO_ENV: &str = "FRACSIM_REPO";
/// Environment: the name the launcher's messages start with (run.sh sets `run.sh`).
pub const LAUNCHER_ENV: &str = "FRACSIM_LAUNCHER";
/// Default of [`READY_TIMEOUT_ENV`] (s).
pub const DEFAULT_READY_TIMEOUT_S: u64 = 60;
/// Default of [`STOP_TIMEOUT_ENV`] (s).
pub const DEFAULT_STOP_TIMEOUT_S: u64 = 10;

/// A node the launcher leaves to the user (`--external`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum External {
    /// The road node.
    Road,
    /// The controller node.
    Controller,
    /// The live view.
    Foxglove,
}

impl External {
    /// The node.
    pub fn node(self) -> NodeKind {
        match self {
            Self::Road => NodeKind::Road,
            Self::Controller => NodeKind::Controller,
            Self::Foxglove => NodeKind::Foxglove,
        }
    }
}

/// `fracsim-run`: runs one scenario's whole graph — the node processes it needs, supervised, or
/// (`--in-process`) the same nodes as threads of this process — and prints the recording's
/// summary. Exit 0 when the sim finished and every node exited cleanly; 2 for bad input
/// (nothing started); 1 when a node failed, exited early or the run is incomplete;
/// 130 / 143 / 129 after Ctrl-C / SIGTERM / SIGHUP with every node stopped in order.
///
/// Environment: FRACSIM_NAMESPACE, FRACSIM_IOX_PREFIX, ROS_DOMAIN_ID (read by the nodes),
/// FRACSIM_BIN_DIR, FRACSIM_READY_TIMEOUT_S (60), FRACSIM_STOP_TIMEOUT_S (10), FRACSIM_LOG_DIR.
#[derive(Debug, Clone, Parser)]
#[command(name = "fracsim-run", version, about, long_about)]
pub struct LaunchArgs {
    /// A scenario: a name in launch-scripts/scenarios/ (half-car, msd-pid, ...) or a file.
    #[arg(value_name = "SCENARIO", required_unless_present = "scenario_file")]
    pub scenario: Option<String>,
    /// The scenario file (instead of SCENARIO).
    #[arg(long = "scenario", value_name = "FILE", conflicts_with = "scenario")]
    pub scenario_file: Option<PathBuf>,
    /// Override a key before validation, e.g. `--set road.speed_kmh=25` (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub sets: Vec<String>,
    /// Simulated duration (s): `--set scenario.duration_s=S`.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// The recording (default: recorder.out, else recordings/<name>-<UTC time>.mcap).
    #[arg(long, value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,
    /// Leave this node to you (repeatable): it is not started here; start it, and restart it
    /// at will, with the join line printed.
    #[arg(long, value_enum, value_name = "NODE")]
    pub external: Vec<External>,
    /// Run the nodes as threads of this process over crossbeam (no ROS 2, no live view, no
    /// external node): the same recording, faster, for batch runs.
    #[arg(long)]
    pub in_process: bool,
    /// Only check: every node's check of the scenario; nothing opened, nothing written.
    #[arg(long)]
    pub check: bool,
}

/// Why a run could not be started, or failed.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// Bad input (command line, environment, scenario): exit 2, nothing started.
    #[error("{0}")]
    BadInput(String),
    /// A failure at run time: exit 1.
    #[error("{0}")]
    Failed(String),
}

impl LaunchError {
    /// The exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::BadInput(_) => 2,
            Self::Failed(_) => 1,
        }
    }
}

/// A whole number of seconds from environment variable `name` (`value`, or `default` when
/// unset): anything but 1 to 6 digits is refused, naming the variable.
pub fn seconds_env(name: &str, value: Option<&str>, default: u64) -> Result<u64, LaunchError> {
    let Some(v) = value else { return Ok(default) };
    if (1..=6).contains(&v.len()) && v.bytes().all(|b| b.is_ascii_digit()) {
        return v.parse().map_err(|_| bad_seconds(name, v));
    }
    Err(bad_seconds(name, v))
}

fn bad_seconds(name: &str, v: &str) -> LaunchError {
    LaunchError::BadInput(format!("environment {name}='{v}': must be a whole number of seconds (0..999999)"))
}

/// The scenario file `arg` names: a file, or `<scenarios>/<arg>.toml`; the error lists the
/// names there.
pub fn resolve_scenario(arg: &str, scenarios: &Path) -> Result<PathBuf, LaunchError> {
    let as_file = Path::new(arg);
    if as_file.is_file() {
        return Ok(std::path::absolute(as_file).unwrap_or_else(|_| as_file.to_path_buf()));
    }
    let named = scenarios.join(format!("{arg}.toml"));
    if named.is_file() {
        return Ok(named);
    }
    let mut known: Vec<String> = std::fs::read_dir(scenarios)
        .map(|d| {
            d.flatten()
                .filter_map(|e| {
                    e.file_name().to_str().and_then(|n| n.strip_suffix(".toml")).map(String::from)
                })
                .collect()
        })
        .unwrap_or_default();
    known.sort();
    Err(LaunchError::BadInput(format!("no scenario '{arg}': not a file, not one of: {}", known.join(" "))))
}

/// The launcher's settings from the environment.
#[derive(Debug, Clone, PartialEq)]
pub struct LaunchEnv {
    /// [`NAMESPACE_ENV`].
    pub namespace: Option<String>,
    /// [`IOX_PREFIX_ENV`].
    pub iox_prefix: Option<String>,
    /// [`BIN_DIR_ENV`], else this executable's directory.
    pub bin_dir: PathBuf,
    /// [`READY_TIMEOUT_ENV`].
    pub ready_timeout: Duration,
    /// [`STOP_TIMEOUT_ENV`].
    pub stop_timeout: Duration,
    /// [`LOG_DIR_ENV`].
    pub log_dir: Option<PathBuf>,
    /// [`REPO_ENV`], else the working directory.
    pub repo: PathBuf,
    /// [`LAUNCHER_ENV`], else `fracsim-run`.
    pub me: String,
}

impl LaunchEnv {
    /// Reads `var` (the process environment in the binary, a map in tests).
    pub fn read(var: impl Fn(&str) -> Option<String>) -> Result<Self, LaunchError> {
        let non_empty = |name: &str| var(name).filter(|v| !v.is_empty());
        let ready =
            seconds_env(READY_TIMEOUT_ENV, var(READY_TIMEOUT_ENV).as_deref(), DEFAULT_READY_TIMEOUT_S)?;
        let stop = seconds_env(STOP_TIMEOUT_ENV, var(STOP_TIMEOUT_ENV).as_deref(), DEFAULT_STOP_TIMEOUT_S)?;
        let own_dir = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf));
        Ok(Self {
            namespace: non_empty(NAMESPACE_ENV),
            iox_prefix: non_empty(IOX_PREFIX_ENV),
            bin_dir: non_empty(BIN_DIR_ENV).map(PathBuf::from).or(own_dir).unwrap_or_default(),
            ready_timeout: Duration::from_secs(ready),
            stop_timeout: Duration::from_secs(stop),
            log_dir: non_empty(LOG_DIR_ENV).map(PathBuf::from),
            repo: non_empty(REPO_ENV).map(PathBuf::from).unwrap_or_else(|| PathBuf::from(".")),
            me: non_empty(LAUNCHER_ENV).unwrap_or_else(|| "fracsim-run".to_string()),
        })
    }
}

/// A run settled on: what starts, with which arguments, recording where.
#[derive(Debug, Clone)]
pub struct Launch {
    /// The scenario file.
    pub scenario_path: PathBuf,
    /// The scenario as every node loads it (every override below applied).
    pub scenario: Scenario,
    /// Its plan.
    pub plan: GraphPlan,
    /// The `--set`s every node gets (the user's, the environment's, the chosen namespace).
    pub sets: Vec<String>,
    /// `--duration`, passed on as given.
    pub duration: Option<f64>,
    /// The recording.
    pub out: PathBuf,
    /// The nodes left to the user.
    pub external: Vec<NodeKind>,
    /// Whether the graph runs as threads of this process.
    pub in_process: bool,
    /// The environment's settings.
    pub env: LaunchEnv,
}

/// A namespace of its own for a run that names none: `run_<pid>_<n>`.
fn own_namespace() -> String {
    let n = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos() % 32_768);
    format!("run_{}_{n}", std::process::id())
}

impl Launch {
    /// Settles the run of `args` in `env`: the scenario loaded with every override as each node
    /// will load it (refused: the node whose section is wrong is named), the namespace, the
    /// recording, the external nodes checked against the graph.
    pub fn prepare(args: &LaunchArgs, env: LaunchEnv) -> Result<Self, LaunchError> {
        let scenario_path = match (&args.scenario_file, &args.scenario) {
            (Some(file), _) => file.clone(),
            (None, Some(name)) => resolve_scenario(name, &env.repo.join("launch-scripts/scenarios"))?,
            (None, None) => return Err(LaunchError::BadInput("no SCENARIO given".to_string())),
        };
        let mut sets = args.sets.clone();
        if let Some(ns) = &env.namespace {
            sets.push(format!("transport.namespace={ns:?}"));
        }
        if let Some(prefix) = &env.iox_prefix {
            sets.push(format!("transport.iceoryx2.file_prefix={prefix:?}"));
        }
        let load = |sets: &[String]| -> Result<Scenario, LaunchError> {
            let mut all = sets.to_vec();
            if let Some(d) = args.duration {
                all.push(format!("scenario.duration_s={d:?}"));
            }
            if let Some(out) = &args.out {
                all.push(format!("recorder.out={:?}", out.display().to_string()));
            }
            let in_file =
                |e: ScenarioError| ScenarioError::InFile { path: scenario_path.clone(), source: Box::new(e) };
            let scenario = Scenario::load(&scenario_path, &all).and_then(|s| {
                if args.in_process {
                    Ok(s)
                } else {
                    graph::check_between_processes(&s).map_err(in_file).map(|()| s)
                }
            });
            scenario.map_err(|e| {
                LaunchError::BadInput(format!(
                    "bad scenario (node: {}): {e}",
                    fracsim_plot::node_of_error(&e)
                ))
            })
        };
        let mut scenario = load(&sets)?;
        if args.in_process {
            scenario = Self::in_process(args, &scenario, &scenario_path)?;
        }
        // Every run is isolated unless told to join one.
        if scenario.transport.namespace.is_empty() && !args.in_process {
            sets.push(format!("transport.namespace={:?}", own_namespace()));
            scenario = load(&sets)?;
        }
        let out = match (&args.out, &scenario.recorder.out) {
            (Some(out), _) | (None, Some(out)) => out.clone(),
            (None, None) => {
                let stamp = chrono::Utc::now().format("%Y%m%d-%H%M%S");
                env.repo.join("recordings").join(format!("{}-{stamp}.mcap", scenario.scenario.name))
            }
        };
        // As the nodes will load it: with the recording named.
        if args.out.is_none() {
            sets.push(format!("recorder.out={:?}", out.display().to_string()));
            scenario = load(&sets)?;
            sets.pop();
            if args.in_process {
                scenario = Self::in_process(args, &scenario, &scenario_path)?;
            }
        }
        let plan = GraphPlan::of(&scenario);
        let external: Vec<NodeKind> = args.external.iter().map(|e| e.node()).collect();
        if let Some(missing) = external.iter().find(|n| !plan.has(**n)) {
            return Err(LaunchError::BadInput(format!(
                "--external {}: scenario {} has no {} node",
                missing.name(),
                plan.name,
                missing.name()
            )));
        }
        Ok(Self {
            scenario_path,
            scenario,
            plan,
            sets,
            duration: args.duration,
            out,
            external,
            in_process: args.in_process,
            env,
        })
    }

    /// `scenario` as it runs in-process, or why it cannot: no external node can join a graph
    /// of threads, nor the live view run in it.
    fn in_process(args: &LaunchArgs, scenario: &Scenario, path: &Path) -> Result<Scenario, LaunchError> {
        if let Some(e) = args.external.first() {
            return Err(LaunchError::BadInput(format!(
                "--in-process runs every node in one process: --external {} cannot join it",
                e.node().name()
            )));
        }
        if scenario.nodes().contains(&NodeKind::Foxglove) {
            return Err(LaunchError::BadInput(format!(
                "--in-process: scenario {} ({}) has the live view (foxglove), which does not run \
                 in-process: add --set foxglove.enabled=false",
                scenario.scenario.name,
                path.display()
            )));
        }
        crate::in_process::in_process_scenario(scenario)
            .map_err(|e| LaunchError::BadInput(format!("bad scenario: {e}")))
    }

    /// The nodes this launcher starts, in start order.
    pub fn supervised(&self) -> Vec<NodeKind> {
        self.plan.start_order.iter().copied().filter(|n| !self.external.contains(n)).collect()
    }

    /// The arguments every node gets: the scenario, the overrides, the duration, the recording.
    pub fn node_args(&self) -> Vec<String> {
        let mut args = vec!["--scenario".to_string(), self.scenario_path.display().to_string()];
        for kv in &self.sets {
            args.push("--set".to_string());
            args.push(kv.clone());
        }
        if let Some(d) = self.duration {
            args.push("--duration".to_string());
            args.push(d.to_string());
        }
        args.push("--out".to_string());
        args.push(self.out.display().to_string());
        args
    }

    /// Every override the nodes apply, shorthands included: what the summary loads the
    /// scenario with, so it checks the run the nodes ran.
    pub fn all_overrides(&self) -> Vec<String> {
        let mut all = self.sets.clone();
        if let Some(d) = self.duration {
            all.push(format!("scenario.duration_s={d:?}"));
        }
        all.push(format!("recorder.out={:?}", self.out.display().to_string()));
        all
    }

    /// The binary of `node`.
    pub fn binary(&self, node: NodeKind) -> PathBuf {
        self.env.bin_dir.join(format!("fracsim-{}", node.name()))
    }

    /// What a node started by hand needs to join this run, as a command line: the scenario and
    /// every override the nodes got (the namespace and iceoryx2 prefix among them), the
    /// duration, and the ROS 2 domain when one is set.
    pub fn join_line(&self) -> String {
        let mut line =
            std::env::var("ROS_DOMAIN_ID").map(|d| format!("ROS_DOMAIN_ID={d} ")).unwrap_or_default();
        line.push_str(&format!("fracsim-<node> --scenario {}", self.scenario_path.display()));
        for kv in &self.sets {
            // Single-quoted for a shell (a quote inside is closed, escaped and reopened).
            line.push_str(&format!(" --set '{}'", kv.replace('\'', "'\\''")));
        }
        if let Some(d) = self.duration {
            line.push_str(&format!(" --duration {d}"));
        }
        line
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;

    fn env_of(pairs: &[(&str, &str)]) -> Result<LaunchEnv, LaunchError> {
        let map: BTreeMap<String, String> =
            pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        LaunchEnv::read(|k| map.get(k).cloned())
    }

    #[test]
    fn timeouts_are_whole_seconds_or_refused_naming_the_variable() {
        assert_eq!(seconds_env("X", None, 10).unwrap(), 10);
        assert_eq!(seconds_env("X", Some("0"), 10).unwrap(), 0);
        assert_eq!(seconds_env("X", Some("999999"), 10).unwrap(), 999_999);
        for bad in ["", "1.5", "-3", "1e3", "1000000", "waited[$(touch x)]", " 5"] {
            let e = seconds_env("FRACSIM_STOP_TIMEOUT_S", Some(bad), 10).unwrap_err();
            assert_eq!(e.exit_code(), 2);
            let text = e.to_string();
            assert!(
                text.contains("FRACSIM_STOP_TIMEOUT_S") && text.contains("whole number of seconds"),
                "{text}"
            );
        }
        let e = env_of(&[(READY_TIMEOUT_ENV, "1e3")]).unwrap_err();
        assert!(e.to_string().contains(READY_TIMEOUT_ENV), "{e}");
        let env = env_of(&[(STOP_TIMEOUT_ENV, "3"), (LAUNCHER_ENV, "run.sh")]).unwrap();
        assert_eq!(
            (env.stop_timeout, env.ready_timeout, env.me.as_str()),
            (Duration::from_secs(3), Duration::from_secs(60), "run.sh")
        );
    }

    fn repo() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    #[test]
    fn a_scenario_is_a_file_or_a_name_and_an_unknown_one_lists_the_names() {
        let dir = repo().join("launch-scripts/scenarios");
        assert_eq!(resolve_scenario("half-car", &dir).unwrap(), dir.join("half-car.toml"));
        let e = resolve_scenario("no-such", &dir).unwrap_err();
        assert!(e.to_string().contains("not one of: bagley-torvik half-car"), "{e}");
    }

    fn launch(cli: &[&str], env: &[(&str, &str)]) -> Result<Launch, LaunchError> {
        let repo = repo().display().to_string();
        let mut env = env.to_vec();
        env.push((REPO_ENV, &repo));
        let args =
            LaunchArgs::try_parse_from(std::iter::once("fracsim-run").chain(cli.iter().copied())).unwrap();
        Launch::prepare(&args, env_of(&env)?)
    }

    #[test]
    fn a_run_gets_a_namespace_of_its_own_and_its_nodes_every_override() {
        let l = launch(&["half-car", "--duration", "2", "--set", "road.speed_kmh=25"], &[]).unwrap();
        assert!(l.plan.namespace.starts_with("run_"), "{}", l.plan.namespace);
        let args = l.node_args();
        assert!(args.windows(2).any(|w| w == ["--set", "road.speed_kmh=25"]), "{args:?}");
        assert!(args.windows(2).any(|w| w == ["--duration", "2"]), "{args:?}");
        assert!(l.out.starts_with(repo().join("recordings")) && l.out.to_string_lossy().ends_with(".mcap"));
        // The summary loads the scenario the nodes ran.
        let again = Scenario::load(&l.scenario_path, &l.all_overrides()).unwrap();
        assert_eq!(again, l.scenario);
        assert_eq!(again.scenario.duration_s, 2.0);
        let env = [(NAMESPACE_ENV, "rig_a"), (IOX_PREFIX_ENV, "t_")];
        let l = launch(&["msd-pid", "--external", "controller"], &env).unwrap();
        assert_eq!(l.plan.namespace, "rig_a");
        assert_eq!(l.supervised(), [NodeKind::Recorder, NodeKind::Sim]);
        assert!(l.join_line().contains("--set 'transport.iceoryx2.file_prefix=\"t_\"'"), "{}", l.join_line());
    }

    #[test]
    fn bad_input_is_refused_naming_the_node_or_the_option() {
        let e = launch(&["half-car", "--set", "sim.half_car.m1=-80"], &[]).unwrap_err();
        let text = e.to_string();
        assert!(e.exit_code() == 2 && text.contains("node: sim") && text.contains("m1"), "{text}");
        let e = launch(&["vdp", "--external", "road"], &[]).unwrap_err();
        assert_eq!(e.to_string(), "--external road: scenario vdp has no road node");
        let e = launch(&["half-car", "--duration", "-1"], &[]).unwrap_err();
        assert!(e.to_string().contains("duration_s"), "{e}");
    }
}
