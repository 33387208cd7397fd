//! The soak's two-minute version (`launch-scripts/soak.sh` runs an hour): quarter-car-active in
//! real time while its road and controller are killed and started again every ~20 s, Foxglove
//! clients come and go and the recording rotates. Every restart is picked up within a second,
//! the inputs applied at every tick agree with the holds the status counted, nothing is missing
//! outside the restarts' gaps, and no node's memory or descriptors grow.

use fracsim_tests::graph::{bin_dir, node_binary};

#[test]
fn two_minutes_of_restarts_live_clients_and_rotation_lose_nothing_uncounted() {
    let dir = std::env::temp_dir().join(format!("fracsim-soak-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("soak.json");
    let out = std::process::Command::new(node_binary("soak").unwrap())
        .args(["--duration", "120", "--restart-every", "20", "--client-every", "25", "--rotate", "40"])
        .arg("--bin-dir")
        .arg(bin_dir())
        .arg("--out-dir")
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    eprintln!("{stdout}");
    let written = std::fs::read_to_string(&json);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(out.status.success(), "{stderr}\n{stdout}");
    let report: serde_json::Value = serde_json::from_str(&written.unwrap()).unwrap();
    let restarts = report["restarts"].as_u64().unwrap();
    assert!(restarts >= 3, "{restarts} restarts in 2 min");
    let pickups = report["pickups"].as_array().unwrap();
    assert_eq!(pickups.len() as u64, restarts);
    for p in pickups {
        assert!(p["pickup_ms"].as_f64().unwrap() < 1000.0, "{p}");
    }
    assert!(report["clients"].as_u64().unwrap() >= 2, "{report}");
    assert!(report["files"].as_array().unwrap().len() >= 3, "the recording rotated: {report}");
    assert_eq!(report["accounting"]["states"].as_u64(), Some(120_001));
}
