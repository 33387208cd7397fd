//! A bad scenario is reported with the file, section, field and value; good ones load with
//! their defaults and overrides.

use std::path::Path;

use fracsim_scenario::{ModelKind, NodeKind, Scenario};

const HALF_CAR: &str = r#"
[scenario]
name = "half-car"
duration_s = 10.0

[sim]
model = "half_car"

[road]
profile = "harmonic"
speed_kmh = 60.0
"#;

fn load(text: &str, overrides: &[&str]) -> Result<Scenario, String> {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(text, Path::new("scenarios/test.toml"), &overrides).map_err(|e| e.to_string())
}

#[test]
fn defaults_and_overrides() {
    let s = load(HALF_CAR, &["road.speed_kmh=25", "sim.mode=realtime", "sim.half_car.alpha=0.7"]).unwrap();
    assert_eq!(s.sim.model, ModelKind::HalfCar);
    assert_eq!(s.road.speed_kmh, 25.0);
    assert_eq!(s.sim.half_car.alpha, 0.7);
    assert_eq!(s.sim.half_car.m, 1395.0, "untouched parameters keep seed 000's Table 1");
    assert_eq!(s.ticks(), 10_000);
    assert_eq!(s.step_ns(), 1_000_000);
    // Real time: the live view too, unless it is turned off.
    assert_eq!(s.nodes(), vec![NodeKind::Sim, NodeKind::Road, NodeKind::Recorder, NodeKind::Foxglove]);
    let off = load(HALF_CAR, &["sim.mode=realtime", "foxglove.enabled=false"]).unwrap();
    assert_eq!(off.nodes(), vec![NodeKind::Sim, NodeKind::Road, NodeKind::Recorder]);
    let vdp =
        load("[scenario]\nname = \"vdp\"\nduration_s = 1.0\n[sim]\nmodel = \"vdp\"\nrate_hz = 200.0\n", &[])
            .unwrap();
    assert!((vdp.sim.vdp.h - 0.005).abs() < 1e-15, "the VdP step follows the tick");
    assert_eq!(vdp.nodes(), vec![NodeKind::Sim, NodeKind::Recorder]);
    // A step pinned to another value names the tick it must equal.
    let text = "[scenario]\nname = \"vdp\"\nduration_s = 1.0\n[sim]\nmodel = \"vdp\"\nrate_hz = 200.0\n";
    let pinned = load(text, &["sim.vdp.h=0.002"]).unwrap_err();
    assert!(pinned.contains("h = 0.002") && pinned.contains("(0.005 s at 200 Hz)"), "{pinned}");
}

#[test]
fn errors_name_file_section_field_and_value() {
    let unknown = load(HALF_CAR, &["sim.half_car.mass=3"]).unwrap_err();
    assert!(unknown.contains("scenarios/test.toml") && unknown.contains("mass"), "{unknown}");
    let invalid = load(HALF_CAR, &["sim.half_car.m1=-80"]).unwrap_err();
    assert!(
        invalid.contains("scenarios/test.toml") && invalid.contains("[sim.half_car] m1 = -80"),
        "{invalid}"
    );
    let rate = load(HALF_CAR, &["sim.rate_hz=0"]).unwrap_err();
    assert!(rate.contains("[sim] rate_hz = 0"), "{rate}");
    let linger = load(HALF_CAR, &["sim.linger_ms=20000"]).unwrap_err();
    assert!(linger.contains("[sim] linger_ms = 20000"), "{linger}");
    let speed = load(HALF_CAR, &["road.speed_kmh=-5"]).unwrap_err();
    assert!(speed.contains("[road] speed_kmh = -5"), "{speed}");
    let mode = load(HALF_CAR, &["sim.mode=fast"]).unwrap_err();
    assert!(mode.contains("fast") && mode.contains("realtime"), "{mode}");
    let ctl = load(HALF_CAR, &["controller.mode=pid"]).unwrap_err();
    assert!(ctl.contains("[controller] mode"), "{ctl}");
    let bad_set = load(HALF_CAR, &["road.speed_kmh"]).unwrap_err();
    assert!(bad_set.contains("--set road.speed_kmh"), "{bad_set}");
    let out = load(HALF_CAR, &["recorder.out=\"x.txt\""]).unwrap_err();
    assert!(out.contains("[recorder] out = x.txt"), "{out}");
    let syntax = load("[scenario\nname=1", &[]).unwrap_err();
    assert!(syntax.contains("scenarios/test.toml") && syntax.contains("line"), "{syntax}");
    let missing = Scenario::load(Path::new("/nonexistent/scenario.toml"), &[]).unwrap_err().to_string();
    assert!(missing.contains("/nonexistent/scenario.toml"), "{missing}");
}

#[test]
fn iceoryx2_delivery_follows_the_mode_unless_set() {
    use fracsim_transport_config::IoxDelivery;
    let delivery = |sets: &[&str]| load(HALF_CAR, sets).unwrap().transport.iceoryx2.delivery;
    // Lockstep must not lose a sample to a slow recorder; real time must never wait for one.
    assert_eq!(delivery(&[]), Some(IoxDelivery::Backpressure));
    assert_eq!(delivery(&["sim.mode=realtime"]), Some(IoxDelivery::OverwriteOldest));
    assert_eq!(
        delivery(&["transport.iceoryx2.delivery=overwrite_oldest"]),
        Some(IoxDelivery::OverwriteOldest),
        "an explicit setting wins"
    );
    let e = load(HALF_CAR, &["transport.iceoryx2.delivery=block"]).unwrap_err();
    assert!(e.contains("delivery") && e.contains("block"), "{e}");
    let e = load(HALF_CAR, &["transport.iceoryx2.backpressure_timeout_ms=0"]).unwrap_err();
    assert!(e.contains("transport.iceoryx2.backpressure_timeout_ms"), "{e}");
}

#[test]
fn a_setting_changed_while_running_is_checked_as_a_file_is() {
    let s = load(HALF_CAR, &["sim.mode=realtime"]).unwrap();
    let faster = s.with_set("road.speed_kmh", "40.0").unwrap();
    assert_eq!(faster.road.speed_kmh, 40.0);
    let mut back = faster.clone();
    back.road.speed_kmh = s.road.speed_kmh;
    assert_eq!(back, s, "nothing else changes");
    let bad = s.with_set("road.speed_kmh", "-1.0").unwrap_err().to_string();
    assert!(bad.contains("speed_kmh") && bad.contains("-1"), "{bad}");
    let wrong = s.with_set("road.speed_kmh", "[1.0]").unwrap_err().to_string();
    assert!(wrong.contains("speed_kmh"), "{wrong}");
}

#[test]
fn the_live_view_binds_an_ip_address_or_localhost() {
    let at = |host: &str| load(HALF_CAR, &[&format!("foxglove.host=\"{host}\"")]);
    assert!(at("127.0.0.1").is_ok() && at("0.0.0.0").is_ok() && at("::").is_ok() && at("localhost").is_ok());
    let bad = at("rig.local").unwrap_err().to_string();
    assert!(bad.contains("[foxglove] host = rig.local") && bad.contains("IP address or localhost"), "{bad}");
    let port = load(HALF_CAR, &["foxglove.port=70000"]).unwrap_err().to_string();
    assert!(port.contains("foxglove.port"), "{port}");
}

#[test]
fn parameter_changes_are_a_topic_only_of_graphs_with_parameters_over_ros2() {
    use fracsim_msgs::{Message, ParameterChange};
    use fracsim_scenario::graph::graph_topics;
    let has = |body: &str, sets: &[&str]| {
        let s = load(body, sets).unwrap();
        graph_topics(&s).contains(&ParameterChange::TOPIC)
    };
    let ros2 = "transport.transports=[\"iceoryx2\", \"ros2\"]";
    assert!(has(HALF_CAR, &[ros2]), "the road's speed");
    assert!(!has(HALF_CAR, &["transport.transports=[\"iceoryx2\"]"]), "no ROS 2, no parameter services");
    let msd = |mode: &str| {
        format!("[scenario]\nname = \"m\"\nduration_s = 1.0\n[sim]\nmodel = \"msd\"\n[controller]\nmode = \"{mode}\"\n")
    };
    assert!(has(&msd("state_feedback"), &[ros2]) && has(&msd("pid"), &[ros2]));
    assert!(!has(&msd("open_loop"), &[ros2]), "an open-loop controller has nothing to tune");
}
