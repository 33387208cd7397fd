//! Real time on one time base, through the real graph (run.sh, iceoryx2 + ROS 2): the u₁/u₂ the
//! sim applied at every tick k (recorded in state k) equal the road's sample k — computed here
//! from the closed form, and as recorded from the road node — so the start has no step and the
//! end no freeze; the sim reports every road age 0 and nothing held; a bump reaches the recorded
//! states at its designed tick; a recorded road replayed into a live sim (`fracsim-replay
//! --follow-sim`) is applied sample k at tick k.

use fracsim_msgs::{HalfCarState, RoadInput, SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_FINISHED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_scenario::SimSection;
use fracsim_tests::graph::{kept_time, node_binary, GraphRun};

const STEP_S: f64 = 1e-3;
const SPEED_M_S: f64 = 60.0 / 3.6;
/// The scenario's harmonic road: A = 5 cm, L = 15 m.
const AMPLITUDE_M: f64 = 0.05;
const WAVELENGTH_M: f64 = 15.0;
/// One tick of the harmonic road moves u₁ by up to A·ω·h ≈ 3.5e-4 m: a sample of the
/// neighbouring tick misses this by eight orders of magnitude; the closed form and the road
/// node differ only by rounding (≈1e-17 m).
const SAME_SAMPLE_M: f64 = 1e-12;

/// A DDS domain no other process holds (tests run in parallel processes).
fn domain() -> u16 {
    fracsim_transport::ros2::claim_domain().expect("a free DDS domain")
}

/// u₁, u₂ of seed 000's harmonic road at tick k (rear delayed by the wheelbase, flat before).
fn harmonic(k: u64) -> (f64, f64) {
    let hc = SimSection::default().half_car;
    let delay_s = (hc.a1 + hc.a2) / SPEED_M_S;
    let u = |t: f64| AMPLITUDE_M * (2.0 * std::f64::consts::PI * SPEED_M_S * t / WAVELENGTH_M).sin();
    let t = k as f64 * STEP_S;
    (u(t), if t < delay_s { 0.0 } else { u(t - delay_s) })
}

fn realtime_half_car(tag: &str, duration_s: f64) -> GraphRun {
    GraphRun::new(tag, "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set("transport.transports=[\"iceoryx2\", \"ros2\"]")
        .duration(duration_s)
}

#[test]
fn every_tick_applies_the_road_sample_of_that_tick_from_start_to_end() {
    const DURATION_S: f64 = 3.0;
    let n = (DURATION_S / STEP_S).round() as u64;
    let run = realtime_half_car("rttb", DURATION_S);
    let out = run.command().env("ROS_DOMAIN_ID", domain().to_string()).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "run.sh: {stderr}\n{stdout}");
    let rec = Recording::open(&run.recording).unwrap();
    let states = by_tick::<HalfCarState>(&rec).unwrap();
    let roads = by_tick::<RoadInput>(&rec).unwrap();
    // The recorder may lose a sample to a long VM stall (counted as a gap); the sim may not.
    assert!(states.len() as u64 > n * 95 / 100, "{} of {} states recorded", states.len(), n + 1);
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (n, STATUS_FLAG_FINISHED), "{last:?}");
    let on_time = kept_time(&last);
    // Each tick applies the road sample of that tick; only in a run the VM stalled may a tick
    // hold an earlier sample (the road's came late), never a later one, and each is counted.
    let mut worst = 0.0_f64;
    let mut held = std::collections::BTreeSet::new();
    for s in &states {
        let (u1, u2) = harmonic(s.seq);
        let same = |(a, b): (f64, f64)| (s.u1 - a).abs() < SAME_SAMPLE_M && (s.u2 - b).abs() < SAME_SAMPLE_M;
        if same((u1, u2)) {
            worst = worst.max((s.u1 - u1).abs()).max((s.u2 - u2).abs());
            continue;
        }
        let earlier = (s.seq.saturating_sub(64)..s.seq).any(|j| same(harmonic(j)));
        assert!(
            !on_time && earlier,
            "tick {}: applied ({}, {}), road sample of the tick ({u1}, {u2})",
            s.seq,
            s.u1,
            s.u2
        );
        held.insert(s.seq);
    }
    // The sim counted every held tick the recording shows (and those of states not recorded).
    assert!(held.len() as u64 <= last.road_held, "{} held ticks recorded, status {last:?}", held.len());
    // The same against what the road node published, where it was recorded: bit for bit.
    let mut compared = 0;
    for r in roads.iter().filter(|r| !held.contains(&r.seq)) {
        if let Ok(i) = states.binary_search_by_key(&r.seq, |s| s.seq) {
            assert_eq!((states[i].u1, states[i].u2), (r.u1, r.u2), "tick {}", r.seq);
            compared += 1;
        }
    }
    // The start has no step (state 0 and 1 are the road's first samples) and the end no freeze
    // (the last states move with the road).
    let first = &states[..3];
    assert_eq!(first.iter().map(|s| s.seq).collect::<Vec<_>>(), vec![0, 1, 2]);
    let tail = &states[states.len() - 20..];
    assert_eq!(tail.last().unwrap().seq, n);
    if on_time {
        assert!(compared as u64 > n * 9 / 10, "{compared} ticks compared with recorded road samples");
        assert!(tail.windows(2).all(|w| w[0].u1 != w[1].u1), "the road froze at the end");
        // The sim says so too: every road sample applied at its own tick, none held.
        assert_eq!(
            (last.road_age_max, last.road_held, last.road_lost, last.stale_inputs),
            (0, 0, 0, 0),
            "{last:?}"
        );
        assert!(
            stdout.contains("input /fracsim/road") && stdout.contains("age (ticks) p50 0 / p99 0 / max 0"),
            "{stdout}"
        );
    } else if !held.is_empty() {
        assert_ne!(last.flags & fracsim_msgs::STATUS_FLAG_INPUT_HELD, 0, "held but not flagged: {last:?}");
    }
    eprintln!(
        "realtime half-car: {} states, {compared} compared with recorded road samples, worst |Δu| {worst:.1e} m, \
         {} held",
        states.len(),
        held.len()
    );
}

#[test]
fn a_bump_reaches_the_recorded_states_at_its_designed_tick() {
    // Front wheel meets the bump at 5 m: t = 5 m / (60 km/h) = 0.3 s, tick 300.
    let run = realtime_half_car("rtbump", 1.0)
        .set("road.profile=\"bump\"")
        .set("road.bump.start_m=5.0")
        .set("road.bump.length_m=1.0")
        .set("road.bump.height_m=0.05");
    let out = run.command().env("ROS_DOMAIN_ID", domain().to_string()).output().unwrap();
    assert!(out.status.success(), "run.sh: {}", String::from_utf8_lossy(&out.stderr));
    let rec = Recording::open(&run.recording).unwrap();
    let states = by_tick::<HalfCarState>(&rec).unwrap();
    let designed = (5.0 / SPEED_M_S / STEP_S).round() as i64;
    let arrival = states.iter().find(|s| s.u1 > 0.0).expect("the bump never arrived").seq as i64;
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    // At its designed tick, or later by no more than the road age the sim reported (a late
    // road sample is held, never one from the future).
    let late_by = last.road_age_max as i64;
    assert!(
        arrival >= designed - 1 && arrival <= designed + 1 + late_by,
        "bump under the front wheel at tick {arrival}, designed {designed}, road age max {late_by}"
    );
    // The car answers it, not before: the front wheel is at rest until the bump is under it.
    let moved = states.iter().find(|s| s.y1 != 0.0).expect("the wheel never moved").seq as i64;
    assert!(moved >= arrival && moved <= arrival + 1, "wheel moved at tick {moved}, bump at {arrival}");
    if kept_time(&last) {
        assert_eq!((last.road_age_max, last.road_held), (0, 0), "{last:?}");
    } else if last.road_held > 0 {
        assert_ne!(last.flags & fracsim_msgs::STATUS_FLAG_INPUT_HELD, 0, "held but not flagged: {last:?}");
    }
    eprintln!("bump: designed tick {designed}, in the states at {arrival}, wheel moving at {moved}");
}

#[test]
fn a_recorded_road_replayed_into_a_live_sim_is_applied_at_the_ticks_it_names() {
    // The road of a bump run, recorded...
    let bump = |run: GraphRun| {
        run.set("sim.mode=\"realtime\"")
            .set("road.profile=\"bump\"")
            .set("road.bump.start_m=2.0")
            .set("road.bump.height_m=0.05")
            .duration(1.0)
    };
    let first = bump(GraphRun::new("rtrec", "half-car").unwrap());
    first.run().unwrap();
    let recorded: std::collections::BTreeMap<u64, (f64, f64)> =
        by_tick::<RoadInput>(&Recording::open(&first.recording).unwrap())
            .unwrap()
            .iter()
            .map(|r| (r.seq, (r.u1, r.u2)))
            .collect();
    if recorded.len() != 1001 {
        // Its recorder lost samples to a VM stall (counted in its summary): the test goes on
        // with what was recorded, and the ticks without a sample must hold an earlier one.
        eprintln!("the first run's recording holds {} of its 1001 road samples", recorded.len());
    }
    // ...feeds a second run, started before its sim and following it.
    let second = bump(GraphRun::new("rtfeed", "half-car").unwrap()).external("road");
    let scenario = fracsim_tests::graph::repo_root().join("launch-scripts/scenarios/half-car.toml");
    let mut replay = std::process::Command::new(node_binary("replay").unwrap());
    replay
        .arg(&first.recording)
        .args(["--follow-sim", "--topics", "/fracsim/road", "--scenario"])
        .arg(&scenario);
    for kv in second.transport_sets() {
        replay.arg("--set").arg(kv);
    }
    let replay =
        replay.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    second.run().unwrap();
    let replay_out = replay.wait_with_output().unwrap();
    let replay_stdout = String::from_utf8_lossy(&replay_out.stdout);
    assert!(replay_out.status.success(), "{replay_stdout}\n{}", String::from_utf8_lossy(&replay_out.stderr));
    let rec = Recording::open(&second.recording).unwrap();
    let states = by_tick::<HalfCarState>(&rec).unwrap();
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (1000, STATUS_FLAG_FINISHED), "{last:?}");
    let on_time = kept_time(&last) && recorded.len() == 1001;
    // Every recorded sample went out, none for a tick already past (in a stalled run some
    // were past when due: not sent, counted).
    assert!(replay_stdout.contains("/fracsim/road"), "{replay_stdout}");
    if on_time {
        assert!(
            replay_stdout.contains("1001        0") && replay_stdout.contains("; 0 samples not sent"),
            "{replay_stdout}"
        );
        assert_eq!(states.len(), 1001);
    }
    // Each tick applies the recorded sample of that tick, or (stalled, or not recorded) holds
    // an earlier one; never a later one.
    let mut held = 0u64;
    for s in &states {
        if recorded.get(&s.seq) == Some(&(s.u1, s.u2)) {
            continue;
        }
        let earlier = recorded.range(s.seq.saturating_sub(64)..s.seq).any(|(_, u)| *u == (s.u1, s.u2));
        assert!(
            !on_time && earlier,
            "tick {}: applied ({}, {}), not the recorded sample of the tick nor an earlier one",
            s.seq,
            s.u1,
            s.u2
        );
        held += 1;
    }
    assert!(held <= last.road_held, "{held} ticks held in the recording, status {last:?}");
    if on_time {
        assert_eq!((last.road_age_max, last.road_held), (0, 0), "{last:?}");
    }
}
