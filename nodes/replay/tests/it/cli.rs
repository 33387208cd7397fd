//! The binary: `--help`, and exit code 2 with the file, field or value named for bad input,
//! before any port is opened.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_fracsim-replay");

fn run(args: &[&str]) -> (i32, String) {
    let out = Command::new(BIN).args(args).env("ROS_DOMAIN_ID", "201").output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.code().unwrap_or(-1), text)
}

#[test]
fn help_lists_every_option() {
    let (code, text) = run(&["--help"]);
    assert_eq!(code, 0, "{text}");
    for opt in ["--rate", "--max", "--loop", "--topics", "--scenario", "--set", "IN.mcap"] {
        assert!(text.contains(opt), "{opt} missing from --help:\n{text}");
    }
}

#[test]
fn bad_input_exits_2_naming_it() {
    let missing = crate::common::temp_path("cli-missing", "mcap");
    let m = missing.display().to_string();
    let (code, text) = run(&[&m, "--set", "transport.transports=[\"crossbeam\"]"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains(&m) && text.contains("cannot read"), "{text}");

    let not_mcap = crate::common::temp_path("cli-text", "mcap");
    std::fs::write(&not_mcap, "hello").unwrap();
    let n = not_mcap.display().to_string();
    let (code, text) = run(&[&n, "--set", "transport.transports=[\"crossbeam\"]"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains(&n) && text.contains("not an MCAP file"), "{text}");
    std::fs::remove_file(&not_mcap).unwrap();

    let (code, text) = run(&[&m, "--rate", "-2"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("--rate") && text.contains("-2"), "{text}");

    let (code, text) = run(&[&m, "--rate", "2", "--max"]);
    assert_eq!(code, 2, "{text}");

    let (code, text) = run(&[&m, "--topics", "fracsim/road"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("fracsim/road") && text.contains("absolute"), "{text}");

    // Any key of a scenario may be set (a join line passes as it is), and is validated.
    let (code, text) = run(&[&m, "--set", "sim.rate_hz=-5"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("rate_hz") && text.contains("-5"), "{text}");

    // A good recording played over crossbeam alone would reach no other process.
    let msd = fracsim_msgs::MsdState::default();
    let good = crate::common::write_mcap(
        "cli-crossbeam",
        &[crate::common::ChannelSpec::of::<fracsim_msgs::MsdState>("/fracsim/msd/state")],
        &[(0, 1_000, crate::common::payload(&msd))],
    );
    let g = good.display().to_string();
    let (code, text) = run(&[&g, "--set", "transport.transports=[\"crossbeam\"]"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("[transport] transports") && text.contains("one process"), "{text}");
    std::fs::remove_file(&good).unwrap();
}
