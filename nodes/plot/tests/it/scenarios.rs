//! Every shipped scenario file loads and validates, and the paper's overrides are accepted.

use std::path::{Path, PathBuf};

use fracsim_scenario::{ModelKind, NodeKind, Scenario};

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch-scripts/scenarios")
}

fn load(name: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load(&scenarios_dir().join(format!("{name}.toml")), &o)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The scenario set the issue asks for.
const EXPECTED: [&str; 9] = [
    "msd-open-loop",
    "msd-state-feedback",
    "msd-pid",
    "msd-square-wave",
    "half-car",
    "quarter-car-passive",
    "quarter-car-active",
    "vdp",
    "third-order",
];

#[test]
fn every_scenario_file_loads_and_is_named_after_its_file() {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(scenarios_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let sc = Scenario::load(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        assert_eq!(sc.scenario.name, stem, "{}", path.display());
        found.push(stem);
    }
    for name in EXPECTED {
        assert!(found.iter().any(|f| f == name), "missing scenario {name}");
    }
}

#[test]
fn graphs_and_settable_parameters() {
    let hc = load("half-car", &["road.speed_kmh=25", "sim.mode=realtime"]);
    assert_eq!(hc.road.speed_kmh, 25.0);
    // In real time the live view comes first (its port may be taken: then nothing has started).
    assert_eq!(
        fracsim_scenario::plan::start_order(&hc),
        vec![NodeKind::Foxglove, NodeKind::Recorder, NodeKind::Road, NodeKind::Sim]
    );
    let quiet = load("half-car", &["sim.mode=realtime", "foxglove.enabled=false"]);
    assert_eq!(
        fracsim_scenario::plan::start_order(&quiet),
        vec![NodeKind::Recorder, NodeKind::Road, NodeKind::Sim]
    );
    let vdp = load("vdp", &["sim.vdp.mu=2", "sim.vdp.gamma=0.95"]);
    assert_eq!((vdp.sim.vdp.mu, vdp.sim.vdp.gamma), (2.0, 0.95));
    // The paper's GL step h = 0.005 s is one tick.
    assert!((vdp.sim.vdp.h - 0.005).abs() < 1e-15);
    assert_eq!(fracsim_scenario::plan::start_order(&vdp), vec![NodeKind::Recorder, NodeKind::Sim]);
    let sf = load("msd-state-feedback", &[]);
    assert_eq!(sf.sim.model, ModelKind::Msd);
    assert_eq!(
        fracsim_scenario::plan::start_order(&sf),
        vec![NodeKind::Recorder, NodeKind::Controller, NodeKind::Sim]
    );
    let active = load("quarter-car-active", &[]);
    assert_eq!(
        fracsim_scenario::plan::start_order(&active),
        vec![NodeKind::Recorder, NodeKind::Controller, NodeKind::Road, NodeKind::Sim]
    );
}

#[test]
fn a_bad_value_names_the_node_section_and_field() {
    let path = scenarios_dir().join("half-car.toml");
    let e = Scenario::load(&path, &["sim.half_car.m1=-80".to_string()]).unwrap_err();
    assert_eq!(fracsim_plot::node_of_error(&e), "sim");
    let text = e.to_string();
    assert!(text.contains("sim.half_car") && text.contains("m1"), "{text}");
    let e = Scenario::load(&path, &["road.speed_kmh=0".to_string()]).unwrap_err();
    assert_eq!(fracsim_plot::node_of_error(&e), "road");
}
