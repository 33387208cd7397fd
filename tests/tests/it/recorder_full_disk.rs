//! A full disk: `fracsim-recorder recover` onto a filesystem with no room names the OS error
//! ("No space left on device") and the file, exits 1, and leaves nothing on that filesystem; a
//! disk that fills up during a run is named in the launcher's report and the cut file recovers.

use std::path::Path;
use std::process::{Command, Output};

use fracsim_tests::graph::{node_binary, GraphRun};
use fracsim_tests::tmpfs::Tmpfs;

/// Room on the small disk (kB): far less than the recording.
const DISK_KB: u64 = 16;

/// `fracsim-recorder recover INPUT OUTPUT`, run to its end.
fn recover(input: &Path, output: &Path) -> Output {
    Command::new(node_binary("recorder").unwrap()).arg("recover").arg(input).arg(output).output().unwrap()
}

#[test]
fn recovering_onto_a_full_disk_names_the_cause_and_leaves_no_partial_file() {
    let run = GraphRun::new("enospc", "msd-open-loop").unwrap().duration(5.0);
    run.run().unwrap();
    let size = std::fs::metadata(&run.recording).unwrap().len();
    assert!(size > 4 * DISK_KB * 1024, "the recording ({size} bytes) must not fit {DISK_KB} kB");
    let Some(disk) = Tmpfs::mount(&run.dir.join("small-disk"), &format!("size={DISK_KB}k")) else { return };
    let output = disk.dir().join("out.mcap");
    let out = recover(&run.recording, &output);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(&output.display().to_string()), "the file must be named: {stderr}");
    assert!(stderr.contains("No space left on device"), "the cause must be named: {stderr}");
    assert_eq!(disk.entries(), Vec::<String>::new(), "nothing may be left on the disk");
}

/// The recording's disk fills up during a run: the recorder stops with the OS error and the
/// file named, run.sh stops the graph and puts that error line first in its report (exit 1),
/// nothing is left running, and the cut file is recoverable.
#[test]
fn a_disk_filling_up_during_a_run_is_named_in_the_launchers_report_and_the_file_recovers() {
    let mut run = GraphRun::new("enospc-run", "msd-open-loop").unwrap().duration(60.0);
    let Some(disk) = Tmpfs::mount(&run.dir.join("small-disk"), "size=64k") else { return };
    run.recording = disk.dir().join("run.mcap");
    let out = run.spawn().unwrap().wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let path = run.recording.display().to_string();
    let reported = stderr
        .lines()
        .find(|l| l.starts_with("run.sh: recorder error: fracsim-recorder: "))
        .unwrap_or_else(|| panic!("no recorder error line in the report: {stderr}"));
    assert!(reported.contains(&path) && reported.contains("No space left on device"), "{reported}");
    assert!(run.processes_left().is_empty(), "left running: {:?}", run.processes_left());
    let recovered = run.dir.join("recovered.mcap");
    let rec = recover(&run.recording, &recovered);
    assert_eq!(rec.status.code(), Some(0), "{}", String::from_utf8_lossy(&rec.stderr));
    let text = String::from_utf8_lossy(&rec.stdout);
    assert!(text.contains("/fracsim/msd/state"), "nothing recovered: {text}");
}
