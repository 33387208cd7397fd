//! Lockstep half-car (seed 000) with the road node played by the test: the steady-state body
//! bounce and pitch at 60 km/h against the frequency response, and determinism.

use std::thread::JoinHandle;

use crate::common::{assert_finished, drain_status, next, scenario, start_sim, BUS_CAPACITY};
use fracsim_dynamics::analysis::frequency_response::half_car_response;
use fracsim_dynamics::analysis::steady_state_amplitude;
use fracsim_dynamics::models::{HalfCarParams, HarmonicRoad};
use fracsim_msgs::{HalfCarState, Message, RoadInput, SimStatus, Time};
use fracsim_transport::local::LocalBus;
use fracsim_transport::Publisher;

/// Ticks the played road node may run ahead of the last state it saw (the scenario default).
const LOOKAHEAD: u64 = 8;

const HALF_CAR: &str =
    "[sim]\nmodel = \"half_car\"\nmode = \"lockstep\"\npace = \"max\"\n[road]\nspeed_kmh = 60.0\n";

/// Plays the road node in lockstep: after state k it publishes RoadInput up to k + LOOKAHEAD
/// (≤ n), from seed 000's harmonic road; returns every state through tick n.
fn road_node(bus: &LocalBus, road: HarmonicRoad, n: u64, step_ns: u64) -> JoinHandle<Vec<HalfCarState>> {
    let mut states = bus.subscriber::<HalfCarState>(HalfCarState::TOPIC).unwrap();
    let mut publisher = bus.publisher::<RoadInput>(RoadInput::TOPIC).unwrap();
    std::thread::spawn(move || {
        let mut seen = Vec::with_capacity(n as usize + 1);
        let mut next_j = 0;
        loop {
            let s = next(&mut states);
            assert_eq!(s.seq, seen.len() as u64);
            seen.push(s);
            while next_j <= (s.seq + LOOKAHEAD).min(n) {
                let stamp = Time::from_tick(next_j, step_ns);
                let [front, rear] = road.sample(stamp.as_secs_f64());
                let sample =
                    RoadInput { stamp, seq: next_j, u1: front.u, u2: rear.u, du1: front.du, du2: rear.du };
                publisher.publish(&sample).unwrap();
                next_j += 1;
            }
            if s.seq == n {
                return seen;
            }
        }
    })
}

/// Runs the half-car for `duration_s` and returns its states and statuses.
fn run_half_car(duration_s: f64) -> (Vec<HalfCarState>, Vec<SimStatus>, HarmonicRoad, u64) {
    let mut sc = scenario(HALF_CAR);
    sc.scenario.duration_s = duration_s;
    let n = sc.ticks();
    let road = HarmonicRoad::new(60.0, HalfCarParams::default().wheelbase_m()).unwrap();
    let bus = LocalBus::new(BUS_CAPACITY);
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    let player = road_node(&bus, road, n, sc.step_ns());
    let sim = start_sim(&sc, &bus);
    let states = player.join().unwrap();
    let summary = sim.join().unwrap();
    assert!(summary.finished && summary.ticks == n, "{summary:?}");
    (states, drain_status(&mut status), road, n)
}

#[test]
fn steady_state_amplitude_at_60_km_h_matches_the_frequency_response() {
    // Bounce, the slowest mode, decays at ≈ 1 1/s: after 7 s its transient is e^(−7) ≈ 1e-3
    // of the start; the window is the last 3 whole road periods (0.9 s each).
    let duration_s = 10.0;
    let (states, statuses, road, n) = run_half_car(duration_s);
    assert_eq!(states.len() as u64, n + 1);
    assert_finished(&statuses, n);
    // Status at 10 Hz: one per 100 ticks, the last of them (tick n) the final one.
    assert_eq!(statuses.len() as u64, n / 100);
    let params = HalfCarParams::default();
    let fr = half_car_response(&params, road.omega_rad_s(), road.amplitude_m, road.rear_delay_s()).unwrap();
    let h = 1e-3;
    let window = 3.0 * road.period_s();
    let y_c: Vec<f64> = states.iter().map(|s| s.y_c).collect();
    let phi: Vec<f64> = states.iter().map(|s| s.phi).collect();
    let a_y = steady_state_amplitude(&y_c, h, window).unwrap();
    let a_phi = steady_state_amplitude(&phi, h, window).unwrap();
    println!("y_C {a_y:.6} (FR {:.6}), phi {a_phi:.6} (FR {:.6})", fr.y_c, fr.phi);
    // The dynamics tests put RK4 + L1 within 1e-3 of the FR; the fast kernel adds its ε = 1e-6
    // class error and the 7 s transient ≈ 1e-3: 2 % (the bound) is ample.
    assert!((a_y / fr.y_c - 1.0).abs() < 0.02, "y_C {a_y} vs FR {}", fr.y_c);
    assert!((a_phi / fr.phi - 1.0).abs() < 0.02, "phi {a_phi} vs FR {}", fr.phi);
    // The state carries the road it was computed with (RoadInput k at tick k ≥ 1) and a body
    // acceleration consistent with the bounce velocity: (dy_c[k+1] − dy_c[k−1]) / 2h ≈ ddy_c[k]
    // to O(h²·|y⁗|) ≈ 1e-6·(ω⁴ of the wheel-hop content) — 1 % of the peak acceleration.
    let peak_acc = states.iter().map(|s| s.ddy_c.abs()).fold(0.0, f64::max);
    for k in (1..states.len() - 1).step_by(97) {
        let [front, rear] = road.sample(states[k].stamp.as_secs_f64());
        assert_eq!((states[k].u1, states[k].u2), (front.u, rear.u), "road of state {k}");
        assert_eq!((states[k].f1, states[k].f2), (0.0, 0.0));
        let central = (states[k + 1].dy_c - states[k - 1].dy_c) / (2.0 * h);
        assert!((central - states[k].ddy_c).abs() < 0.01 * peak_acc, "ddy_c at {k}");
    }
}

#[test]
fn two_lockstep_half_car_runs_are_identical() {
    let (a, ..) = run_half_car(1.0);
    let (b, ..) = run_half_car(1.0);
    assert_eq!(a.len(), b.len());
    // Bit for bit: lockstep has no timing-dependent input.
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x, y);
        assert_eq!(x.y_c.to_bits(), y.y_c.to_bits());
    }
}
