//! The `fracsim-controller` binary rejects a design it cannot make with exit code 2 and a message
//! naming `[controller]` and the field, before opening any transport.

use std::process::Command;

fn run_with(name: &str, body: &str) -> (Option<i32>, String) {
    let dir = std::env::temp_dir().join(format!("fracsim-controller-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, format!("[scenario]\nname = \"{name}\"\nduration_s = 1.0\n{body}")).unwrap();
    let out =
        Command::new(env!("CARGO_BIN_EXE_fracsim-controller")).arg("--scenario").arg(&file).output().unwrap();
    let _ = std::fs::remove_file(&file);
    let _ = std::fs::remove_dir(&dir);
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn bad_designs_exit_2_naming_the_field() {
    let (code, err) = run_with(
        "poles",
        "[sim]\nmodel = \"msd\"\n[controller]\nmode = \"state_feedback\"\npoles = [-3.0]\n",
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("[controller] poles"), "{err}");
    let (code, err) = run_with(
        "unstable",
        "[sim]\nmodel = \"msd\"\n[controller]\nmode = \"state_feedback\"\npoles = [-3.0, 1.0]\n",
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("[controller] poles = 1"), "{err}");
    let (code, err) = run_with(
        "lqr-q",
        "[sim]\nmodel = \"quarter_car\"\n[controller]\nmode = \"state_feedback\"\nlqr_q = [1.0, 2.0]\n",
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("[controller] lqr_q"), "{err}");
    // A scenario error caught at load (unknown key) is exit 2 as well.
    let (code, err) = run_with("unknown", "[controller]\nmode = \"passive\"\ngain = 3\n");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("gain"), "{err}");
}
