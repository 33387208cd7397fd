//! Reference values for the fractional-operator tests, computed from closed forms and series.
// Each integration test uses a different subset of these helpers.
#![allow(dead_code)]

use fracsim_dynamics::fractional::{FractionalOperator, Sample};
use fracsim_dynamics::special::gamma;

/// Largest Γ argument used in a series term (Γ(171) overflows f64).
const GAMMA_ARG_MAX: f64 = 170.0;

/// The two-parameter Mittag-Leffler function E_{a,b}(z) = Σ_k z^k/Γ(a k + b) by its power
/// series, summed until the terms no longer change the sum (double precision).
pub fn mittag_leffler(a: f64, b: f64, z: f64) -> f64 {
    let mut sum = 0.0;
    let mut power = 1.0;
    let mut small_terms = 0;
    for k in 0.. {
        let arg = a * k as f64 + b;
        assert!(arg < GAMMA_ARG_MAX, "series for E_{{{a},{b}}}({z}) did not converge");
        let term = power / gamma(arg);
        sum += term;
        // Stop after a few consecutive negligible terms (the terms decay super-exponentially once
        // Γ(a k + b) outgrows |z|^k).
        if term.abs() <= 1e-17 * sum.abs().max(1.0) {
            small_terms += 1;
            if small_terms == 3 {
                break;
            }
        } else {
            small_terms = 0;
        }
        power *= z;
    }
    sum
}

/// e^{z²} erfc(z) for z ≥ 0 from Kummer's series erf(z) = (2/√π) e^{−z²} Σ 2^n z^{2n+1}/(2n+1)!!
/// (all terms positive): e^{z²} erfc(z) = e^{z²} − (2/√π) Σ … . Independent of the
/// Mittag-Leffler series; E_{1/2}(−z) equals it.
pub fn exp_erfc(z: f64) -> f64 {
    let mut term = z;
    let mut sum = z;
    let mut n = 0.0;
    while term > 1e-18 * sum {
        n += 1.0;
        term *= 2.0 * z * z / (2.0 * n + 1.0);
        sum += term;
    }
    (z * z).exp() - 2.0 / std::f64::consts::PI.sqrt() * sum
}

/// Caputo (= Riemann–Liouville) D^α t² = 2 t^(2−α)/Γ(3−α).
pub fn d_square(alpha: f64, t: f64) -> f64 {
    2.0 * t.powf(2.0 - alpha) / gamma(3.0 - alpha)
}

/// Caputo (= Riemann–Liouville) D^α sin t = t^(1−α) E_{2,2−α}(−t²).
pub fn d_sin(alpha: f64, t: f64) -> f64 {
    t.powf(1.0 - alpha) * mittag_leffler(2.0, 2.0 - alpha, -t * t)
}

/// f = t² with its derivatives.
pub fn square(t: f64) -> Sample {
    Sample { value: t * t, rate: 2.0 * t, accel: 2.0 }
}

/// f = sin t with its derivatives.
pub fn sine(t: f64) -> Sample {
    Sample { value: t.sin(), rate: t.cos(), accel: -t.sin() }
}

/// Commits f(t_i), i = 0..=n (the last committed time is n·h).
pub fn feed(op: &mut dyn FractionalOperator, f: fn(f64) -> Sample, n: usize) {
    let h = op.step_size();
    for i in 0..=n {
        op.push(f(i as f64 * h));
    }
}

/// Observed order log₂(e(h)/e(h/2)) from errors at successive halvings.
pub fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Errors formatted as `[1.23e-4, …]` for the test logs.
pub fn sci(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:.2e}")).collect();
    format!("[{}]", parts.join(", "))
}
