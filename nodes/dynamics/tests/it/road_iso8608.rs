//! ISO 8608 random road: PRNG reference values, reproducibility, variance against ∫G_d, PSD slope,
//! class ratios, exactness of du, fade-in and rear-wheel delay.

use std::f64::consts::PI;

use fracsim_dynamics::road::iso8608::{ISO_BAND_MAX_CYCLES_M, ISO_BAND_MIN_CYCLES_M, ISO_N0_CYCLES_M};
use fracsim_dynamics::road::{Iso8608Params, Iso8608Road, RoadClass, RoadProfile, SplitMix64};

/// Least-squares slope of y against x.
fn ls_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Bound on |(1/M) Σ_{j<M} cos(θ j + c)| for any c: min(1, 1/(M |sin(θ/2)|)).
fn mean_cos_bound(theta: f64, samples: usize) -> f64 {
    let s = (0.5 * theta).sin().abs();
    if s == 0.0 {
        1.0
    } else {
        (1.0 / (samples as f64 * s)).min(1.0)
    }
}

#[test]
fn splitmix64_matches_the_reference_outputs() {
    // First outputs of splitmix64.c (prng.di.unimi.it) for seed 0.
    let mut rng = SplitMix64::new(0);
    assert_eq!(
        [rng.next_u64(), rng.next_u64(), rng.next_u64()],
        [0xE220_A839_7B1D_CDAF, 0x6E78_9E6A_A1B9_65F4, 0x06C4_5D18_8009_454F]
    );
    // Uniform [0, 1): mean 1/2, variance 1/12. Over M = 10⁵ draws the sample mean has
    // σ = 1/√(12 M) ≈ 9.1e-4 and the sample variance σ ≈ 1/(√(180 M)) ≈ 2.4e-4; allow 5σ.
    let mut rng = SplitMix64::new(12345);
    let draws: Vec<f64> = (0..100_000).map(|_| rng.next_f64()).collect();
    assert!(draws.iter().all(|u| (0.0..1.0).contains(u)));
    let mean = draws.iter().sum::<f64>() / draws.len() as f64;
    let var = draws.iter().map(|u| (u - mean) * (u - mean)).sum::<f64>() / draws.len() as f64;
    assert!((mean - 0.5).abs() < 5.0 * 9.1e-4, "mean {mean}");
    assert!((var - 1.0 / 12.0).abs() < 5.0 * 2.4e-4, "variance {var}");
}

#[test]
fn class_values_are_the_iso_geometric_means() {
    // Class A = 16e-6 m³ and each class 4× the previous (octave limits 32, 128, … e-6 m³ lie
    // at the geometric midpoints: G_A·2 = 32e-6).
    let expected = [16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0, 65536.0, 262144.0];
    for (class, e) in RoadClass::ALL.iter().zip(expected) {
        assert!((class.gd_n0_m3() - e * 1e-6).abs() <= 1e-15 * e * 1e-6, "{class:?}");
        assert_eq!(RoadClass::from_index(class.index()), Ok(*class));
    }
}

#[test]
fn same_seed_same_road_other_seed_other_road() {
    let params = Iso8608Params::default();
    let (a, b) = (Iso8608Road::new(params).unwrap(), Iso8608Road::new(params).unwrap());
    let other = Iso8608Road::new(Iso8608Params { seed: 1, ..params }).unwrap();
    let sigma = params.band_variance_m2().sqrt();
    let mut max_diff: f64 = 0.0;
    for k in 0..2000 {
        let t = 0.0137 * k as f64;
        assert_eq!(a.sample(t), b.sample(t), "t = {t}: same seed must give bit-identical samples");
        max_diff = max_diff.max((a.front(t).0 - other.front(t).0).abs());
    }
    // Independent roads of standard deviation σ differ by several σ somewhere over ~450 m.
    assert!(max_diff > sigma, "seeds 0 and 1 differ by at most {max_diff} m (σ = {sigma} m)");
    assert_ne!(a.harmonics()[0].phase_rad, other.harmonics()[0].phase_rad);
}

#[test]
fn variance_equals_the_band_integral_of_the_psd() {
    // By construction Σ a_i²/2 = ∫ G_d over the band (each a_i² is twice an exact bin integral):
    // equal to rounding. Closed form for w = 2: G_d(n₀) n₀² (1/n_min − 1/n_max).
    for class in RoadClass::ALL {
        let params = Iso8608Params { class, ..Default::default() };
        let road = Iso8608Road::new(params).unwrap();
        let closed = class.gd_n0_m3()
            * ISO_N0_CYCLES_M.powi(2)
            * (1.0 / ISO_BAND_MIN_CYCLES_M - 1.0 / ISO_BAND_MAX_CYCLES_M);
        assert!((road.variance_m2() / closed - 1.0).abs() < 1e-12, "{class:?}");
        assert!((params.band_variance_m2() / closed - 1.0).abs() < 1e-12, "{class:?}");
    }
    // Class C: σ = √(256e-6 · 0.01 · (90.909 − 0.353)) ≈ 15.2 mm.
    let c = Iso8608Params::default();
    assert!((c.band_variance_m2().sqrt() - 0.015226).abs() < 1e-5, "{}", c.band_variance_m2().sqrt());

    // Numerically: the mean square of s(x) sampled every dx over X = 50 km. For a sum of
    // sinusoids the deviation from Σ a_i²/2 is bounded by the cross and double-frequency terms:
    // Σ_{i,j} a_i a_j/2 · (B(k_i − k_j) + B(k_i + k_j)) (i ≠ j for the first), with B(k) the
    // bound on the mean of cos(k dx j + c) over M samples. The bound is computed, then asserted.
    let params = Iso8608Params { harmonics: 100, ..Default::default() };
    let road = Iso8608Road::new(params).unwrap();
    let (dx, samples) = (0.05, 1_000_000);
    let mean_square =
        (0..samples).map(|j| road.stationary_at(j as f64 * dx).0.powi(2)).sum::<f64>() / samples as f64;
    let h = road.harmonics();
    let mut bound = 0.0;
    for (i, hi) in h.iter().enumerate() {
        for (j, hj) in h.iter().enumerate() {
            let (ki, kj) = (2.0 * PI * hi.frequency_cycles_m, 2.0 * PI * hj.frequency_cycles_m);
            let diff = if i == j { 0.0 } else { mean_cos_bound((ki - kj) * dx, samples) };
            bound += 0.5 * hi.amplitude_m * hj.amplitude_m * (diff + mean_cos_bound((ki + kj) * dx, samples));
        }
    }
    let target = road.variance_m2();
    let rel = (mean_square / target - 1.0).abs();
    println!(
        "mean square {mean_square:.6e} vs Σa²/2 {target:.6e}: rel {rel:.2e}, bound {:.2e}",
        bound / target
    );
    assert!(rel <= bound / target, "deviation {rel} beyond the bound {}", bound / target);
    // The triangle-inequality bound is worst case (≈ 4.3 % here; the measured deviation is
    // ≈ 0.45 %); it makes the check meaningful as long as it stays at a few %.
    assert!(bound / target < 0.05, "the bound {} is too loose to mean anything", bound / target);
}

#[test]
fn psd_slope_fits_the_waviness() {
    for w in [1.5, 2.0, 2.5] {
        let params = Iso8608Params { waviness: w, ..Default::default() };
        let road = Iso8608Road::new(params).unwrap();
        let h = road.harmonics();
        // (1) Per-harmonic PSD estimate a_i²/(2Δn_i) against n_i on log–log axes. n_i sits
        // log-uniformly inside its bin, so each point scatters by at most the bin ratio
        // r^w (r = 257^(1/400), ln r ≈ 0.014): the fitted slope is −w to well within 5 %.
        let (x, y): (Vec<f64>, Vec<f64>) = h
            .iter()
            .map(|hi| {
                (hi.frequency_cycles_m.ln(), (hi.amplitude_m.powi(2) / (2.0 * hi.bin_width_cycles_m)).ln())
            })
            .unzip();
        let per_harmonic = -ls_slope(&x, &y);
        assert!((per_harmonic / w - 1.0).abs() < 0.05, "w = {w}: fitted {per_harmonic}");
        // (2) Band-wise variance: harmonics grouped into the 8 octaves from n_min; for
        // G ∝ n^(−w) the octave variance scales as n^(1−w). Octave edges and bin edges do not
        // coincide, so each octave's variance is off by at most one bin's share (~1/50 of it).
        let n_min = params.n_min_cycles_m;
        let mut bands = [0.0f64; 8];
        for hi in h {
            let octave = (hi.frequency_cycles_m / n_min).log2().floor() as usize;
            if octave < bands.len() {
                bands[octave] += 0.5 * hi.amplitude_m.powi(2);
            }
        }
        let x: Vec<f64> = (0..bands.len()).map(|b| (n_min * 2f64.powf(b as f64 + 0.5)).ln()).collect();
        let y: Vec<f64> = bands.iter().map(|v| v.ln()).collect();
        let fitted = 1.0 - ls_slope(&x, &y);
        assert!((fitted / w - 1.0).abs() < 0.05, "w = {w}: band-wise fit {fitted}");
        println!("w = {w}: per-harmonic fit {per_harmonic:.5}, band-wise fit {fitted:.5}");
    }
}

#[test]
fn each_class_doubles_the_rms() {
    // Same seed → same phases and frequencies; amplitudes ∝ √G_d(n₀) and G_d(n₀) grows 4× per
    // class, so the RMS of the sampled profile doubles exactly (to rounding, 1e-12).
    let rms = |class: RoadClass| {
        let road = Iso8608Road::new(Iso8608Params { class, ..Default::default() }).unwrap();
        let n = 20_000;
        ((0..n).map(|j| road.stationary_at(0.25 * j as f64).0.powi(2)).sum::<f64>() / n as f64).sqrt()
    };
    let values: Vec<f64> = RoadClass::ALL.iter().map(|&c| rms(c)).collect();
    for pair in values.windows(2) {
        assert!((pair[1] / pair[0] - 2.0).abs() < 1e-12, "RMS ratio {}", pair[1] / pair[0]);
    }
    println!("RMS over 5 km, classes A–H (m): {values:.5?}");
}

#[test]
fn rate_is_the_exact_derivative_of_the_displacement() {
    // Central difference (u(t+h) − u(t−h))/(2h) = du/dt + h²/6 u‴ + O(h⁴), with
    // |u‴| ≤ Σ a_i (k_i v)³; rounding adds ≤ 2·ε·Σ a_i/(2h) (N terms of size a_i, ε = 2⁻⁵²
    // per term, counted N times generously via Σ a_i · N ε).
    let params = Iso8608Params { fade_in_m: 0.0, ..Default::default() };
    let road = Iso8608Road::new(params).unwrap();
    let v = params.speed_m_s;
    let sum_a: f64 = road.harmonics().iter().map(|h| h.amplitude_m).sum();
    let u3: f64 =
        road.harmonics().iter().map(|h| h.amplitude_m * (2.0 * PI * h.frequency_cycles_m * v).powi(3)).sum();
    let fd_error = |t: f64, h: f64| {
        let (up, um) = (road.front(t + h).0, road.front(t - h).0);
        ((up - um) / (2.0 * h) - road.front(t).1).abs()
    };
    for h in [1e-3, 1e-4] {
        let tol = h * h / 6.0 * u3 + params.harmonics as f64 * f64::EPSILON * sum_a / h;
        for k in 1..200 {
            let t = 0.05 * k as f64 + 0.00123;
            assert!(fd_error(t, h) <= tol, "t = {t}, h = {h}: {} > {tol}", fd_error(t, h));
        }
    }
    // Second order: halving h divides the error by 4 (next term ~ (k v h)²/20 ≲ 0.5 % for
    // k v ≤ 2π·2.83·16.7 ≈ 297 rad/s, h = 1e-3 s).
    let mut worst: f64 = 0.0;
    for k in 1..20 {
        let t = 0.31 * k as f64;
        let ratio = fd_error(t, 1e-3) / fd_error(t, 5e-4);
        assert!((ratio - 4.0).abs() < 0.1, "t = {t}: error ratio {ratio}");
        worst = worst.max((ratio - 4.0).abs());
    }
    println!("central-difference error ratio for h → h/2: 4 ± {worst:.4}");
}

#[test]
fn fade_in_is_c1_and_rear_is_delayed() {
    let params = Iso8608Params::default();
    let road = Iso8608Road::new(params).unwrap();
    let v = params.speed_m_s;
    // Flat before the profile, and continuous u and du/dt onto it (half-cosine window).
    assert_eq!(road.front(-0.1), (0.0, 0.0));
    let (u0, du0) = road.front(0.0);
    assert!(u0 == 0.0 && du0 == 0.0, "entry ({u0}, {du0})");
    // Across the end of the fade-in the window's value and slope are continuous; a jump would
    // show as |Δu| ~ |s| and |Δdu| ~ v |s| π/(2 fade) ~ 0.04 m/s for class C.
    let t_end = params.fade_in_m / v;
    let eps = 1e-9;
    let (before, after) = (road.front(t_end - eps), road.front(t_end + eps));
    let max_rate: f64 =
        road.harmonics().iter().map(|h| h.amplitude_m * 2.0 * PI * h.frequency_cycles_m * v).sum();
    assert!((after.0 - before.0).abs() <= 2.0 * eps * max_rate + 1e-15);
    assert!((after.1 - before.1).abs() < 1e-5, "du jumps by {}", after.1 - before.1);
    // du is exact inside the fade-in too: central difference with error ≤ h²/6·max|u‴|, where
    // u = w·s and |u‴| ≤ Σ_j C(3, j)|w^(j)||s^(3−j)|, |w| ≤ 1, |w^(j)| ≤ ½(π/T_f)^j (T_f = fade/v),
    // |s^(m)| ≤ Σ a_i (k_i v)^m; plus rounding N ε Σ a_i / h.
    let s_bound = |m: i32| -> f64 {
        road.harmonics().iter().map(|x| x.amplitude_m * (2.0 * PI * x.frequency_cycles_m * v).powi(m)).sum()
    };
    let wf = PI / t_end;
    let u3 = s_bound(3)
        + 3.0 * 0.5 * wf * s_bound(2)
        + 3.0 * 0.5 * wf * wf * s_bound(1)
        + 0.5 * wf.powi(3) * s_bound(0);
    let h = 1e-4;
    let tol = h * h / 6.0 * u3 + params.harmonics as f64 * f64::EPSILON * s_bound(0) / h;
    for k in 1..50 {
        let t = t_end * k as f64 / 50.0;
        let fd = (road.front(t + h).0 - road.front(t - h).0) / (2.0 * h);
        assert!((fd - road.front(t).1).abs() <= tol, "t = {t}: {} > {tol}", (fd - road.front(t).1).abs());
    }
    // Rear = front delayed by wheelbase / v, flat before.
    let tau = params.wheelbase_m / v;
    assert!((road.rear_delay_s() - tau).abs() < 1e-15);
    assert_eq!(road.sample(0.5 * tau).u2, 0.0);
    for k in 0..100 {
        let t = tau + 0.037 * k as f64;
        let s = road.sample(t);
        assert_eq!((s.u2, s.du2), road.front(t - tau));
        assert_eq!((s.u1, s.du1), road.front(t));
    }
}
