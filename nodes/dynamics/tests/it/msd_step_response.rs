//! Seed 001 (DESIGN §4.3): the MSD under Ackermann state feedback u = −K x + N̄ r and in open
//! loop, step metrics checked against the closed forms and, loosely, against the paper's Table 2.

use fracsim_dynamics::analysis::{step_metrics, StepMetrics};
use fracsim_dynamics::control::{ackermann, reference_scaling};
use fracsim_dynamics::models::{Msd, MsdParams};
use nalgebra::{Complex, DMatrix};

/// Paper Table 2 (Simulink): state-feedback rise and settling time, open-loop rise time (s).
const PAPER_SF_RISE_S: f64 = 0.344;
const PAPER_SF_SETTLING_S: f64 = 0.59;
const PAPER_OPEN_LOOP_RISE_S: f64 = 3.36;

/// Root of the increasing function `f` on [lo, hi] by bisection to ~1e-15 s.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Rise (10→90 %) and settling (last entry into ±2 %) of 1 − (1 + t/τ) e^{−t/τ}, which rises
/// monotonically to 1, so settling is its crossing of 0.98.
fn critically_damped_metrics(tau: f64) -> (f64, f64) {
    let y = |t: f64| 1.0 - (1.0 + t / tau) * (-t / tau).exp();
    let at = |level: f64| bisect(|t| y(t) - level, 0.0, 20.0 * tau);
    (at(0.9) - at(0.1), at(0.98))
}

/// Simulates u = −K x + N̄ r (r = 1) on the MSD at step `h`, sampling y at every tick.
fn closed_loop_step(h: f64, t_end: f64) -> (Vec<f64>, Vec<f64>, DMatrix<f64>, f64) {
    let params = MsdParams::default();
    let sys = params.state_space().unwrap();
    let poles = [Complex::new(-10.0, 0.0), Complex::new(-10.0, 0.0)];
    let k = ackermann(&sys.a, &sys.b, &poles).unwrap();
    let n_bar = reference_scaling(&sys, &k).unwrap().n_bar[(0, 0)];
    let mut msd = Msd::new(params, h).unwrap();
    let ticks = (t_end / h).round() as usize;
    let (mut t, mut y) = (Vec::with_capacity(ticks + 1), Vec::with_capacity(ticks + 1));
    for _ in 0..=ticks {
        t.push(msd.time());
        y.push(msd.y());
        let u = -(k[(0, 0)] * msd.y() + k[(0, 1)] * msd.dy()) + n_bar * 1.0;
        msd.step(u).unwrap();
    }
    (t, y, k, n_bar)
}

/// Exact sampled-data (ZOH) closed loop x_{j+1} = (Φ − Γ K) x_j + Γ N̄ r with Φ = e^{Ah},
/// Γ = ∫₀ʰ e^{As} ds B from the exponential of [[A, B], [0, 0]] h.
fn exact_zoh_closed_loop(h: f64, ticks: usize, k: &DMatrix<f64>, n_bar: f64) -> Vec<f64> {
    let sys = MsdParams::default().state_space().unwrap();
    let mut aug = DMatrix::<f64>::zeros(3, 3);
    aug.view_mut((0, 0), (2, 2)).copy_from(&(&sys.a * h));
    aug.view_mut((0, 2), (2, 1)).copy_from(&(&sys.b * h));
    let e = aug.exp();
    let phi = e.view((0, 0), (2, 2)).into_owned();
    let gamma = e.view((0, 2), (2, 1)).into_owned();
    let cl = &phi - &gamma * k;
    let mut x = DMatrix::<f64>::zeros(2, 1);
    let mut y = Vec::with_capacity(ticks + 1);
    for _ in 0..=ticks {
        y.push(x[(0, 0)]);
        x = &cl * &x + &gamma * n_bar;
    }
    y
}

fn metrics(t: &[f64], y: &[f64], final_value: f64) -> (f64, f64, StepMetrics) {
    let m = step_metrics(t, y, final_value).unwrap();
    (m.rise_time_s.unwrap(), m.settling_time_s.unwrap(), m)
}

#[test]
fn state_feedback_step_matches_closed_form() {
    // Closed form with both poles at −10: y = 1 − (1 + 10t) e^{−10t}.
    let (rise_cf, settle_cf) = critically_damped_metrics(0.1);
    eprintln!("closed form: rise {rise_cf:.6} s, settling {settle_cf:.6} s");
    let mut rise_errors = Vec::new();
    for h in [1e-3, 1e-4] {
        let (t, y, k, n_bar) = closed_loop_step(h, 2.0);
        let (rise, settle, m) = metrics(&t, &y, 1.0);
        eprintln!(
            "h = {h:e}: K = [{}, {}], N̄ = {n_bar}, rise {rise:.6} s, settling {settle:.6} s, overshoot {:.3e} %, e_ss {:.3e}",
            k[(0, 0)],
            k[(0, 1)],
            m.overshoot_pct,
            m.steady_state_error
        );
        // The model (RK4 with the force held) reproduces the exact ZOH sampled-data loop: RK4 on a
        // linear system has local error (10h)⁵/120 ≈ 1e-7 at h = 1e-3 times a small y-scale.
        let y_zoh = exact_zoh_closed_loop(h, t.len() - 1, &k, n_bar);
        let worst = y.iter().zip(&y_zoh).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "RK4 vs exact ZOH: {worst:e}");
        // Holding u over a tick delays the loop by ≈ h/2 and perturbs the closed-loop poles by
        // O(10·h) relative, so rise/settling differ from the continuous closed form by O(h)
        // (measured ≈ 0.5h and 0.33h); allow h.
        assert!((rise - rise_cf).abs() < h, "rise {rise} vs {rise_cf}");
        assert!((settle - settle_cf).abs() < h, "settling {settle} vs {settle_cf}");
        rise_errors.push(rise_cf - rise);
        // The continuous loop has no overshoot; the sampled one overshoots by O(h) at most.
        assert!(m.overshoot_pct < 0.5, "overshoot {}", m.overshoot_pct);
        // y(2 s) − 1 = 21 e^{−20} ≈ 4e-8, well below 1e-3.
        assert!(m.steady_state_error.abs() < 1e-3);
    }
    // First order in h: a 10× smaller step gives a 10× smaller error (±20 % for the O(h²) rest).
    let ratio = rise_errors[0] / rise_errors[1];
    assert!((8.0..12.0).contains(&ratio), "error ratio {ratio}");
    // The paper's Simulink numbers (0.344 s, 0.59 s) differ from the exact closed form by 2.4 %
    // and 1.1 % (presumably the coarse output samples of Simulink's variable-step solver read off
    // a plot); 5 % covers that.
    assert!((rise_cf / PAPER_SF_RISE_S - 1.0).abs() < 0.05);
    assert!((settle_cf / PAPER_SF_SETTLING_S - 1.0).abs() < 0.05);
    // The closed form itself: 10→90 % of (1 + t/τ)e^{−t/τ} is 3.3577 τ (solved independently by
    // the fixed-point form t = τ ln((1 + t/τ)/(1 − level))).
    let fixed_point = |level: f64| {
        let mut s = 1.0;
        for _ in 0..200 {
            s = ((1.0 + s) / (1.0 - level)).ln();
        }
        s
    };
    assert!((rise_cf - 0.1 * (fixed_point(0.9) - fixed_point(0.1))).abs() < 1e-12);
}

#[test]
fn open_loop_unit_force_step() {
    // Plant alone, u = 1 N: y = 1 − (1 + t) e^{−t} (double pole at −1), final value 1/k = 1.
    let (rise_cf, settle_cf) = critically_damped_metrics(1.0);
    let h = 1e-3;
    let mut msd = Msd::new(MsdParams::default(), h).unwrap();
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for _ in 0..=15_000 {
        t.push(msd.time());
        y.push(msd.y());
        msd.step(1.0).unwrap();
    }
    let (rise, settle, m) = metrics(&t, &y, 1.0 / msd.params().k);
    eprintln!(
        "open loop: rise {rise:.6} s (closed form {rise_cf:.6}), settling {settle:.6} s ({settle_cf:.6})"
    );
    // With u constant the ZOH is exact, so only RK4 error (~1e-13) and interpolation of the
    // sampled curve (h²|ÿ|/8 / |ẏ| ≈ 1e-7 s) remain.
    assert!((rise - rise_cf).abs() < 1e-6);
    assert!((settle - settle_cf).abs() < 1e-6);
    assert_eq!(m.overshoot_pct, 0.0);
    // Time scaling: open-loop rise is exactly 10× the closed-loop (poles −1 vs −10).
    assert!((rise_cf - 10.0 * critically_damped_metrics(0.1).0).abs() < 1e-9);
    // Paper: 3.36 s.
    assert!((rise / PAPER_OPEN_LOOP_RISE_S - 1.0).abs() < 0.01, "{rise}");
}
