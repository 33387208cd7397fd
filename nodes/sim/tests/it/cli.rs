//! The `fracsim-sim` binary: exit code 2 with the section and field named for a bad scenario
//! (and the range, for values beyond a bound);
//! a free-running model on crossbeam prints the ready line and its final status, and exits 0;
//! a real-time knob naming a CPU this machine lacks exits 2 before the ready line; `--check`
//! says "scenario ok" (exit 0) or names the problem (exit 2), and runs nothing.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A scenario file in the temp directory, removed when the test ends (passed or not).
struct ScenarioFile(PathBuf);

impl std::ops::Deref for ScenarioFile {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for ScenarioFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The scenario `text` in a file of its own; its iceoryx2 services in a namespace of their own
/// (the sim binary is a process of its own, so crossbeam alone is refused).
fn scenario_file(name: &str, text: &str) -> ScenarioFile {
    let path = std::env::temp_dir().join(format!("fracsim-sim-cli-{}-{name}.toml", std::process::id()));
    let namespace = format!("sim_cli_{}_{name}", std::process::id());
    std::fs::write(&path, format!("{text}namespace = \"{namespace}\"\n")).unwrap();
    ScenarioFile(path)
}

const VDP: &str = "[scenario]\nname = \"cli\"\nduration_s = 0.2\n[sim]\nmodel = \"vdp\"\n\
                   [transport]\ntransports = [\"iceoryx2\"]\n";

fn sim(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fracsim-sim")).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn unknown_key_exits_2_naming_the_field() {
    let path = scenario_file("unknown", VDP);
    let (code, stdout, stderr) = sim(&["--scenario", path.to_str().unwrap(), "--set", "sim.bogus_key=1"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("bogus_key") && stderr.contains(path.to_str().unwrap()), "{stderr}");
    assert!(!stdout.contains("ready"));
}

#[test]
fn invalid_value_exits_2_naming_section_and_field() {
    let path = scenario_file("invalid", VDP);
    let (code, _, stderr) = sim(&["--scenario", path.to_str().unwrap(), "--set", "sim.rate_hz=-5"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("[sim] rate_hz = -5"), "{stderr}");
}

/// Values that once panicked or allocated until the process aborted are refused at start-up,
/// exit 2, with the field and the allowed range named.
#[test]
fn values_beyond_their_bounds_exit_2_naming_the_field_and_range() {
    let path = scenario_file("bounds", VDP);
    for (set, field, range) in [
        ("sim.soe.epsilon=1e-310", "epsilon", "[1e-15, 0.1)"),
        ("transport.ros2.queue=9223372036854775807", "transport.ros2.queue", "1..=1048576"),
        ("transport.ros2.queue=1000000000000", "transport.ros2.queue", "1..=1048576"),
        ("recorder.rotate_duration_s=1e20", "rotate_duration_s", "at most 31536000 s"),
    ] {
        let (code, stdout, stderr) = sim(&["--scenario", path.to_str().unwrap(), "--set", set]);
        assert_eq!(code, Some(2), "{set}: {stderr}");
        assert!(stderr.contains(field) && stderr.contains(range), "{set}: {stderr}");
        assert!(!stderr.contains("panicked") && !stdout.contains("ready"), "{set}: {stderr}");
    }
}

#[test]
fn free_running_vdp_prints_ready_and_exits_0() {
    let path = scenario_file("ok", VDP);
    let (code, stdout, stderr) = sim(&["--scenario", path.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stderr}");
    // For the supervisor: ready, what the publishers did, then the final status.
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(
        (lines.len(), lines[0], lines[2]),
        (3, "fracsim-sim ready", "fracsim-sim final: finished at tick 200")
    );
    let json = lines[1].strip_prefix("fracsim-sim report: ").expect(lines[1]);
    let report = fracsim_transport::report::NodeReport::parse(json).unwrap();
    let state = report.topic("/fracsim/vdp/state").unwrap();
    assert_eq!((state.published, state.dropped, state.decimated), (201, 0, 0), "{report:?}");
}

#[test]
fn a_cpu_this_machine_lacks_exits_2_before_anything_starts() {
    let path = scenario_file("cpu", VDP);
    let (code, stdout, stderr) =
        sim(&["--scenario", path.to_str().unwrap(), "--set", "sim.cpu_affinity=[1023]"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("cpu_affinity = [1023]") && stderr.contains("CPU 1023 is not available"),
        "{stderr}"
    );
    assert!(!stdout.contains("ready"), "{stdout}");
}

/// The VdP in real time with every real-time knob on. Overruns are counted, not fatal: these
/// tests are about the knobs, and a run refused SCHED_FIFO on a busy 2-CPU machine can miss a
/// few of its 200 deadlines (the overload policy has its own tests in graph_overload).
const KNOBS: [&str; 10] = [
    "--set",
    "sim.overload=\"count\"",
    "--set",
    "sim.mode=\"realtime\"",
    "--set",
    "sim.priority=10",
    "--set",
    "sim.lock_memory=true",
    "--set",
    "sim.cpu_affinity=[0]",
];

/// (rt_priority, policy) of each thread of `pid`, from /proc/<pid>/task/*/stat (fields 40, 41).
fn thread_policies(pid: u32) -> Vec<(u32, u32)> {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else { return Vec::new() };
    tasks
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.path().join("stat")).ok())
        .filter_map(|stat| {
            let fields: Vec<&str> = stat[stat.rfind(')')? + 2..].split_whitespace().collect();
            Some((fields.get(37)?.parse().ok()?, fields.get(38)?.parse().ok()?))
        })
        .collect()
}

#[test]
fn realtime_knobs_are_applied_where_permitted() {
    let path = scenario_file("knobs", &VDP.replace("duration_s = 0.2", "duration_s = 1.0"));
    let mut args = vec!["--scenario", path.to_str().unwrap()];
    args.extend(KNOBS);
    let child = Command::new(env!("CARGO_BIN_EXE_fracsim-sim"))
        .args(&args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Mid-run: the tick thread (one of the sim's) runs SCHED_FIFO (policy 1) at priority 10, and
    // the process holds locked memory.
    std::thread::sleep(std::time::Duration::from_millis(700));
    let policies = thread_policies(child.id());
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap_or_default();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(policies.contains(&(10, 1)), "no SCHED_FIFO thread at priority 10: {policies:?}\n{stderr}");
    // Only the tick thread: the DDS and logger threads stay on SCHED_OTHER.
    assert!(policies.iter().any(|&(_, p)| p == 0), "{policies:?}");
    let locked_kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmLck:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0);
    assert!(locked_kb > 0, "VmLck {locked_kb} kB\n{status}");
    for applied in ["SCHED_FIFO priority 10", "memory locked", "pinned to CPUs [0]"] {
        assert!(stderr.contains(applied), "{applied}: {stderr}");
    }
}

#[test]
fn realtime_knobs_refused_for_lack_of_privilege_warn_and_the_run_goes_on() {
    let path = scenario_file("noknobs", VDP);
    // CAP_SYS_NICE and CAP_IPC_LOCK out of reach (RLIMIT_RTPRIO is 0 and RLIMIT_MEMLOCK far below
    // the process size, as for an ordinary user).
    let out = Command::new("setpriv")
        .args(["--bounding-set", "-sys_nice,-ipc_lock", "--inh-caps", "-sys_nice,-ipc_lock"])
        .args(["prlimit", "--rtprio=0", "--memlock=65536"])
        .arg(env!("CARGO_BIN_EXE_fracsim-sim"))
        .args(["--scenario", path.to_str().unwrap()])
        .args(KNOBS)
        .output()
        .expect("setpriv and prlimit (util-linux) run the sim without the capabilities");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("sim.priority = 10: SCHED_FIFO refused")
            && stderr.contains("CAP_SYS_NICE or RLIMIT_RTPRIO >= 10 (soft limit now 0"),
        "{stderr}"
    );
    assert!(
        stderr.contains("sim.lock_memory = true: mlockall refused") && stderr.contains("CAP_IPC_LOCK"),
        "{stderr}"
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("fracsim-sim final: finished"));
}

#[test]
fn check_reports_ok_or_the_problem_and_runs_nothing() {
    let path = scenario_file("check", VDP);
    let (code, stdout, stderr) = sim(&["--scenario", path.to_str().unwrap(), "--check"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(stdout.trim(), "fracsim-sim: scenario ok", "{stderr}");
    // Beyond what loading the scenario checks: a CPU this machine lacks.
    let (code, stdout, stderr) =
        sim(&["--scenario", path.to_str().unwrap(), "--set", "sim.cpu_affinity=[1000]", "--check"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("cpu_affinity") && stderr.contains("not available to this process"), "{stderr}");
    assert!(!stdout.contains("ready") && !stdout.contains("final"), "{stdout}");
}
