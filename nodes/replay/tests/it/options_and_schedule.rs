//! Pure logic: `--rate` and `--topics` parsing, the deadline of each message, the deadline wait
//! on a mock clock, and the transport configuration from `--scenario` / `--set`.

use std::time::Duration;

use fracsim_replay::schedule::wait_until;
use fracsim_replay::{parse_topics, transport_config, Rate, ReplayError, Schedule, EXIT_INPUT};
use fracsim_transport::clock::{MockClock, MonotonicClock};
use fracsim_transport::config::TransportKind;

#[test]
fn rate_parses_factors_and_max_and_rejects_the_rest() {
    assert_eq!(Rate::parse("1.0").unwrap(), Rate::Factor(1.0));
    assert_eq!(Rate::parse(" 2.5 ").unwrap(), Rate::Factor(2.5));
    assert_eq!(Rate::parse("0").unwrap(), Rate::Max);
    assert_eq!(Rate::parse("max").unwrap(), Rate::Max);
    for bad in ["-1", "nan", "inf", "fast", ""] {
        let e = Rate::parse(bad).err().unwrap_or_else(|| panic!("{bad} accepted"));
        assert_eq!((e.option, e.value.as_str()), ("rate", bad), "{bad}");
        let shown = ReplayError::from(e).to_string();
        assert!(shown.starts_with("--rate"), "{shown}");
    }
}

#[test]
fn deadlines_are_log_time_offsets_over_the_rate() {
    let start = Duration::from_millis(500);
    let t0 = 1_000_000_000_000u64;
    let s = Schedule::new(start, t0, Rate::Factor(2.0));
    // Offsets 0, 1 ms, 2.5 ms of log time at rate 2 → 0, 0.5 ms, 1.25 ms after start, to the ns.
    assert_eq!(s.due(t0), Some(start));
    assert_eq!(s.due(t0 + 1_000_000), Some(start + Duration::from_micros(500)));
    assert_eq!(s.due(t0 + 2_500_000), Some(start + Duration::from_micros(1250)));
    // A log time before the first message (clock stepped back while recording) is due at once.
    assert_eq!(s.due(t0 - 5), Some(start));
    // At rate 0.1 one hour of log time is due ten hours later (no overflow, exact).
    let slow = Schedule::new(start, t0, Rate::Factor(0.1));
    assert_eq!(slow.due(t0 + 3_600_000_000_000), Some(start + Duration::from_secs(36_000)));
    assert_eq!(Schedule::new(start, t0, Rate::Max).due(t0 + 1), None);
}

#[test]
fn the_wait_sleeps_then_spins_to_the_deadline() {
    let clock = MockClock::with_spin_step(100);
    let deadline = Duration::from_millis(30);
    assert!(wait_until(&clock, deadline, || false));
    let now = clock.now();
    // Sleeps stop schedule::SPIN_MARGIN_US short; spins of 100 ns then reach the deadline, overshooting
    // by less than one spin step.
    assert!(now >= deadline && now - deadline < Duration::from_nanos(100), "{now:?}");
    // A stop request ends the wait early, before the deadline.
    let clock = MockClock::new();
    let mut polls = 0;
    assert!(!wait_until(&clock, Duration::from_secs(10), || {
        polls += 1;
        polls > 3
    }));
    assert!(clock.now() < Duration::from_secs(10));
}

#[test]
fn topic_filters_are_absolute_names_each_once() {
    assert_eq!(parse_topics("/a,/b").unwrap(), ["/a", "/b"]);
    assert_eq!(parse_topics(" /fracsim/road , /clock ").unwrap(), ["/fracsim/road", "/clock"]);
    for (bad, why) in [("", "empty"), ("/a,,/b", "empty"), ("a", "absolute"), ("/a,/a", "twice")] {
        let e = parse_topics(bad).err().unwrap_or_else(|| panic!("{bad:?} accepted"));
        assert!(e.to_string().contains(why), "{bad:?}: {e}");
        assert_eq!(e.exit_code(), EXIT_INPUT);
    }
}

#[test]
fn transport_config_takes_the_scenario_section_with_every_override_validated() {
    let default = transport_config(None, &[]).unwrap();
    assert_eq!(default.transports, [TransportKind::Iceoryx2, TransportKind::Ros2]);
    let sets = ["transport.transports=[\"iceoryx2\"]".to_string(), "transport.namespace=\"t7\"".to_string()];
    let c = transport_config(None, &sets).unwrap();
    assert_eq!((c.transports.as_slice(), c.namespace.as_str()), ([TransportKind::Iceoryx2].as_slice(), "t7"));
    // A join line's other settings are taken and validated; only [transport] is used.
    let c = transport_config(None, &["sim.mode=\"realtime\"".to_string(), sets[1].clone()]).unwrap();
    assert_eq!(c.namespace, "t7");
    let e = transport_config(None, &["sim.rate_hz=-5".to_string()]).unwrap_err();
    assert!(e.to_string().contains("rate_hz") && e.exit_code() == EXIT_INPUT, "{e}");
    let e = transport_config(None, &["transport.iceoryx2.subscriber_buffer=0".to_string()]).unwrap_err();
    assert!(e.to_string().contains("subscriber_buffer") && e.exit_code() == EXIT_INPUT, "{e}");
    let e = transport_config(None, &["transport.bogus=1".to_string()]).unwrap_err();
    assert!(e.to_string().contains("bogus"), "{e}");
    // A scenario file's [transport] section.
    let scenario =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch-scripts/scenarios/vdp.toml");
    let c = transport_config(Some(&scenario), &["transport.transports=[\"crossbeam\"]".to_string()]).unwrap();
    assert_eq!(c.transports, [TransportKind::Crossbeam]);
    let e = transport_config(Some(std::path::Path::new("/nonexistent/x.toml")), &[]).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.toml"), "{e}");
}
