//! The quarter-car LQR design served by the node, the half-car's two-actuator LQR, and the
//! square-wave reference of seed 001 (Figs. 9–10).

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use fracsim_controller::{design, ReferenceGenerator, StopReason};
use fracsim_dynamics::control::eigenvalues;
use fracsim_msgs::{Command, Message, QuarterCarState, SimStatus, Time, STATUS_FLAG_DIVERGED};
use fracsim_scenario::{ReferenceKind, ReferenceSection, Scenario};
use fracsim_transport::local::LocalBus;
use fracsim_transport::lockstep::LockstepInput;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::Publisher;
use nalgebra::DMatrix;

fn scenario(body: &str) -> Scenario {
    let text = format!(
        "[scenario]\nname = \"ctl-test\"\nduration_s = 1.0\n[transport]\ntransports = [\"crossbeam\"]\n{body}"
    );
    Scenario::from_toml_str(&text, Path::new("ctl-test.toml"), &[]).unwrap()
}

#[test]
fn quarter_car_lqr_is_stable_and_the_node_applies_it() {
    let sc = scenario("[sim]\nmodel = \"quarter_car\"\n[controller]\nmode = \"state_feedback\"\n");
    let bus = LocalBus::new(64);
    let mut commands = LockstepInput::new(Command::TOPIC, bus.subscriber::<Command>(Command::TOPIC).unwrap());
    let mut states = bus.publisher::<QuarterCarState>(QuarterCarState::TOPIC).unwrap();
    let mut status = bus.publisher::<SimStatus>(SimStatus::TOPIC).unwrap();
    let (tx, rx) = mpsc::channel();
    let node_sc = sc.clone();
    let node = std::thread::spawn(move || {
        let transports = Transports::open("controller", &node_sc.transport, Some(bus)).unwrap();
        fracsim_controller::run(&node_sc, &transports, &Shutdown::manual(), || tx.send(()).unwrap())
    });
    rx.recv_timeout(Duration::from_secs(10)).unwrap();
    let x = [0.01, -0.002, 0.1, 0.5];
    let state = QuarterCarState {
        stamp: Time::from_tick(3, 1_000_000),
        seq: 3,
        z_s: x[0],
        z_u: x[1],
        dz_s: x[2],
        dz_u: x[3],
        ..Default::default()
    };
    states.publish(&state).unwrap();
    let cmd = commands.wait_for(3, Duration::from_secs(5)).unwrap();
    // A DIVERGED status stops the node as well.
    status.publish(&SimStatus { flags: STATUS_FLAG_DIVERGED, ..SimStatus::default() }).unwrap();
    let summary = node.join().unwrap().unwrap();
    assert_eq!(summary.stop, StopReason::Diverged);
    eprintln!("quarter-car LQR K = {:?}, poles = {:?}", summary.k, summary.closed_loop_poles);

    // Independently: eig(A − B K) of the viscous quarter-car with the summary's K has Re < 0,
    // and matches the poles the node logged (4 simple poles: agreement to ~1e-9 relative).
    let ss = sc.sim.quarter_car.viscous_state_space();
    let a = DMatrix::from_iterator(4, 4, ss.a.iter().copied());
    let b = DMatrix::from_iterator(4, 1, ss.b_force.iter().copied());
    let k = DMatrix::from_row_slice(1, 4, &summary.k[0]);
    let mut poles = eigenvalues("A - B K", &(&a - &b * &k)).unwrap();
    assert_eq!(poles.len(), 4);
    assert!(poles.iter().all(|p| p.re < 0.0), "{poles:?}");
    let mut logged = summary.closed_loop_poles.clone();
    let key = |re: f64, im: f64| (re * 1e6).round() as i64 * 1_000_000 + (im * 1e3).round() as i64;
    poles.sort_by_key(|p| key(p.re, p.im));
    logged.sort_by_key(|p| key(p.0, p.1));
    for (p, q) in poles.iter().zip(&logged) {
        assert!((p.re - q.0).abs() < 1e-6 * p.norm() && (p.im - q.1).abs() < 1e-6 * p.norm(), "{p} vs {q:?}");
    }
    // The vehicle is regulated about 0 (N̄ = 0): u = −K x, summed in state order.
    assert_eq!(summary.n_bar, vec![0.0]);
    let u = 0.0 - k[(0, 0)] * x[0] - k[(0, 1)] * x[1] - k[(0, 2)] * x[2] - k[(0, 3)] * x[3];
    assert_eq!(cmd.u1, u);
    assert_eq!(cmd.u2, 0.0);
}

#[test]
fn half_car_lqr_uses_both_actuators_and_is_stable() {
    let sc = scenario("[sim]\nmodel = \"half_car\"\n[controller]\nmode = \"state_feedback\"\n");
    let law = design(&sc).unwrap();
    let g = law.gains().unwrap();
    assert_eq!((g.k.nrows(), g.k.ncols(), g.method), (2, 8, "lqr"));
    assert!(g.closed_loop_poles.iter().all(|p| p.re < 0.0), "{:?}", g.closed_loop_poles);
    // Front force acts mostly on the front wheel, rear on the rear: K's y₁ and y₂ columns differ.
    assert!(g.k[(0, 2)].abs() > 0.0 && g.k[(1, 3)].abs() > 0.0);
    // Ackermann cannot place a two-input plant: a configuration error naming the field.
    let bad = scenario(
        "[sim]\nmodel = \"half_car\"\n[controller]\nmode = \"state_feedback\"\ndesign = \"ackermann\"\n",
    );
    let e = design(&bad).unwrap_err();
    assert!(e.to_string().starts_with("[controller] design"), "{e}");
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn square_wave_has_its_period_and_levels() {
    // Seed 001 Fig. 9's pulse train between 0 and 1: offset 0.5, amplitude 0.5, period 4 s,
    // starting at 1 s.
    let gen = ReferenceGenerator::new(&ReferenceSection {
        kind: ReferenceKind::Square,
        amplitude: 0.5,
        offset: 0.5,
        start_s: 1.0,
        period_s: 4.0,
    });
    let step_ns = 1_000_000;
    let r: Vec<f64> = (0..=20_000u64).map(|k| gen.at(Time::from_tick(k, step_ns))).collect();
    // Levels: 0 before the start, then only 0 and 1.
    assert!(r[..1000].iter().all(|v| *v == 0.0));
    assert!(r.iter().all(|v| *v == 0.0 || *v == 1.0));
    // Rising edges at 1, 5, 9, 13, 17 s and falling edges at 3, 7, 11, 15, 19 s, to the tick:
    // the switching instants are compared in integer nanoseconds.
    let edges = |from: f64, to: f64| -> Vec<usize> {
        (1..r.len()).filter(|&k| r[k - 1] == from && r[k] == to).collect()
    };
    assert_eq!(edges(0.0, 1.0), vec![1000, 5000, 9000, 13_000, 17_000]);
    assert_eq!(edges(1.0, 0.0), vec![3000, 7000, 11_000, 15_000, 19_000]);
    // Duty cycle 50 %: 8 s high in the 16 s of whole periods from 1 s to 17 s.
    assert_eq!(r[1000..17_000].iter().filter(|v| **v == 1.0).count(), 8000);
    // A step: 0 before start, amplitude from it on.
    let step = ReferenceGenerator::new(&ReferenceSection {
        kind: ReferenceKind::Step,
        amplitude: 2.0,
        offset: 0.0,
        start_s: 0.25,
        period_s: 1.0,
    });
    assert_eq!((step.at_nanos(249_999_999), step.at_nanos(250_000_000)), (0.0, 2.0));
}
