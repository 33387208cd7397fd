//! Allocations on the real-time path, counted by a global allocator that tallies allocations made
//! on the measuring thread while a flag is set.
//!
//! - crossbeam ports, the fan-out / merge facade, the fixed-rate clock and lockstep waits: none.
//! - ROS 2 ports on the caller's side (queue hand-off, including discarding the oldest sample of
//!   a full queue, and timed receives): none; the DDS threads allocate on their own.
//! - iceoryx2 0.10 itself heap-allocates one small `Arc` per loaned sample
//!   (`SampleMutUninit::new` → `ChunkMutSharedState::new`); its safe API offers no way around it.
//!   Our iceoryx2 ports must add nothing on top: the same count as raw iceoryx2.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Duration;

use fracsim_msgs::HalfCarState;
use fracsim_transport::clock::{FixedRateClock, MockClock, OverrunPolicy};
use fracsim_transport::config::{TransportConfig, TransportKind};
use fracsim_transport::iox::{IoxNode, IoxService};
use fracsim_transport::lockstep::LockstepInput;
use fracsim_transport::ports::Transports;
use fracsim_transport::ros2::{Ros2Node, TopicQos};
use fracsim_transport::{Publisher, Subscriber};
use iceoryx2::prelude::{NodeBuilder, ServiceName};

struct Counting;

// Per thread, so tests running in parallel (each measuring on its own thread) do not count
// each other's allocations.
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

/// Allocations made by `n` calls of `f` on this thread.
fn allocations(n: u64, f: &mut dyn FnMut(u64)) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    COUNTING.with(|c| c.set(true));
    for i in 0..n {
        f(i);
    }
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get) - before
}

fn state(seq: u64) -> HalfCarState {
    HalfCarState { seq, y_c: seq as f64, ..HalfCarState::default() }
}

const N: u64 = 1000;

#[test]
fn crossbeam_facade_clock_and_lockstep_do_not_allocate() {
    let cfg = TransportConfig::with_transports(&[TransportKind::Crossbeam]);
    let t = Transports::open("fracsim_noalloc", &cfg, None).unwrap();
    let mut publ = t.publisher::<HalfCarState>("/noalloc/local").unwrap();
    let mut sub = t.subscriber::<HalfCarState>("/noalloc/local").unwrap();
    let lock_sub = t.local().unwrap().subscriber::<HalfCarState>("/noalloc/local").unwrap();
    let mut lockstep = LockstepInput::new("/noalloc/local", lock_sub);
    let mut clock = FixedRateClock::new(
        MockClock::new(),
        Duration::from_millis(1),
        Duration::from_micros(100),
        OverrunPolicy::Skip,
    )
    .unwrap();
    let mut received = 0;
    let count = allocations(N, &mut |seq| {
        let tick = clock.wait();
        publ.publish(&state(tick.index)).unwrap();
        received += u64::from(sub.try_recv().unwrap().is_some_and(|m| m.seq == seq));
        received += u64::from(lockstep.wait_for(seq, Duration::ZERO).is_ok_and(|m| m.seq == seq));
    });
    assert_eq!(count, 0, "allocations on the real-time path");
    assert_eq!(received, 2 * N, "every step delivered to both subscribers");
}

#[test]
fn our_iceoryx2_ports_allocate_no_more_than_raw_iceoryx2() {
    let ns = format!("noalloc-{}", std::process::id());
    // Raw iceoryx2, same service flavour and capacities as ours.
    let node = NodeBuilder::new().create::<IoxService>().unwrap();
    let name: ServiceName = format!("{ns}/raw").as_str().try_into().unwrap();
    let svc = node
        .service_builder(&name)
        .publish_subscribe::<HalfCarState>()
        .subscriber_max_buffer_size(64)
        .open_or_create()
        .unwrap();
    let raw_pub = svc.publisher_builder().create().unwrap();
    let raw_sub = svc.subscriber_builder().buffer_size(64).create().unwrap();
    // Ours.
    let ours = IoxNode::new("fracsim_noalloc", &ns, &Default::default()).unwrap();
    let mut our_pub = ours.publisher::<HalfCarState>("/ours").unwrap();
    let mut our_sub = ours.subscriber::<HalfCarState>("/ours").unwrap();
    // Warm-up: the first send connects to the subscriber.
    raw_pub.send_copy(state(0)).unwrap();
    our_pub.publish(&state(0)).unwrap();
    while raw_sub.receive().unwrap().is_some() {}
    while our_sub.try_recv().unwrap().is_some() {}

    let mut got = (0, 0);
    let raw = allocations(N, &mut |seq| {
        raw_pub.loan_uninit().unwrap().write_payload(state(seq)).send().unwrap();
        got.0 += u64::from(raw_sub.receive().unwrap().is_some_and(|s| s.payload().seq == seq));
    });
    let our = allocations(N, &mut |seq| {
        our_pub.publish(&state(seq)).unwrap();
        got.1 += u64::from(our_sub.try_recv().unwrap().is_some_and(|m| m.seq == seq));
    });
    assert_eq!(got, (N, N));
    eprintln!(
        "allocations per send+receive: raw iceoryx2 {}, ours {}",
        raw as f64 / N as f64,
        our as f64 / N as f64
    );
    assert_eq!(our, raw, "our ports add allocations on top of iceoryx2");
    // Upstream's count (1 Arc per loan, measured): flag it if it ever grows.
    assert!(raw <= 2 * N, "iceoryx2 allocates {raw} times for {N} messages");
}

#[test]
fn ros2_publish_and_timed_receive_do_not_allocate_on_the_caller() {
    let domain = fracsim_transport::ros2::claim_domain().unwrap();
    let node = Ros2Node::with_domain("noalloc", domain).unwrap();
    // A small queue, so a tight loop also takes the full-queue path (discard the oldest).
    let mut publ = node.create_publisher::<HalfCarState>("/noalloc/ros2", TopicQos::STATE, 8).unwrap();
    let mut sub = node.create_subscriber::<HalfCarState>("/noalloc/ros2", TopicQos::STATE, 64).unwrap();
    assert!(publ.wait_for_subscriptions(1, Duration::from_secs(3)));
    let mut timed = 0;
    let count = allocations(N, &mut |seq| {
        publ.publish(&state(seq)).unwrap();
        while let Some(t) = sub.try_recv_timed().unwrap() {
            timed += u64::from(t.send_time_ns.is_some());
        }
    });
    assert_eq!(count, 0, "allocations on the caller's side of the ROS 2 ports (full queue)");
    assert!(publ.dropped() > 0, "the loop never filled the 8-sample queue: path not exercised");
    // Paced, so samples do arrive and the timed receive path is measured too.
    assert!(sub.wait_for_publishers(1, Duration::from_secs(3)));
    let count = allocations(50, &mut |seq| {
        publ.publish(&state(N + seq)).unwrap();
        std::thread::sleep(Duration::from_millis(2));
        while let Some(t) = sub.try_recv_timed().unwrap() {
            timed += u64::from(t.send_time_ns.is_some());
        }
    });
    assert_eq!(count, 0, "allocations on the caller's side of the ROS 2 ports (paced)");
    assert!(timed > 0, "nothing received: the timed receive path was not exercised");
    eprintln!(
        "ROS 2: {N} publishes, {} discarded from the full queue, {timed} timed receives",
        publ.dropped()
    );
}
