//! The road node run in-process over the crossbeam transport, with the test playing the sim on the
//! same LocalBus: the lookahead protocol (both modes follow the sim's states), the published
//! values against the profiles' closed forms, a realtime start mid-run and a stall, and stopping
//! on a FINISHED status or a signal.

use std::f64::consts::PI;
use std::path::Path;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use fracsim_dynamics::road::{Iso8608Params, Iso8608Road, RoadClass, RoadProfile};
use fracsim_msgs::{
    HalfCarState, Message, QuarterCarState, RoadInput, SimStatus, Time, STATUS_FLAG_FINISHED,
};
use fracsim_road::{NodeError, RoadSummary, StopReason};
use fracsim_scenario::Scenario;
use fracsim_transport::local::LocalBus;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Publisher, Subscriber};

const STEP_NS: u64 = 1_000_000;
const STEP_S: f64 = 1e-3;

fn scenario(body: &str) -> Scenario {
    scenario_for(0.2, body)
}

fn scenario_for(duration_s: f64, body: &str) -> Scenario {
    let text = format!(
        "[scenario]\nname = \"road-test\"\nduration_s = {duration_s:?}\n[transport]\ntransports = [\"crossbeam\"]\n{body}"
    );
    Scenario::from_toml_str(&text, Path::new("road-test.toml"), &[]).unwrap()
}

/// Starts the node on `bus`; returns once its ports are open.
fn start(
    scenario: &Scenario,
    bus: &LocalBus,
    shutdown: &Shutdown,
) -> JoinHandle<Result<RoadSummary, NodeError>> {
    let (tx, rx) = mpsc::channel();
    let (scenario, bus, shutdown) = (scenario.clone(), bus.clone(), shutdown.clone());
    let handle = std::thread::spawn(move || {
        let transports = Transports::open("road", &scenario.transport, Some(bus)).unwrap();
        fracsim_road::run(&scenario, &transports, &shutdown, || tx.send(()).unwrap())
    });
    rx.recv_timeout(Duration::from_secs(10)).unwrap();
    handle
}

fn finish(bus: &LocalBus) {
    let mut status = bus.publisher::<SimStatus>(SimStatus::TOPIC).unwrap();
    status.publish(&SimStatus { flags: STATUS_FLAG_FINISHED, ..SimStatus::default() }).unwrap();
}

/// Everything received within `wait`.
fn drain<S: Subscriber<RoadInput>>(sub: &mut S, wait: Duration) -> Vec<RoadInput> {
    let mut got = Vec::new();
    let start = Instant::now();
    while start.elapsed() < wait {
        if let Some(m) = sub.recv_timeout(Duration::from_millis(2)).unwrap() {
            got.push(m);
        }
    }
    got
}

#[test]
fn lockstep_honours_the_lookahead_and_publishes_the_harmonic_road() {
    let sc = scenario(
        "[sim]\nmodel = \"half_car\"\n[road]\nprofile = \"harmonic\"\nspeed_kmh = 60.0\nlookahead_ticks = 8\n",
    );
    let (n, lookahead) = (sc.ticks(), sc.road.lookahead_ticks);
    assert_eq!(n, 200);
    let bus = LocalBus::new(4096);
    let mut road = bus.subscriber::<RoadInput>(RoadInput::TOPIC).unwrap();
    let mut states = bus.publisher::<HalfCarState>(HalfCarState::TOPIC).unwrap();
    let shutdown = Shutdown::manual();
    let node = start(&sc, &bus, &shutdown);

    // Before any state: nothing (the sim may not be subscribed yet), however long we wait.
    let first = drain(&mut road, Duration::from_millis(100));
    assert!(first.is_empty(), "published before the sim's first state: {first:?}");
    let mut all = first;
    for k in 0..=n {
        states
            .publish(&HalfCarState { seq: k, stamp: Time::from_tick(k, STEP_NS), ..Default::default() })
            .unwrap();
        // The sample lookahead ahead of the state just published must come...
        let want = (k + lookahead).min(n);
        while all.last().map(|m| m.seq) != Some(want) {
            let m = road.recv_timeout(Duration::from_secs(5)).unwrap().expect("road sample");
            // ...and none beyond it: the node cannot have seen a state we did not publish.
            assert!(m.seq <= k + lookahead, "sample {} published with last state {k}", m.seq);
            all.push(m);
        }
    }
    finish(&bus);
    let summary = node.join().unwrap().unwrap();
    assert_eq!(summary.stop, StopReason::Finished);
    assert_eq!(summary.published, n + 1);
    assert_eq!(summary.last_seq, Some(n));
    assert_eq!(summary.max_lead_ticks, lookahead as i64);
    assert_eq!(all.len() as u64, n + 1);

    // Values: u1 = A sin(ω t), u2 = u1(t − τ) (0 before τ), ω = 2π v/L, τ = (a1 + a2)/v, at
    // t_j = j·h. Rounding of ω·t (|ω t| ≤ 1.4) and of A·sin: well under 1e-15 m; 1e-14 allows
    // for the different evaluation order of τ.
    let (a, l, v) = (0.05, 15.0, 60.0 / 3.6);
    let tau = (sc.sim.half_car.a1 + sc.sim.half_car.a2) / v;
    let w = 2.0 * PI * v / l;
    for (j, m) in all.iter().enumerate() {
        let t = j as f64 * STEP_S;
        assert_eq!(m.seq, j as u64);
        assert_eq!(m.stamp, Time::from_tick(j as u64, STEP_NS));
        let (u2, du2) =
            if t < tau { (0.0, 0.0) } else { (a * (w * (t - tau)).sin(), a * w * (w * (t - tau)).cos()) };
        assert!((m.u1 - a * (w * t).sin()).abs() < 1e-14, "u1 at {j}");
        assert!((m.du1 - a * w * (w * t).cos()).abs() < 1e-13, "du1 at {j}");
        assert!((m.u2 - u2).abs() < 1e-14 && (m.du2 - du2).abs() < 1e-13, "u2 at {j}");
    }
}

#[test]
fn iso8608_quarter_car_equals_the_profile_and_stops_on_a_signal() {
    let sc = scenario(
        "[sim]\nmodel = \"quarter_car\"\n[road]\nprofile = \"iso8608\"\nspeed_kmh = 50.0\nlookahead_ticks = 4\n\
         [road.iso8608]\nclass = \"D\"\nseed = 7\nharmonics = 200\n",
    );
    let n = sc.ticks();
    let bus = LocalBus::new(4096);
    let mut road = bus.subscriber::<RoadInput>(RoadInput::TOPIC).unwrap();
    let mut states = bus.publisher::<QuarterCarState>(QuarterCarState::TOPIC).unwrap();
    let shutdown = Shutdown::manual();
    let node = start(&sc, &bus, &shutdown);
    let mut got = Vec::new();
    for k in 0..=n {
        states.publish(&QuarterCarState { seq: k, ..Default::default() }).unwrap();
        while got.len() as u64 <= (k + 4).min(n) {
            got.push(road.recv_timeout(Duration::from_secs(5)).unwrap().expect("road sample"));
        }
    }
    // The exact profile (the quarter-car has one wheel: zero wheelbase, u2 = u1). The ticker
    // advances phasors by rotation, equal to the exact sum to ~1e-13 m (its documented drift
    // bound over 1000 ticks); 1e-11 m / 1e-10 m/s leave room for the 200-term sums.
    let exact = Iso8608Road::new(Iso8608Params {
        class: RoadClass::D,
        seed: 7,
        harmonics: 200,
        speed_m_s: 50.0 / 3.6,
        wheelbase_m: 0.0,
        ..Iso8608Params::default()
    })
    .unwrap();
    let mut peak: f64 = 0.0;
    for (j, m) in got.iter().enumerate() {
        let s = exact.sample(j as f64 * STEP_S);
        assert!((m.u1 - s.u1).abs() < 1e-11 && (m.du1 - s.du1).abs() < 1e-10, "tick {j}: {m:?} vs {s:?}");
        assert!((m.u2 - m.u1).abs() < 1e-11);
        peak = peak.max(m.u1.abs());
    }
    // A class-D road at 50 km/h moves the wheel by millimetres within 0.2 s (through the fade-in):
    // the comparison is not between two zero signals.
    assert!(peak > 1e-4, "{peak}");
    shutdown.request();
    let summary = node.join().unwrap().unwrap();
    assert_eq!(summary.stop, StopReason::Signal);
    assert_eq!(summary.published, n + 1);
}

/// Plays the sim's state stream: publishes a state with `seq`.
fn state(states: &mut impl Publisher<QuarterCarState>, seq: u64) {
    states
        .publish(&QuarterCarState { seq, stamp: Time::from_tick(seq, STEP_NS), ..Default::default() })
        .unwrap();
}

#[test]
fn realtime_follows_the_sims_ticks_from_wherever_it_starts_and_never_sends_a_past_tick() {
    // 10 s of ticks: the sim is "at" tick 5000 when the road starts (a restart mid-run).
    let sc = scenario_for(
        10.0,
        "[sim]\nmodel = \"quarter_car\"\nmode = \"realtime\"\n[road]\nprofile = \"step\"\nlookahead_ticks = 16\n\
         [road.step]\nstart_s = 5.01\nrise_s = 0.0\nheight_m = 0.02\n",
    );
    let bus = LocalBus::new(4096);
    let mut road = bus.subscriber::<RoadInput>(RoadInput::TOPIC).unwrap();
    let mut states = bus.publisher::<QuarterCarState>(QuarterCarState::TOPIC).unwrap();
    let shutdown = Shutdown::manual();
    let node = start(&sc, &bus, &shutdown);
    // Nothing before the first state: the road does not run on a clock of its own.
    assert!(drain(&mut road, Duration::from_millis(100)).is_empty());
    state(&mut states, 5000);
    let first = drain(&mut road, Duration::from_millis(300));
    // The sim's next step needs road 5001: 5001..=5000 + lookahead, in order, nothing past.
    let seqs: Vec<u64> = first.iter().map(|m| m.seq).collect();
    assert_eq!(seqs, (5001..=5016).collect::<Vec<_>>());
    // Every sample is the profile at its own tick's time: the step (at 5.01 s) is in sample
    // 5010 on, not a tick earlier.
    for m in &first {
        let want = if m.seq >= 5010 { 0.02 } else { 0.0 };
        assert_eq!((m.u1, m.stamp), (want, Time::from_tick(m.seq, STEP_NS)), "{m:?}");
    }
    // One state more, one sample more.
    state(&mut states, 5001);
    assert_eq!(
        drain(&mut road, Duration::from_millis(200)).iter().map(|m| m.seq).collect::<Vec<_>>(),
        vec![5017]
    );
    // The sim ran on 200 ticks while the road was not looking (a stall): it skips to the tick
    // the sim needs next instead of sending 183 samples for ticks already stepped past.
    state(&mut states, 5200);
    let after = drain(&mut road, Duration::from_millis(300));
    assert_eq!(after.iter().map(|m| m.seq).collect::<Vec<_>>(), (5201..=5216).collect::<Vec<_>>());
    finish(&bus);
    let summary = node.join().unwrap().unwrap();
    assert_eq!(summary.stop, StopReason::Finished);
    assert_eq!((summary.first_seq, summary.skipped, summary.max_lead_ticks), (Some(5001), 5200 - 5017, 16));
}

#[test]
fn a_model_without_a_road_is_a_configuration_error() {
    let sc = scenario("[sim]\nmodel = \"msd\"\n[controller]\nmode = \"passive\"\n");
    let bus = LocalBus::new(16);
    let transports = Transports::open("road", &sc.transport, Some(bus)).unwrap();
    let err = fracsim_road::run(&sc, &transports, &Shutdown::manual(), || {}).unwrap_err();
    assert_eq!(err.exit_code(), 2);
    assert!(err.to_string().contains("[sim] model = msd"), "{err}");
}
