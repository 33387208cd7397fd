//! PID baseline of seed 001 (Kp = 10, Ki = 5, Kd = 2) on the MSD, derivative filter, anti-windup
//! and parameter validation.

use fracsim_dynamics::analysis::step_metrics;
use fracsim_dynamics::control::{AntiWindup, ControlError, DerivativeOn, Pid, PidParams};
use fracsim_dynamics::models::{Msd, MsdParams};
use nalgebra::DMatrix;

/// Paper Table 2, PID column: rise (s), settling (s), overshoot (%).
const PAPER_PID_RISE_S: f64 = 0.442;
const PAPER_PID_SETTLING_S: f64 = 2.46;
const PAPER_PID_OVERSHOOT_PCT: f64 = 13.5;

/// Unit-feedback step r = 1 of the discrete PID on the MSD, sampled every tick for `t_end` s.
fn pid_step(params: PidParams, h: f64, t_end: f64) -> (Vec<f64>, Vec<f64>) {
    let mut pid = Pid::new(params).unwrap();
    let mut msd = Msd::new(MsdParams::default(), h).unwrap();
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for _ in 0..=(t_end / h).round() as usize {
        t.push(msd.time());
        y.push(msd.y());
        let u = pid.update(1.0, msd.y(), h).unwrap();
        msd.step(u).unwrap();
    }
    (t, y)
}

/// The continuous loop (parallel PID with filter N, derivative on error, MSD m = k = 1, d = 2),
/// states [y, ẏ, ∫e, x_f] with D = Kd N (e − x_f), ẋ_f = N (e − x_f), propagated exactly by the
/// matrix exponential of the augmented system at spacing `dt`.
fn continuous_pid_step(p: &PidParams, dt: f64, t_end: f64) -> (Vec<f64>, Vec<f64>) {
    let (kp, ki, kd, n) = (p.kp, p.ki, p.kd, p.filter_n);
    let kdn = kd * n;
    #[rustfmt::skip]
    let aug = DMatrix::from_row_slice(5, 5, &[
        0.0,               1.0,  0.0, 0.0,  0.0,
        -kp - kdn - 1.0,   -2.0, ki,  -kdn, kp + kdn,
        -1.0,              0.0,  0.0, 0.0,  1.0,
        -n,                0.0,  0.0, -n,   n,
        0.0,               0.0,  0.0, 0.0,  0.0,
    ]);
    let phi = (aug * dt).exp();
    let mut x = DMatrix::from_row_slice(5, 1, &[0.0, 0.0, 0.0, 0.0, 1.0]);
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for i in 0..=(t_end / dt).round() as usize {
        t.push(i as f64 * dt);
        y.push(x[(0, 0)]);
        x = &phi * &x;
    }
    (t, y)
}

#[test]
fn seed_001_pid_baseline_reproduces_table_2() {
    let params = PidParams::default();
    let (tc, yc) = continuous_pid_step(&params, 1e-4, 10.0);
    let reference = step_metrics(&tc, &yc, 1.0).unwrap();
    let h = 1e-4;
    let (t, y) = pid_step(params, h, 10.0);
    let m = step_metrics(&t, &y, 1.0).unwrap();
    let (rise, settle) = (m.rise_time_s.unwrap(), m.settling_time_s.unwrap());
    let (rise_c, settle_c) = (reference.rise_time_s.unwrap(), reference.settling_time_s.unwrap());
    eprintln!(
        "continuous: rise {rise_c:.5} s, settling {settle_c:.5} s, overshoot {:.4} %",
        reference.overshoot_pct
    );
    eprintln!(
        "discrete h = {h:e}: rise {rise:.5} s, settling {settle:.5} s, overshoot {:.4} %, e_ss {:.2e}",
        m.overshoot_pct, m.steady_state_error
    );
    // Discrete vs continuous: forward-Euler integral, backward-Euler filter (N h = 0.01) and the
    // held force are all first order, errors ~ N h·(filter transient) + h: allow 2 ms / 0.2 %-pt.
    assert!((rise - rise_c).abs() < 2e-3, "{rise} vs {rise_c}");
    assert!((settle - settle_c).abs() < 2e-3, "{settle} vs {settle_c}");
    assert!((m.overshoot_pct - reference.overshoot_pct).abs() < 0.2);
    // The paper (Simulink's PID block: parallel form, derivative on error, default N = 100)
    // reports 0.442 s, 2.46 s, 13.5 %, rounded to 3 digits (±0.1 %, ±0.2 %, ±0.4 %); 1 % leaves
    // room for Simulink's output sampling yet separates the other PID forms below (≥ 3 % off).
    assert!((rise / PAPER_PID_RISE_S - 1.0).abs() < 0.01, "{rise}");
    assert!((settle / PAPER_PID_SETTLING_S - 1.0).abs() < 0.01, "{settle}");
    assert!((m.overshoot_pct / PAPER_PID_OVERSHOOT_PCT - 1.0).abs() < 0.01, "{}", m.overshoot_pct);
    // Integral action: no steady-state error (the slowest closed-loop mode ~e^{−0.6 t} at 10 s).
    assert!(m.steady_state_error.abs() < 1e-2);

    // Other forms: the unfiltered ideal PID (N → ∞) keeps the overshoot (13.45 %) but rises in
    // 0.456 s (3 % slow) and settles at 2.50 s; derivative on the measurement (no kick at the
    // step) overshoots 18.1 % and rises in 0.53 s. Neither is the paper's controller.
    let (tu, yu) = continuous_pid_step(&PidParams { filter_n: 1e6, ..params }, 1e-5, 10.0);
    let unfiltered = step_metrics(&tu, &yu, 1.0).unwrap();
    let (tm, ym) = pid_step(PidParams { derivative_on: DerivativeOn::Measurement, ..params }, h, 10.0);
    let on_measurement = step_metrics(&tm, &ym, 1.0).unwrap();
    eprintln!("unfiltered ideal PID: {unfiltered:?}");
    eprintln!("derivative on measurement: {on_measurement:?}");
    assert!((unfiltered.overshoot_pct / PAPER_PID_OVERSHOOT_PCT - 1.0).abs() < 0.01);
    assert!(unfiltered.rise_time_s.unwrap() / PAPER_PID_RISE_S - 1.0 > 0.025);
    assert!(on_measurement.overshoot_pct > 17.0);
    assert!(on_measurement.rise_time_s.unwrap() > 0.5);
}

#[test]
fn derivative_filter_impulse_area_and_ramp_slope() {
    // Pure D (Kp = Ki = 0) on a unit error step: Σ D_k h = Kd exactly (backward Euler keeps the
    // filter's impulse area); the geometric tail after 2000 ticks is (1 + Nh)^−2000 ≈ 1e-83.
    let p = PidParams { kp: 0.0, ki: 0.0, kd: 2.0, filter_n: 100.0, ..PidParams::default() };
    let mut pid = Pid::new(p).unwrap();
    let h = 1e-3;
    let area: f64 = (0..2000).map(|_| pid.update_error(1.0, h).unwrap() * h).sum();
    assert!((area - 2.0).abs() < 1e-12, "{area}");
    // On a ramp e = t the filtered derivative settles to Kd·1 exactly (steady state of the
    // recursion D = (D + Kd N h)/(1 + N h) is Kd).
    pid.reset();
    let mut d = 0.0;
    for i in 0..2000 {
        d = pid.update_error(i as f64 * h, h).unwrap();
    }
    assert!((d - 2.0).abs() < 1e-9, "{d}");
    // Derivative on measurement: a reference step gives no kick.
    let mut pm = Pid::new(PidParams { derivative_on: DerivativeOn::Measurement, ..p }).unwrap();
    assert_eq!(pm.update(1.0, 0.0, h).unwrap(), 0.0);
}

/// Runs the PID (Kp = 10, Ki = 5, Kd = 2, |u| ≤ 2) on the MSD for 20 s with r = 10, which the
/// limited force cannot reach (y → u_max/k = 2), then up to 10 s with r = 0. Returns the largest
/// |integral term| during the run and the time after the reference drop until y falls below 1.
fn windup_run(anti_windup: AntiWindup) -> (f64, f64) {
    let h = 1e-3;
    let p = PidParams { u_min: Some(-2.0), u_max: Some(2.0), anti_windup, ..PidParams::default() };
    let mut pid = Pid::new(p).unwrap();
    let mut msd = Msd::new(MsdParams::default(), h).unwrap();
    let mut max_integral: f64 = 0.0;
    for _ in 0..20_000 {
        let u = pid.update(10.0, msd.y(), h).unwrap();
        max_integral = max_integral.max(pid.integral().abs());
        msd.step(u).unwrap();
    }
    let mut recovery_s = f64::INFINITY;
    for i in 0..10_000 {
        if msd.y() < 1.0 {
            recovery_s = i as f64 * h;
            break;
        }
        let u = pid.update(0.0, msd.y(), h).unwrap();
        max_integral = max_integral.max(pid.integral().abs());
        msd.step(u).unwrap();
    }
    (max_integral, recovery_s)
}

#[test]
fn anti_windup_bounds_the_integrator() {
    let (none_i, none_rec) = windup_run(AntiWindup::None);
    let (clamp_i, clamp_rec) = windup_run(AntiWindup::Clamping);
    let (back_i, back_rec) = windup_run(AntiWindup::BackCalculation { kb: 5.0 });
    eprintln!("max |I|: none {none_i:.2}, clamping {clamp_i:.4}, back-calc {back_i:.4}");
    eprintln!("y < 1 after the r drop: none {none_rec} s, clamping {clamp_rec} s, back-calc {back_rec} s");
    // Without protection I grows by Ki·e ≥ 5·8 per second for 20 s: > 800.
    assert!(none_i > 800.0);
    // Clamping: the output is saturated from the first tick in the error's direction (Kp·e ≥ 80
    // > u_max while r = 10; after the drop e < 0 and u = −u_max until y < 1 ends the run), so
    // I may take at most the one increment Ki·|e|·h = 5·10·1e-3 of an unsaturated tick.
    assert!(clamp_i <= 5.0 * 10.0 * 1e-3, "{clamp_i}");
    // Back-calculation: at equilibrium Ki e + kb (u − v) = 0 with v = Kp e + I + D, so
    // |I| ≤ Kp e_max + u_max + Ki e_max / kb + |D| = 100 + 2 + 10 + (decaying kick).
    assert!(back_i <= 10.0 * 10.0 + 2.0 + 5.0 * 10.0 / 5.0, "{back_i}");
    // Recovery: with anti-windup the force reverses at once and y (≈ 2) falls below 1 in about
    // a second (open-loop fall under −u_max); the wound-up integrator (I ≈ 820, unwinding at
    // Ki·|e| ≤ 10 per second) holds u at +u_max for the whole 10 s window.
    assert!(clamp_rec < 2.0 && back_rec < 2.0, "{clamp_rec} {back_rec}");
    assert!(none_rec.is_infinite(), "{none_rec}");
}

#[test]
fn validate_and_update_reject_bad_values() {
    let ok = PidParams::default();
    for (p, field) in [
        (PidParams { kp: f64::NAN, ..ok }, "kp"),
        (PidParams { ki: f64::INFINITY, ..ok }, "ki"),
        (PidParams { kd: f64::NEG_INFINITY, ..ok }, "kd"),
        (PidParams { filter_n: 0.0, ..ok }, "filter_n"),
        (PidParams { filter_n: f64::NAN, ..ok }, "filter_n"),
        (PidParams { u_min: Some(f64::NAN), ..ok }, "u_min"),
        (PidParams { u_max: Some(f64::INFINITY), ..ok }, "u_max"),
        (PidParams { u_min: Some(1.0), u_max: Some(1.0), ..ok }, "u_max"),
        (PidParams { anti_windup: AntiWindup::BackCalculation { kb: 0.0 }, ..ok }, "anti_windup.kb"),
    ] {
        let err = p.validate().unwrap_err();
        assert_eq!((err.owner, err.field), ("pid", field), "{err}");
        assert!(Pid::new(p).is_err());
    }
    let mut pid = Pid::new(ok).unwrap();
    assert_eq!(pid.update(1.0, 0.0, 0.0), Err(ControlError::InvalidTimeStep { dt_s: 0.0 }));
    assert!(matches!(pid.update(1.0, 0.0, f64::NAN), Err(ControlError::InvalidTimeStep { .. })));
    assert!(matches!(pid.update(f64::NAN, 0.0, 1e-3), Err(ControlError::NonFinite { .. })));
    // Nothing advanced on a rejected tick; a good tick then a reset returns to rest.
    assert_eq!((pid.integral(), pid.derivative()), (0.0, 0.0));
    let first = pid.update(1.0, 0.0, 1e-3).unwrap();
    pid.update(1.0, 0.5, 1e-3).unwrap();
    pid.reset();
    assert_eq!(pid.update(1.0, 0.0, 1e-3).unwrap(), first);
}
