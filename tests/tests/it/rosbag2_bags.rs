//! Our bags judged by an independent rosbag2 writer and reader (rosbags, in the test venv):
//! the `rosbag2` record of a recording, of each file of a rotated recording and of a recovered
//! file has the structure rosbags' version 9 Writer gives the same topics; a rotated recording
//! is a bag directory that rosbags opens as one bag (tests/python/rosbag2_structure.py).

use std::path::Path;
use std::process::Command;

use fracsim_tests::graph::{python, repo_root, GraphRun};

/// Runs rosbag2_structure.py on `file` (and `bag_dir`); returns what it printed.
fn structure(file: &Path, bag_dir: Option<&Path>) -> String {
    let mut cmd = Command::new(python("the rosbag2 structure check"));
    cmd.arg(repo_root().join("tests/python/rosbag2_structure.py")).arg(file);
    if let Some(dir) = bag_dir {
        cmd.arg(dir);
    }
    let out = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "rosbag2_structure.py {}:\n{stdout}\n{}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    eprint!("{stdout}");
    stdout
}

#[test]
fn a_recording_has_rosbag2s_version_9_record_with_the_offered_qos() {
    // With ROS 2 the recording has /clock with its own QoS too.
    let run = GraphRun::new("bagone", "msd-state-feedback")
        .unwrap()
        .duration(0.5)
        .set("transport.transports=[\"iceoryx2\", \"ros2\"]");
    run.run().unwrap();
    let printed = structure(&run.recording, None);
    assert!(
        printed.contains("offered_qos_profiles a sequence of 1 mapping(s) with history, depth"),
        "{printed}"
    );
    // Recorded QoS = offered QoS: keep-last raised to transport.ros2.history_depth (64).
    let bytes = std::fs::read(&run.recording).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for channel in summary.channels.values() {
        let qos = &channel.metadata["offered_qos_profiles"];
        assert!(qos.contains("depth: 64\n"), "{}: {qos}", channel.topic);
    }
}

#[test]
fn a_rotated_recording_is_one_bag_directory_and_recover_keeps_the_form_for_files_and_bags() {
    // ~320 kB of half-car run at pace max in ~0.2 s: chunks closed every 5 ms, files of 64 kB.
    let run = GraphRun::new("bagrot", "half-car")
        .unwrap()
        .duration(2.0)
        .set("recorder.rotate_size_bytes=65536")
        .set("recorder.flush_interval_ms=5");
    let out = run.run().unwrap();
    let printed = String::from_utf8_lossy(&out.stdout);
    let dir = run.recording.with_extension("");
    assert!(printed.contains(&format!("bag directory: {}", dir.display())), "{printed}");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    files.sort();
    assert!(files.len() >= 3, "{} files in {}", files.len(), dir.display());
    let checked = structure(&files[0], Some(&dir));
    assert!(checked.contains(&format!("bag directory: {} files", files.len())), "{checked}");
    // Each later file carries a record of the same form.
    structure(files.last().unwrap(), None);
    // A file cut short and recovered gets a record of the same form.
    let bytes = std::fs::read(&files[1]).unwrap();
    let cut = dir.join("cut.part");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let recovered = dir.with_file_name("bagrot-recovered.mcap");
    let status = Command::new(fracsim_tests::graph::node_binary("recorder").unwrap())
        .args(["recover", "--force"])
        .arg(&cut)
        .arg(&recovered)
        .status()
        .unwrap();
    assert!(status.success());
    std::fs::remove_file(&cut).unwrap();
    structure(&recovered, None);
    // The recorder killed while writing its last file: that file cut short, metadata.yaml
    // listing only the files before it. `recover DIR OUT_DIR` makes a whole bag of it again.
    let last = files.last().unwrap();
    let bytes = std::fs::read(last).unwrap();
    std::fs::write(last, &bytes[..bytes.len() / 2]).unwrap();
    let closed = fracsim_recorder::rosbag2_metadata::metadata_file_yaml(&[]);
    std::fs::write(dir.join("metadata.yaml"), closed).unwrap();
    let out_dir = dir.with_file_name("bagrot-recovered");
    let out = Command::new(fracsim_tests::graph::node_binary("recorder").unwrap())
        .arg("recover")
        .arg(&dir)
        .arg(&out_dir)
        .output()
        .unwrap();
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{printed}{}", String::from_utf8_lossy(&out.stderr));
    assert!(printed.contains(&format!("metadata.yaml lists {} files", files.len())), "{printed}");
    let first = out_dir.join(files[0].file_name().unwrap());
    let checked = structure(&first, Some(&out_dir));
    assert!(checked.contains(&format!("bag directory: {} files", files.len())), "{checked}");
    // A directory without recordings is refused, naming it, with the usage exit code.
    let empty = dir.with_file_name("bagrot-empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = Command::new(fracsim_tests::graph::node_binary("recorder").unwrap())
        .arg("recover")
        .arg(&empty)
        .arg(dir.with_file_name("bagrot-none"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("bagrot-empty") && stderr.contains("without .mcap files"), "{stderr}");
}
