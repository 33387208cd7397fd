//! The Bagley–Torvik oscillator m ÿ + c D^{3/2} y + k y = F₀ sin ωt against its frequency
//! response H(iω) = 1/(k − mω² + c(iω)^{3/2}): amplitude and phase of the steady state, fitted
//! by least squares over whole periods late in the run.

use std::f64::consts::PI;

use fracsim_dynamics::fractional::OperatorKind;
use fracsim_dynamics::models::{BagleyTorvik, BagleyTorvikParams, BuildContext, Model, TickInputs};

/// The tick (s): the sim's default 1 kHz.
const STEP_S: f64 = 1e-3;
/// The run (s). The transient of a fractional oscillator decays algebraically, not
/// exponentially: fitted over 55–60 s the amplitude is still 4.3e-3 off, over 169–200 s 1e-6.
const RUN_S: f64 = 200.0;
/// Periods fitted at the end of the run.
const FIT_PERIODS: f64 = 5.0;

fn context(operator: OperatorKind) -> BuildContext {
    BuildContext { step_s: STEP_S, operator, soe: Default::default() }
}

/// (amplitude, phase) of y ≈ a sin ωt + b cos ωt fitted over the last `FIT_PERIODS` periods.
fn fitted_response(params: BagleyTorvikParams, operator: OperatorKind, run_s: f64) -> (f64, f64) {
    let mut model = BagleyTorvik::build(&params, &context(operator)).expect("valid");
    let omega = params.omega_rad_s;
    let fit_from_s = run_s - FIT_PERIODS * 2.0 * PI / omega;
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let ticks = (run_s / STEP_S).round() as u64;
    for k in 1..=ticks {
        Model::step(&mut model, &TickInputs::default()).expect("finite");
        let t = k as f64 * STEP_S;
        if t >= fit_from_s {
            let (s, c, y) = ((omega * t).sin(), (omega * t).cos(), model.state()[0]);
            (ss, sc, cc, ys, yc) = (ss + s * s, sc + s * c, cc + c * c, ys + y * s, yc + y * c);
        }
    }
    let det = ss * cc - sc * sc;
    let (a, b) = ((ys * cc - yc * sc) / det, (yc * ss - ys * sc) / det);
    (a.hypot(b), b.atan2(a))
}

/// Relative amplitude error and phase error (rad) of a run against H(iω) of `reference`.
fn errors(run: (f64, f64), reference: &BagleyTorvikParams) -> (f64, f64) {
    let h = reference.response(reference.omega_rad_s) * reference.force_n;
    ((run.0 - h.norm()) / h.norm(), run.1 - h.arg())
}

#[test]
fn the_steady_state_is_the_frequency_response() {
    // The benchmark (m, c, k) = (1, 0.5, 0.5) at three frequencies around its resonance, with
    // the default (fast L1) operator; the full-memory L1 would take minutes over 200 s.
    for omega in [0.5, 1.0, 2.0] {
        let params = BagleyTorvikParams { omega_rad_s: omega, ..Default::default() };
        let (amp, phase) = errors(fitted_response(params, OperatorKind::Fast, RUN_S), &params);
        println!("ω {omega}: amplitude {amp:+.2e}, phase {phase:+.2e} rad");
        assert!(amp.abs() < TOLERANCE && phase.abs() < TOLERANCE, "ω {omega}: {amp}, {phase}");
    }
}

/// Amplitude (relative) and phase (rad) tolerance. (Fast) L1 on D^{1/2} is O(h^{3/2}) = 3.2e-5 at
/// 1 kHz (times a constant below 1 here), RK4 O(h⁴), the fit over whole periods exact for a
/// pure sinusoid; the algebraic tail of the transient adds the rest. Measured: ≤ 1.2e-6 in
/// amplitude, ≤ 4.5e-6 in phase. A wrong order (β ± 0.1) moves them by 3e-2.
const TOLERANCE: f64 = 2e-5;

#[test]
fn a_wrong_order_or_a_dropped_term_misses_the_response() {
    let params = BagleyTorvikParams::default();
    // β = 1.4 and 1.6 where the model should be 1.5; no damping; no stiffness.
    let wrong = [
        BagleyTorvikParams { order: 1.4, ..params },
        BagleyTorvikParams { order: 1.6, ..params },
        BagleyTorvikParams { c: 0.0, ..params },
        BagleyTorvikParams { k: 0.0, ..params },
    ];
    for w in wrong {
        let h = w.response(w.omega_rad_s);
        let (amp, phase) = errors((h.norm(), h.arg()), &params);
        println!("{w:?}: amplitude {amp:+.2e}, phase {phase:+.2e}");
        assert!(amp.abs().max(phase.abs()) > 500.0 * TOLERANCE, "{w:?} would pass: {amp}, {phase}");
    }
    // And a run with β = 1.6 against the β = 1.5 response, through the model.
    let run = fitted_response(BagleyTorvikParams { order: 1.6, ..params }, OperatorKind::Fast, RUN_S);
    let (amp, phase) = errors(run, &params);
    assert!(amp.abs().max(phase.abs()) > 500.0 * TOLERANCE, "β 1.6 run: {amp}, {phase}");
}

#[test]
fn invalid_parameters_are_named() {
    let bad = [
        (BagleyTorvikParams { order: 1.0, ..Default::default() }, "order"),
        (BagleyTorvikParams { order: 2.0, ..Default::default() }, "order"),
        (BagleyTorvikParams { m: 0.0, ..Default::default() }, "m"),
        (BagleyTorvikParams { c: -1.0, ..Default::default() }, "c"),
        (BagleyTorvikParams { force_n: f64::NAN, ..Default::default() }, "force_n"),
    ];
    for (p, field) in bad {
        let e = BagleyTorvik::build(&p, &context(OperatorKind::Fast)).expect_err(field);
        assert_eq!((e.owner, e.field), ("bagley_torvik", field), "{e}");
    }
}
