//! The whole real-time tick allocates nothing: draining and holding the inputs (road, command,
//! reference), the input accounting and its events (a loss and a resumption happen inside the
//! measured window), the model step, the state, `/clock`-less crossbeam publish and the periodic
//! status. Counted by a global allocator that tallies allocations of the measuring thread while
//! a flag is set; the test plays road and controller between ticks with the flag off.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use crate::common::scenario_with;
use fracsim_msgs::{Command, Message, MsdState, QuarterCarState, Reference, RoadInput, SimStatus, Time};
use fracsim_scenario::Scenario;
use fracsim_sim::SimLoop;
use fracsim_transport::clock::MockClock;
use fracsim_transport::local::LocalBus;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Publisher, Subscriber};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
    }
}

// SAFETY: every method forwards to the system allocator with the caller's arguments unchanged;
// the only addition is a counter increment, which neither allocates nor touches the memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as our caller's (non-zero-size layout), forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with this `layout` (all our allocations are).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged; `ptr`/`layout` came from `System` as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get) - before
}

const STEP_NS: u64 = 1_000_000;
/// Ticks warmed up before counting, then counted.
const WARM: u64 = 300;
const COUNTED: u64 = 2000;

fn realtime(body: &str) -> Scenario {
    let text = format!(
        "[scenario]\nname = \"noalloc\"\nduration_s = 3.0\n[sim]\nmode = \"realtime\"\ninput_lost_ms = 50\n\
         command_timeout_ms = 20\n{body}"
    );
    scenario_with(&text, &[])
}

#[test]
fn the_realtime_quarter_car_tick_with_road_and_command_allocates_nothing() {
    let sc =
        realtime("model = \"quarter_car\"\n[road]\nprofile = \"flat\"\n[controller]\nmode = \"passive\"\n");
    let bus = LocalBus::new(1 << 14);
    let transports = Transports::open("sim", &sc.transport, Some(bus.clone())).unwrap();
    let mut road = bus.publisher::<RoadInput>(RoadInput::TOPIC).unwrap();
    let mut commands = bus.publisher::<Command>(Command::TOPIC).unwrap();
    let mut states = bus.subscriber::<QuarterCarState>(QuarterCarState::TOPIC).unwrap();
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    let mut sim = SimLoop::open(&sc, &transports, MockClock::new()).unwrap();
    let shutdown = Shutdown::manual();
    let sample =
        |j: u64| RoadInput { stamp: Time::from_tick(j, STEP_NS), seq: j, u1: 1e-3, ..Default::default() };
    for j in 0..=32 {
        road.publish(&sample(j)).unwrap();
    }
    commands.publish(&Command { seq: 0, ..Default::default() }).unwrap();
    sim.start(&shutdown).unwrap();
    let mut counted = 0;
    for k in 0..WARM + COUNTED {
        let n = allocations(|| assert!(sim.tick(&shutdown).unwrap()));
        if k >= WARM {
            counted += n;
        }
        let _ = states.try_recv().unwrap();
        while status.try_recv().unwrap().is_some() {}
        // The controller goes silent for 100 ticks inside the counted window (a loss, the
        // safe force, a resumption: events and all).
        if !(WARM + 500..WARM + 600).contains(&k) {
            commands.publish(&Command { seq: k + 1, u1: 1.0, ..Default::default() }).unwrap();
        }
        road.publish(&sample(k + 33)).unwrap();
    }
    let summary = sim.finish(Ok(()), None, std::time::Duration::ZERO, |_, _| {}).unwrap();
    assert_eq!(summary.inputs.command.lost, 1, "{summary:?}");
    assert_eq!(summary.inputs.command.resumed, 1, "{summary:?}");
    assert_eq!(counted, 0, "{counted} allocations in {COUNTED} realtime ticks");
}

#[test]
fn the_realtime_msd_tick_with_command_and_reference_allocates_nothing() {
    let sc = realtime("model = \"msd\"\n[controller]\nmode = \"state_feedback\"\npoles = [-10.0, -10.0]\n");
    let bus = LocalBus::new(1 << 14);
    let transports = Transports::open("sim", &sc.transport, Some(bus.clone())).unwrap();
    let mut commands = bus.publisher::<Command>(Command::TOPIC).unwrap();
    let mut references = bus.publisher::<Reference>(Reference::TOPIC).unwrap();
    let mut states = bus.subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    let mut sim = SimLoop::open(&sc, &transports, MockClock::new()).unwrap();
    let shutdown = Shutdown::manual();
    commands.publish(&Command { seq: 0, ..Default::default() }).unwrap();
    references.publish(&Reference { seq: 0, r: 1.0, ..Default::default() }).unwrap();
    sim.start(&shutdown).unwrap();
    let mut counted = 0;
    for k in 0..WARM + COUNTED {
        let n = allocations(|| assert!(sim.tick(&shutdown).unwrap()));
        if k >= WARM {
            counted += n;
        }
        let s = states.try_recv().unwrap().unwrap();
        assert!(s.y.is_finite());
        commands.publish(&Command { seq: k + 1, u1: 1.0, ..Default::default() }).unwrap();
        references.publish(&Reference { seq: k + 1, r: 1.0, ..Default::default() }).unwrap();
    }
    assert_eq!(counted, 0, "{counted} allocations in {COUNTED} realtime ticks");
}
