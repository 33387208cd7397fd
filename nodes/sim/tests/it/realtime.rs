//! Realtime mode on the system clock: when the controller goes silent its last command is held,
//! the force goes to 0 after `sim.command_timeout_ms`, and the status says so (timeout flag, the
//! command counted lost). The tick-by-tick rules are in realtime_time_base.rs.

use crate::common::{drain_status, next, scenario, start_sim, BUS_CAPACITY};
use fracsim_msgs::{Command, Message, MsdState, Reference, SimStatus, STATUS_FLAG_COMMAND_TIMEOUT};
use fracsim_transport::local::LocalBus;
use fracsim_transport::Publisher;

/// The played controller answers states up to this tick with u1 = FORCE_N, then stops.
const LAST_ANSWERED: u64 = 100;
const FORCE_N: f64 = 5.0;

#[test]
fn silent_controller_gives_zero_force_and_timeout_flag() {
    let sc = scenario(
        // The controller is silent for 80 % of the run: past the default held budget (50 %),
        // which would end the run at tick 250; this test is about what happens meanwhile, on a
        // machine shared with other tests (`count`: missed deadlines do not end it either).
        "[sim]\nmodel = \"msd\"\nmode = \"realtime\"\ncommand_timeout_ms = 50\noverload = \"count\"\n\
         [controller]\nmode = \"open_loop\"\n",
    );
    let mut sc = sc;
    sc.scenario.duration_s = 0.5;
    let n = sc.ticks();
    let bus = LocalBus::new(BUS_CAPACITY);
    let mut states = bus.subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    let mut commands = bus.publisher::<Command>(Command::TOPIC).unwrap();
    let mut references = bus.publisher::<Reference>(Reference::TOPIC).unwrap();
    let player = std::thread::spawn(move || {
        let mut seen = Vec::new();
        loop {
            let s = next(&mut states);
            seen.push(s);
            if s.seq <= LAST_ANSWERED {
                references.publish(&Reference { stamp: s.stamp, seq: s.seq, r: FORCE_N }).unwrap();
                commands.publish(&Command { stamp: s.stamp, seq: s.seq, u1: FORCE_N, u2: 0.0 }).unwrap();
            }
            if s.seq == n {
                return seen;
            }
        }
    });
    let sim = start_sim(&sc, &bus);
    let seen = player.join().unwrap();
    let summary = sim.join().unwrap();
    println!("{summary:?}");
    assert!(summary.finished && summary.ticks == n);
    // While the controller answers, the force it sends is applied (state k shows the force of
    // tick k−1, which used the newest command).
    assert!(seen.iter().filter(|s| s.seq <= LAST_ANSWERED).any(|s| s.u == FORCE_N));
    // 50 ms (50 ticks) after the last command the force is 0 for good; 250 ticks leave room for
    // VM stalls of a few tens of ms (DESIGN §8) before tick 400.
    for s in seen.iter().filter(|s| s.seq >= 400) {
        assert_eq!(s.u, 0.0, "force at tick {}", s.seq);
    }
    assert!(summary.command_timeout_ticks >= 100 && summary.command_timeout_ticks < n);
    let statuses = drain_status(&mut status);
    let last = statuses.last().unwrap();
    assert_ne!(last.flags & STATUS_FLAG_COMMAND_TIMEOUT, 0, "{last:?}");
    // Realtime: the deadlines never let the run go faster than its simulated time (a slow
    // machine makes it longer, which is not asserted), and a tick without its own command
    // counts as held.
    assert!(summary.wall_s >= 0.5 * 0.999, "{summary:?}");
    assert!(last.rtf <= 1.0 + 1e-3, "{last:?}");
    assert!(last.stale_inputs >= n - LAST_ANSWERED - 10, "{last:?}");
    assert_eq!((last.command_lost, last.command_resumed), (1, 0), "{last:?}");
}
