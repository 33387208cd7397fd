//! The controller node run in-process over the crossbeam transport, with the test playing the sim
//! (integrating the MSD of nodes/dynamics) on the same LocalBus: seed 001's gains, the exact
//! feedback law, the closed-loop step responses, the quarter-car LQR and the square wave.

use std::path::Path;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use fracsim_controller::{ControllerSummary, NodeError, StopReason};
use fracsim_dynamics::analysis::step_metrics::step_metrics;
use fracsim_dynamics::models::{Msd, MsdParams};
use fracsim_msgs::{Command, Message, MsdState, Reference, SimStatus, Time, STATUS_FLAG_FINISHED};
use fracsim_scenario::Scenario;
use fracsim_transport::local::LocalBus;
use fracsim_transport::local::LocalSubscriber;
use fracsim_transport::lockstep::LockstepInput;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::Publisher;
use nalgebra::DMatrix;

const STEP_NS: u64 = 1_000_000;
const STEP_S: f64 = 1e-3;
const WAIT: Duration = Duration::from_secs(5);

fn scenario(duration_s: f64, body: &str) -> Scenario {
    let text = format!(
        "[scenario]\nname = \"ctl-test\"\nduration_s = {duration_s:?}\n[transport]\ntransports = [\"crossbeam\"]\n{body}"
    );
    Scenario::from_toml_str(&text, Path::new("ctl-test.toml"), &[]).unwrap()
}

/// The test's side of the graph: state publisher, command/reference inputs, status publisher.
struct Sim<S: fracsim_msgs::Message> {
    states: fracsim_transport::local::LocalPublisher<S>,
    commands: LockstepInput<Command, LocalSubscriber<Command>>,
    references: LockstepInput<Reference, LocalSubscriber<Reference>>,
    status: fracsim_transport::local::LocalPublisher<SimStatus>,
    node: JoinHandle<Result<ControllerSummary, NodeError>>,
}

impl<S: fracsim_msgs::Message> Sim<S> {
    fn start(sc: &Scenario) -> Self {
        let bus = LocalBus::new(4096);
        let commands = LockstepInput::new(Command::TOPIC, bus.subscriber(Command::TOPIC).unwrap());
        let references = LockstepInput::new(Reference::TOPIC, bus.subscriber(Reference::TOPIC).unwrap());
        let states = bus.publisher::<S>(S::TOPIC).unwrap();
        let status = bus.publisher::<SimStatus>(SimStatus::TOPIC).unwrap();
        let (tx, rx) = mpsc::channel();
        let sc = sc.clone();
        let node = std::thread::spawn(move || {
            let transports = Transports::open("controller", &sc.transport, Some(bus)).unwrap();
            fracsim_controller::run(&sc, &transports, &Shutdown::manual(), || tx.send(()).unwrap())
        });
        rx.recv_timeout(Duration::from_secs(10)).unwrap();
        Self { states, commands, references, status, node }
    }

    /// Publishes `state` and returns the reference and command for its tick.
    fn exchange(&mut self, state: S) -> (Reference, Command) {
        let k = fracsim_msgs::Message::seq(&state);
        self.states.publish(&state).unwrap();
        (self.references.wait_for(k, WAIT).unwrap(), self.commands.wait_for(k, WAIT).unwrap())
    }

    fn finish(mut self) -> ControllerSummary {
        self.status.publish(&SimStatus { flags: STATUS_FLAG_FINISHED, ..SimStatus::default() }).unwrap();
        let summary = self.node.join().unwrap().unwrap();
        assert_eq!(summary.stop, StopReason::Finished);
        summary
    }
}

fn msd_state(k: u64, y: f64, dy: f64) -> MsdState {
    MsdState { stamp: Time::from_tick(k, STEP_NS), seq: k, y, dy, ..MsdState::default() }
}

/// Step response of the node's loop around the MSD (h = 1 ms), r = 1 from t = 0: (t, y).
fn msd_loop(controller: &str, duration_s: f64) -> ((Vec<f64>, Vec<f64>), ControllerSummary) {
    let sc = scenario(duration_s, &format!("[sim]\nmodel = \"msd\"\n[controller]\n{controller}\n[controller.reference]\nkind = \"step\"\namplitude = 1.0\n"));
    let mut sim = Sim::<MsdState>::start(&sc);
    let mut msd = Msd::new(MsdParams::default(), STEP_S).unwrap();
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for k in 0..=sc.ticks() {
        t.push(msd.time());
        y.push(msd.y());
        let (r, cmd) = sim.exchange(msd_state(k, msd.y(), msd.dy()));
        assert_eq!(r.r, 1.0);
        msd.step(cmd.u1).unwrap();
    }
    ((t, y), sim.finish())
}

#[test]
fn msd_gains_are_seed_001s_and_the_command_is_the_feedback_law() {
    let sc = scenario(1.0, "[sim]\nmodel = \"msd\"\n[controller]\nmode = \"state_feedback\"\n[controller.reference]\nkind = \"step\"\namplitude = 0.75\nstart_s = 0.5\n");
    let mut sim = Sim::<MsdState>::start(&sc);
    let states = [msd_state(0, 0.5, -0.25), msd_state(499, 0.1, 0.3), msd_state(500, -0.3, 1.7)];
    let answers: Vec<_> = states.iter().map(|s| sim.exchange(*s)).collect();
    let summary = sim.finish();
    // Ackermann for poles −10, −10 on A = [[0, 1], [−1, −2]], B = [0, 1]ᵀ: K = [100 − 1, 20 − 2];
    // N̄ = 1/(C (B K − A)⁻¹ B) = 100. The 2×2 LU solve is exact to a few ulps of 100.
    assert_eq!(summary.k.len(), 1);
    assert!(
        (summary.k[0][0] - 99.0).abs() < 1e-10 && (summary.k[0][1] - 18.0).abs() < 1e-10,
        "{:?}",
        summary.k
    );
    assert!((summary.n_bar[0] - 100.0).abs() < 1e-10, "{:?}", summary.n_bar);
    for (p_re, p_im) in &summary.closed_loop_poles {
        // A double pole is sensitive: eigenvalue error ~ √(ε·‖A‖) ≈ 1e-7.
        assert!((p_re + 10.0).abs() < 1e-6 && p_im.abs() < 1e-6, "{p_re} {p_im}");
    }
    // The step reference switches at its start (0.5 s = tick 500), and every command is
    // u = N̄ r − K₀ y − K₁ ẏ with the summary's gains, bit for bit.
    for (state, (r, cmd)) in states.iter().zip(&answers) {
        let want_r = if state.seq >= 500 { 0.75 } else { 0.0 };
        assert_eq!((r.r, r.seq, r.stamp), (want_r, state.seq, state.stamp));
        let u = summary.n_bar[0] * want_r - summary.k[0][0] * state.y - summary.k[0][1] * state.dy;
        assert_eq!(cmd.u1, u);
        assert_eq!((cmd.u2, cmd.seq, cmd.stamp), (0.0, state.seq, state.stamp));
    }
    assert_eq!(summary.commands, 3);
}

/// `reference_gain = "unity"` (seed 001's Fig. 6): the same K, the reference unscaled, so the
/// command is u = r − K·x.
#[test]
fn unity_reference_gain_leaves_the_reference_unscaled() {
    let sc = scenario(1.0, "[sim]\nmodel = \"msd\"\n[controller]\nmode = \"state_feedback\"\nreference_gain = \"unity\"\n[controller.reference]\nkind = \"step\"\namplitude = 1.0\n");
    let mut sim = Sim::<MsdState>::start(&sc);
    let (_, cmd) = sim.exchange(msd_state(0, 0.5, -0.25));
    let summary = sim.finish();
    assert_eq!(summary.n_bar, vec![1.0]);
    assert!(
        (summary.k[0][0] - 99.0).abs() < 1e-10 && (summary.k[0][1] - 18.0).abs() < 1e-10,
        "{:?}",
        summary.k
    );
    assert_eq!(cmd.u1, 1.0 - summary.k[0][0] * 0.5 + summary.k[0][1] * 0.25);
}

/// 10–90 % rise time of y = 1 − (1 + ω t) e^{−ω t} (double pole at −ω), by bisection.
fn double_pole_rise_s(omega: f64) -> f64 {
    let level = |target: f64| {
        let (mut lo, mut hi) = (0.0_f64, 20.0_f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if 1.0 - (1.0 + mid) * (-mid).exp() < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    (level(0.9) - level(0.1)) / omega
}

#[test]
fn msd_state_feedback_closed_loop_rises_in_0_336_s_without_overshoot() {
    let ((t, y), summary) = msd_loop("mode = \"state_feedback\"", 2.0);
    let m = step_metrics(&t, &y, 1.0).unwrap();
    let rise = m.rise_time_s.unwrap();
    let want = double_pole_rise_s(10.0);
    eprintln!(
        "state feedback: rise {rise:.5} s (closed form {want:.5} s), overshoot {:.4} %, e_ss {:.2e}",
        m.overshoot_pct, m.steady_state_error
    );
    // The sampled loop (zero-order hold, h = 1 ms) moves the closed-loop poles by O(ω²h²) and
    // delays the response by about h/2: the rise time stays within 2 ms of the closed form 0.3358 s.
    assert!((want - 0.3358).abs() < 1e-4);
    assert!((rise - want).abs() < 2e-3, "{rise} vs {want}");
    assert!(m.overshoot_pct < 0.5, "{}", m.overshoot_pct);
    // N̄ = 100 removes the steady-state error (the slowest mode e^{−10 t}(1 + 10 t) at 2 s is 4e-8).
    assert!(m.steady_state_error.abs() < 1e-3, "{}", m.steady_state_error);
    assert_eq!(summary.commands, 2001);
}

/// The continuous PID loop (parallel PID with derivative filter N on the error, MSD m = k = 1,
/// d = 2): states [y, ẏ, ∫e, x_f, r] propagated exactly by the matrix exponential.
fn continuous_pid_overshoot_pct(kp: f64, ki: f64, kd: f64, n: f64) -> f64 {
    let kdn = kd * n;
    #[rustfmt::skip]
    let aug = DMatrix::from_row_slice(5, 5, &[
        0.0,             1.0,  0.0, 0.0,  0.0,
        -kp - kdn - 1.0, -2.0, ki,  -kdn, kp + kdn,
        -1.0,            0.0,  0.0, 0.0,  1.0,
        -n,              0.0,  0.0, -n,   n,
        0.0,             0.0,  0.0, 0.0,  0.0,
    ]);
    let phi = (aug * 1e-4).exp();
    let mut x = DMatrix::from_row_slice(5, 1, &[0.0, 0.0, 0.0, 0.0, 1.0]);
    let mut peak: f64 = 0.0;
    for _ in 0..50_000 {
        x = &phi * &x;
        peak = peak.max(x[(0, 0)]);
    }
    100.0 * (peak - 1.0)
}

#[test]
fn msd_pid_closed_loop_overshoots_13_5_percent() {
    let ((t, y), summary) = msd_loop("mode = \"pid\"", 5.0);
    assert!(summary.k.is_empty());
    let m = step_metrics(&t, &y, 1.0).unwrap();
    let continuous = continuous_pid_overshoot_pct(10.0, 5.0, 2.0, 100.0);
    eprintln!(
        "pid: overshoot {:.4} % (continuous loop {continuous:.4} %), rise {:?}",
        m.overshoot_pct, m.rise_time_s
    );
    // Seed 001, Table 2 (Simulink): 13.5 %; the continuous filtered loop gives it to 0.1 %-pt.
    assert!((continuous - 13.5).abs() < 0.1, "{continuous}");
    // At h = 1 ms the first-order pieces (forward-Euler integral, backward-Euler filter with
    // N h = 0.1, held force) shift the peak by O(N h) of the derivative kick's share.
    assert!((m.overshoot_pct - continuous).abs() < 0.5, "{} vs {continuous}", m.overshoot_pct);
    // Against the paper's rounded 13.5 %: its ±0.05 rounding plus the same discretisation.
    assert!((m.overshoot_pct - 13.5).abs() < 0.3, "{}", m.overshoot_pct);
}
