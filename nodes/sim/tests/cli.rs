//! The `fracsim-sim` binary: exit code 2 with the section and field named for a bad scenario;
//! a free-running model on crossbeam prints the ready line and its final status, and exits 0;
//! a real-time knob naming a CPU this machine lacks exits 2 before the ready line.

use std::path::PathBuf;
use std::process::Command;

fn scenario_file(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("fracsim-sim-cli-{}-{name}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

const VDP: &str = "[scenario]\nname = \"cli\"\nduration_s = 0.2\n[sim]\nmodel = \"vdp\"\n\
                   [transport]\ntransports = [\"crossbeam\"]\n";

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

#[test]
fn free_running_vdp_prints_ready_and_exits_0() {
    let path = scenario_file("ok", VDP);
    let (code, stdout, stderr) = sim(&["--scenario", path.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(stdout, "fracsim-sim ready\nfracsim-sim final: finished at tick 200\n");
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
