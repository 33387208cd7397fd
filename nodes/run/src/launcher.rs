//! One run from start to end, as `fracsim-run` (and `launch-scripts/run.sh`, which calls it)
//! does it: settle the run ([`Launch`]), have every node check the scenario as it would run it,
//! then supervise the node processes ([`Graph`]) or run them as threads of this process
//! ([`crate::in_process`]), and print the recording's summary. The exit code says whether the
//! run did what was asked.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use fracsim_plot::accounting::SourceCounts;
use fracsim_scenario::NodeKind;
use fracsim_transport::report::NodeReport;
use fracsim_transport::shutdown::Shutdown;

use crate::exit::{signal_exit_code, verdict, Verdict};
use crate::launch::{Launch, LaunchArgs, LaunchEnv, LaunchError};
use crate::protocol;
use crate::report::{print_summaries, sources_of};
use crate::supervise::{Graph, Outcome, Started};

/// Exit code: a node failed, exited early, or the run is incomplete.
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad input, nothing started.
pub const EXIT_BAD_INPUT: u8 = 2;

/// Runs `args` in this process's environment; returns the exit code.
pub fn run(args: &LaunchArgs) -> u8 {
    let env = match LaunchEnv::read(|k| std::env::var(k).ok()) {
        Ok(env) => env,
        Err(e) => {
            eprintln!("fracsim-run: {e}");
            return e.exit_code();
        }
    };
    let me = env.me.clone();
    let launch = match Launch::prepare(args, env) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("{me}: {e}");
            eprintln!("{me}: nothing started");
            return e.exit_code();
        }
    };
    if let Err(e) = check_nodes(&launch) {
        eprintln!("{me}: {e}");
        if e.exit_code() == EXIT_BAD_INPUT {
            eprintln!("{me}: nothing started");
        }
        return e.exit_code();
    }
    if args.check {
        println!("{me}: scenario ok");
        return 0;
    }
    if let Some(dir) = launch.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("{me}: cannot create the directory of {}: {e}", launch.out.display());
            return EXIT_FAILED;
        }
    }
    let log_dir = match log_dir(&launch) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("{me}: {e}");
            return e.exit_code();
        }
    };
    let shutdown = match Shutdown::install() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{me}: {e}");
            return EXIT_FAILED;
        }
    };
    if launch.in_process {
        crate::in_process::launch(&launch, &log_dir, &shutdown)
    } else {
        supervise(&launch, &log_dir, &shutdown)
    }
}

/// Every node's `--check` of the scenario as it would run it (its own section in depth, the
/// transports and their environment, the output path), before any node runs: opens no port,
/// writes nothing. In-process, the same checks run in this process.
fn check_nodes(launch: &Launch) -> Result<(), LaunchError> {
    if launch.in_process {
        return crate::in_process::check(&launch.scenario)
            .map_err(|e| LaunchError::BadInput(format!("the in-process graph rejected the scenario: {e}")));
    }
    for node in &launch.plan.start_order {
        let binary = launch.binary(*node);
        if !binary.is_file() {
            return Err(LaunchError::Failed(format!(
                "{} missing (cargo build --release --bins, or set FRACSIM_BIN_DIR)",
                binary.display()
            )));
        }
    }
    for node in &launch.plan.start_order {
        let out = Command::new(launch.binary(*node))
            .args(launch.node_args())
            .arg("--check")
            .stdin(Stdio::null())
            .output()
            .map_err(|e| {
                LaunchError::Failed(format!("cannot run {}: {e}", launch.binary(*node).display()))
            })?;
        if !out.status.success() {
            let said = String::from_utf8_lossy(&out.stderr).trim().to_string();
            let how = match out.status.code() {
                Some(2) => String::new(),
                Some(c) => format!(" (its check exited {c}, which is a bug: it should name the field)"),
                None => " (its check was killed by a signal, which is a bug)".to_string(),
            };
            return Err(LaunchError::BadInput(format!(
                "node {} rejected the scenario{how}: {said}",
                node.name()
            )));
        }
    }
    Ok(())
}

/// The nodes' log directory: `FRACSIM_LOG_DIR`, else a new `fracsim-run-<name>.<n>` in the
/// temp directory (kept after the run, named in its last line).
fn log_dir(launch: &Launch) -> Result<PathBuf, LaunchError> {
    if let Some(dir) = &launch.env.log_dir {
        std::fs::create_dir_all(dir)
            .and_then(|()| std::fs::metadata(dir))
            .ok()
            .filter(|m| !m.permissions().readonly())
            .ok_or_else(|| {
                LaunchError::BadInput(format!(
                    "FRACSIM_LOG_DIR='{}': cannot create or write that directory",
                    dir.display()
                ))
            })?;
        return Ok(dir.clone());
    }
    new_temp_dir(&format!("fracsim-run-{}", launch.plan.name))
}

/// A new directory `<temp>/<stem>.<n>`.
fn new_temp_dir(stem: &str) -> Result<PathBuf, LaunchError> {
    let base = std::env::temp_dir();
    let seed =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    for i in 0..100u32 {
        let dir = base.join(format!("{stem}.{}{:06}", std::process::id(), seed.wrapping_add(i) % 1_000_000));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(LaunchError::Failed(format!("cannot create {}: {e}", dir.display()))),
        }
    }
    Err(LaunchError::Failed(format!("cannot create a log directory in {}", base.display())))
}

/// Supervises the node processes of `launch` to the end; returns the exit code.
fn supervise(launch: &Launch, log_dir: &Path, shutdown: &Shutdown) -> u8 {
    let me = &launch.env.me;
    let mut graph = Graph::new(launch, log_dir);
    match graph.start(shutdown) {
        Started::All => {}
        Started::Interrupted => {
            graph.stop_all();
            let signal = shutdown.signal().unwrap_or(15);
            eprintln!("{me}: interrupted while starting; everything stopped");
            return signal_exit_code(signal);
        }
        Started::Failed(kind) => {
            graph.stop_all();
            graph.show_log(kind);
            let ended = graph.node(kind).and_then(|n| n.ended);
            if ended.is_some_and(|e| verdict(kind, e, false) == Verdict::BadInput) {
                eprintln!("{me}: node {} rejected the scenario (exit 2); nothing left running", kind.name());
                return EXIT_BAD_INPUT;
            }
            let how = ended.map_or("still starting".to_string(), |e| e.to_string());
            eprintln!("{me}: node {} failed to start ({how}); nothing left running", kind.name());
            return EXIT_FAILED;
        }
    }
    if !launch.external.is_empty() {
        let names: Vec<&str> = launch.external.iter().map(|n| n.name()).collect();
        eprintln!(
            "{me}: not started here (--external): {}; join this run with: {}",
            names.join(" "),
            launch.join_line()
        );
    }
    eprintln!(
        "{me}: running {} in namespace {} (logs in {}), recording to {}",
        launch.plan.name,
        launch.plan.namespace,
        log_dir.display(),
        launch.out.display()
    );
    let outcome = graph.watch(shutdown);
    let mut incomplete = false;
    let mut died = None;
    match outcome {
        Outcome::Interrupted => {
            eprintln!(
                "{me}: SIG{}: stopping sim, road, controller, live view, recorder",
                signal_name(shutdown.signal().unwrap_or(15))
            );
            graph.stop_all();
        }
        Outcome::Died(kind) => {
            let ended = graph.node(kind).and_then(|n| n.ended).map_or("?".to_string(), |e| e.to_string());
            eprintln!(
                "{me}: {} exited ({ended}) before the sim's final status: stopping the graph; run incomplete",
                kind.name()
            );
            incomplete = true;
            died = Some(kind);
            graph.stop_all();
        }
        Outcome::SimEnded => {
            graph.read_sim_to_end();
            match graph.seen.final_text.clone() {
                None => {
                    let ended = graph
                        .node(NodeKind::Sim)
                        .and_then(|n| n.ended)
                        .map_or("?".to_string(), |e| e.to_string());
                    eprintln!(
                        "{me}: sim exited ({ended}) without a final status: stopping the graph; run incomplete"
                    );
                    incomplete = true;
                    // Nothing will tell the others to stop: stop them now.
                    graph.stop_all_at_once();
                }
                Some(text) => {
                    if !protocol::finished(&text) {
                        eprintln!("{me}: sim: {text}");
                        incomplete = true;
                    }
                    // The others stop by themselves on the sim's final status.
                    graph.let_finish(launch.env.stop_timeout);
                    graph.stop_all();
                }
            }
        }
    }
    let interrupted = outcome == Outcome::Interrupted;
    let mut code = if incomplete { EXIT_FAILED } else { 0 };
    let kinds: Vec<NodeKind> = graph.nodes().iter().map(|n| n.kind).collect();
    for kind in kinds {
        let ended = graph.node(kind).and_then(|n| n.ended);
        let Some(ended) = ended else { continue };
        if verdict(kind, ended, interrupted) != Verdict::Clean {
            graph.show_log(kind);
            eprintln!("{me}: fracsim-{} exited with {}", kind.name(), ended.shell_status());
            code = EXIT_FAILED;
        } else if Some(kind) == died {
            graph.show_log(kind);
        }
    }
    let reports: Vec<NodeReport> =
        graph.seen.reports.values().filter_map(|j| NodeReport::parse(j).ok()).collect();
    finish(launch, log_dir, code, interrupted.then(|| shutdown.signal().unwrap_or(15)), &sources_of(&reports))
}

/// Prints the summaries (with the accounting of the topics against `sources`, what their
/// publishers reported) and the logs' place; the exit code: `code`, 1 if the recording is not
/// the complete run, or 128 + the signal that stopped a run cleanly.
pub fn finish(
    launch: &Launch,
    log_dir: &Path,
    mut code: u8,
    signal: Option<i32>,
    sources: &BTreeMap<String, SourceCounts>,
) -> u8 {
    if !print_summaries(launch, signal.is_some(), sources) {
        code = EXIT_FAILED;
    }
    println!("logs: {}", log_dir.display());
    match signal {
        Some(s) if code == 0 => signal_exit_code(s),
        _ => code,
    }
}

/// `INT`, `TERM`, `HUP` for the signals a launcher handles.
pub fn signal_name(signal: i32) -> &'static str {
    match signal {
        1 => "HUP",
        2 => "INT",
        _ => "TERM",
    }
}
