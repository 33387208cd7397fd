//! Real-time inputs on the sim's time base, tick by tick on a mock clock: the sample applied at
//! tick k is the one of tick k when it has arrived; a late one is held and counted, never
//! replaced by a sample of another tick; a silent input is lost and resumes; a publisher that
//! restarts its count at 0 is never applied in place of the tick's own sample; the start waits
//! for tick 0's inputs and fails naming those that never came; a signal ends the run with a
//! STOPPED final status.
//!
//! The test plays road and controller on a crossbeam bus between ticks (single thread: every
//! tick sees exactly what the test sent before it).

use std::time::Duration;

use crate::common::scenario_with;
use fracsim_msgs::{
    Command, Message as _, QuarterCarState, RoadInput, SimStatus, Time, STATUS_FLAGS_FINAL,
    STATUS_FLAG_COMMAND_TIMEOUT, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED, STATUS_FLAG_INPUT_HELD,
    STATUS_FLAG_INPUT_LOST, STATUS_FLAG_STOPPED,
};
use fracsim_scenario::Scenario;
use fracsim_sim::{FinalStatus, NodeError, SimLoop};
use fracsim_transport::clock::MockClock;
use fracsim_transport::local::{LocalBus, LocalPublisher, LocalSubscriber};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Publisher, Subscriber};

const STEP_NS: u64 = 1_000_000;
const BUS: usize = 1 << 15;
/// How far ahead the played road runs (the road node's default lookahead).
const LOOKAHEAD: u64 = 32;

/// Quarter-car, real time, 1 kHz, with a controller: road, command and state topics.
fn scenario(duration_s: f64, extra: &[&str]) -> Scenario {
    let body = format!(
        "[scenario]\nname = \"rt-base\"\nduration_s = {duration_s:?}\n[sim]\nmodel = \"quarter_car\"\n\
         mode = \"realtime\"\n[road]\nprofile = \"flat\"\n[controller]\nmode = \"passive\"\n"
    );
    scenario_with(&body, extra)
}

/// The road sample the test publishes for tick j: u = j mm, so a state's u names its sample.
fn road(j: u64) -> RoadInput {
    RoadInput { stamp: Time::from_tick(j, STEP_NS), seq: j, u1: j as f64 * 1e-3, ..RoadInput::default() }
}

/// The command for state k: f = k N, so a state's f names the command applied.
fn command(k: u64) -> Command {
    Command { stamp: Time::from_tick(k, STEP_NS), seq: k, u1: k as f64, u2: 0.0 }
}

struct Rig {
    sim: SimLoop<MockClock>,
    clock: MockClock,
    road: LocalPublisher<RoadInput>,
    commands: LocalPublisher<Command>,
    states: LocalSubscriber<QuarterCarState>,
    status: LocalSubscriber<SimStatus>,
    shutdown: Shutdown,
}

impl Rig {
    fn new(sc: &Scenario) -> Self {
        let bus = LocalBus::new(BUS);
        let transports = Transports::open("sim", &sc.transport, Some(bus.clone())).unwrap();
        let states = bus.subscriber(QuarterCarState::TOPIC).unwrap();
        let status = bus.subscriber(SimStatus::TOPIC).unwrap();
        let clock = MockClock::new();
        let sim = SimLoop::open(sc, &transports, clock.clone()).unwrap();
        Self {
            sim,
            clock,
            road: bus.publisher(RoadInput::TOPIC).unwrap(),
            commands: bus.publisher(Command::TOPIC).unwrap(),
            states,
            status,
            shutdown: Shutdown::manual(),
        }
    }

    /// Sends road 0..=LOOKAHEAD and command 0 (every input of tick 0, the road ahead as the
    /// road node would send it), starts, and takes state 0.
    fn start_ahead(&mut self) {
        for j in 0..=LOOKAHEAD {
            self.road.publish(&road(j)).unwrap();
        }
        self.commands.publish(&command(0)).unwrap();
        assert!(self.sim.start(&self.shutdown).unwrap(), "tick 0's inputs were all there");
        assert_eq!(self.next_state().seq, 0);
    }

    fn next_state(&mut self) -> QuarterCarState {
        self.states.try_recv().unwrap().expect("the tick published its state")
    }

    fn statuses(&mut self) -> Vec<SimStatus> {
        let mut out = Vec::new();
        while let Some(s) = self.status.try_recv().unwrap() {
            out.push(s);
        }
        out
    }

    fn finish(self) -> (fracsim_sim::Summary, SimStatus, Option<FinalStatus>) {
        let Rig { sim, mut status, .. } = self;
        let mut fin = None;
        let summary = sim.finish(Ok(()), None, Duration::ZERO, |f, _| fin = Some(*f)).unwrap();
        let mut last = None;
        while let Ok(Some(s)) = status.try_recv() {
            last = Some(s);
        }
        (summary, last.expect("final status"), fin)
    }
}

#[test]
fn every_tick_applies_its_own_samples_when_they_arrive_in_time() {
    let sc = scenario(0.5, &[]);
    let n = sc.ticks();
    let mut rig = Rig::new(&sc);
    rig.start_ahead();
    for k in 0..n {
        assert!(rig.sim.tick(&rig.shutdown).unwrap());
        let s = rig.next_state();
        // State k+1 holds road k+1 and the force of command k: both their own ticks'.
        assert_eq!((s.seq, s.u, s.f), (k + 1, (k + 1) as f64 * 1e-3, k as f64), "tick {k}");
        rig.commands.publish(&command(k + 1)).unwrap();
        if k + LOOKAHEAD < n {
            rig.road.publish(&road(k + LOOKAHEAD + 1)).unwrap();
        }
    }
    let (summary, last, fin) = rig.finish();
    assert_eq!(fin, Some(FinalStatus::Finished { tick: n }));
    assert_eq!(last.flags & (STATUS_FLAG_FINISHED | STATUS_FLAG_INPUT_HELD), STATUS_FLAG_FINISHED);
    assert_eq!((last.road_age_max, last.road_held, last.command_age_max, last.command_held), (0, 0, 0, 0));
    assert_eq!((last.stale_inputs, summary.stale_inputs, summary.inputs.road.late), (0, 0, 0));
}

#[test]
fn a_late_road_sample_is_held_and_counted_then_the_tick_after_it_arrives_is_exact() {
    let sc = scenario(0.2, &[]);
    let n = sc.ticks();
    let mut rig = Rig::new(&sc);
    // Road 0..=50 except 20..=24 (they come late); commands on time.
    for j in (0..=50).filter(|j| !(20..=24).contains(j)) {
        rig.road.publish(&road(j)).unwrap();
    }
    rig.commands.publish(&command(0)).unwrap();
    rig.sim.start(&rig.shutdown).unwrap();
    rig.next_state();
    let mut us = vec![0.0];
    for k in 0..n {
        rig.sim.tick(&rig.shutdown).unwrap();
        us.push(rig.next_state().u);
        rig.commands.publish(&command(k + 1)).unwrap();
        if k == 21 {
            // 20..=24 arrive now: 20, 21 and 22 are past; 23 and 24 in time for their ticks.
            for j in 20..=24 {
                rig.road.publish(&road(j)).unwrap();
            }
        }
        if k + 51 <= n {
            rig.road.publish(&road(k + 51)).unwrap();
        }
    }
    let mm = |j: u64| j as f64 * 1e-3;
    // Ticks 20, 21, 22 hold road 19 (zero-order hold), never road 25 of the future.
    assert_eq!(&us[18..26], &[mm(18), mm(19), mm(19), mm(19), mm(19), mm(23), mm(24), mm(25)]);
    let (_, last, _) = rig.finish();
    assert_ne!(last.flags & STATUS_FLAG_INPUT_HELD, 0, "{last:?}");
    // Held at steps 19→20, 20→21, 21→22 (ages 1, 2, 3); 20, 21 (and 22, due at that step)
    // arrived after their ticks.
    assert_eq!((last.road_held, last.road_age_max, last.road_late, last.stale_inputs), (3, 3, 3, 3));
    // Three held ticks of 200 are 1.5 %: the 99th percentile is the first of them.
    assert_eq!((last.road_age_p50, last.road_age_p99), (0, 1));
    assert_eq!((last.road_lost, last.command_held), (0, 0));
}

#[test]
fn a_silent_controller_is_lost_zeroed_and_picked_up_again_at_the_right_ticks() {
    // 100 ms to lost, 50 ms to the safe force 0.
    let sc = scenario(1.0, &["sim.input_lost_ms=100", "sim.command_timeout_ms=50"]);
    let n = sc.ticks();
    let mut rig = Rig::new(&sc);
    rig.start_ahead();
    let mut forces = vec![0.0];
    // The controller answers states up to 300, is away until state 600, then answers again —
    // a restarted controller answering the states it sees.
    for k in 0..n {
        rig.sim.tick(&rig.shutdown).unwrap();
        forces.push(rig.next_state().f);
        let s = k + 1;
        if !(301..600).contains(&s) {
            rig.commands.publish(&command(s)).unwrap();
        }
        if k + LOOKAHEAD < n {
            rig.road.publish(&road(k + LOOKAHEAD + 1)).unwrap();
        }
    }
    // While it is away, command 300 is held until the timeout, then the force is 0.
    assert_eq!(forces[301], 300.0);
    assert!(forces[352..=600].iter().all(|&f| f == 0.0));
    assert!(forces[340..352].iter().all(|&f| f == 300.0 || f == 0.0));
    // Command 600 (answering state 600) is applied at step 600 → 601: state 601.
    assert_eq!(&forces[600..604], &[0.0, 600.0, 601.0, 602.0]);
    let statuses = rig.statuses();
    let during = statuses.iter().find(|s| s.seq == 500).unwrap();
    assert_ne!(during.flags & STATUS_FLAG_COMMAND_TIMEOUT, 0, "{during:?}");
    assert_eq!((during.command_lost, during.command_resumed), (1, 0));
    let (summary, last, _) = rig.finish();
    assert_eq!(last.flags & STATUS_FLAG_COMMAND_TIMEOUT, 0, "{last:?}");
    assert_ne!(last.flags & STATUS_FLAG_INPUT_LOST, 0, "{last:?}");
    assert_eq!((last.command_lost, last.command_resumed, last.command_held), (1, 1, 299));
    // Ages while away grow to 299 (tick 599 holds command 300).
    assert_eq!(last.command_age_max, 299);
    assert!(summary.command_timeout_ticks >= 240 && summary.command_timeout_ticks <= 250, "{summary:?}");
}

#[test]
fn a_publisher_counting_from_0_again_is_never_applied_in_place_of_the_ticks_own_sample() {
    let sc = scenario(0.6, &[]);
    let n = sc.ticks();
    let mut rig = Rig::new(&sc);
    rig.start_ahead();
    let mut us = vec![0.0];
    for k in 0..n {
        rig.sim.tick(&rig.shutdown).unwrap();
        us.push(rig.next_state().u);
        rig.commands.publish(&command(k + 1)).unwrap();
        let j = k + LOOKAHEAD + 1;
        if j <= 300 {
            rig.road.publish(&road(j)).unwrap();
        } else if k >= 400 {
            // A road restarted on a clock of its own: seq from 0 again, one per tick.
            rig.road.publish(&road(k - 400)).unwrap();
        }
    }
    // After road 300 the sim holds it: nothing of the new stream names a tick ahead.
    assert!(us[301..].iter().all(|&u| u == 0.3), "{:?}", &us[298..310]);
    let (_, last, _) = rig.finish();
    assert_eq!((last.road_lost, last.road_resumed), (1, 1));
    assert_eq!(last.road_held, n - 300);
    assert!(last.road_late >= 199, "{last:?}");
}

#[test]
fn the_start_waits_for_tick_0s_inputs_and_fails_naming_those_that_never_came() {
    let sc = scenario(1.0, &["sim.start_timeout_ms=200"]);
    let mut rig = Rig::new(&sc);
    // Only the command comes: the start waits its whole 200 ms (mock time), then fails naming
    // the road, which never came.
    rig.commands.publish(&command(0)).unwrap();
    let t0 = rig.clock.now_ns();
    let e = rig.sim.start(&rig.shutdown).unwrap_err();
    assert!(rig.clock.now_ns() - t0 >= 200_000_000);
    let text = e.to_string();
    assert!(text.contains("no /fracsim/road sample for tick 0 within sim.start_timeout_ms = 200"), "{text}");
    assert_eq!(e.exit_code(), 1);
    let Rig { sim, mut status, .. } = rig;
    let mut fin = None;
    let failed = sim.finish(Err(e), None, Duration::ZERO, |f, _| fin = Some(*f));
    assert!(matches!(failed, Err(NodeError::StartTimeout { .. })), "{failed:?}");
    assert_eq!(fin, Some(FinalStatus::Failed { tick: 0 }));
    let last = std::iter::from_fn(|| status.try_recv().ok().flatten()).last().unwrap();
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (0, STATUS_FLAG_FAILED));
}

#[test]
fn a_signal_during_the_start_ends_the_run_stopped_at_tick_0() {
    let sc = scenario(1.0, &[]);
    let mut rig = Rig::new(&sc);
    rig.shutdown.request();
    assert!(!rig.sim.start(&rig.shutdown).unwrap(), "the start gives way to the signal");
    let Rig { sim, mut status, .. } = rig;
    let mut fin = None;
    let summary = sim.finish(Ok(()), Some(15), Duration::ZERO, |f, _| fin = Some(*f)).unwrap();
    assert_eq!(fin, Some(FinalStatus::Stopped { tick: 0, of: 1000, signal: Some(15) }));
    assert_eq!(summary.final_status.exit_code(), 143);
    let last = std::iter::from_fn(|| status.try_recv().ok().flatten()).last().unwrap();
    assert_eq!(
        (last.seq, last.flags & (STATUS_FLAG_STOPPED | STATUS_FLAG_FINISHED)),
        (0, STATUS_FLAG_STOPPED)
    );
}

#[test]
fn a_stop_right_after_a_periodic_status_sends_the_final_one_with_the_same_tick() {
    // 1 kHz, status at 10 Hz: tick 100's periodic status is out when the signal comes.
    let sc = scenario(1.0, &[]);
    let mut rig = Rig::new(&sc);
    rig.start_ahead();
    for _ in 0..100 {
        rig.sim.tick(&rig.shutdown).unwrap();
    }
    rig.shutdown.request();
    let Rig { sim, mut status, .. } = rig;
    sim.finish(Ok(()), Some(15), Duration::ZERO, |_, _| {}).unwrap();
    let sent: Vec<(u64, u32)> = std::iter::from_fn(|| status.try_recv().ok().flatten())
        .map(|s| (s.seq, s.flags & (STATUS_FLAG_STOPPED | STATUS_FLAG_FINISHED)))
        .collect();
    // The one repeat of a seq the contract allows (msgs/msg/SimStatus.msg): the final last.
    assert_eq!(sent, [(100, 0), (100, STATUS_FLAG_STOPPED)]);
}

#[test]
fn the_start_takes_inputs_that_arrive_while_it_waits() {
    let sc = scenario(0.1, &[]);
    let mut rig = Rig::new(&sc);
    // Only road 0 and 1 and command 0 are needed for the first step.
    rig.road.publish(&road(0)).unwrap();
    rig.road.publish(&road(1)).unwrap();
    rig.commands.publish(&command(0)).unwrap();
    assert!(rig.sim.start(&rig.shutdown).unwrap());
    rig.next_state();
    rig.sim.tick(&rig.shutdown).unwrap();
    let s = rig.next_state();
    assert_eq!((s.seq, s.u, s.f), (1, 1e-3, 0.0));
}
