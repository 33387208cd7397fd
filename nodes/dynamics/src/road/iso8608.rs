//! ISO 8608 random road: a seeded, reproducible sum of sinusoids whose displacement PSD follows
//! the standard's fitted form G_d(n) = G_d(n₀)·(n/n₀)^(−w), n₀ = 0.1 cycles/m, w = 2.
//!
//! Class values G_d(n₀) are the geometric means of ISO 8608:2016's roughness classes A–H
//! (16·10⁻⁶ m³ for A, each class 4× the previous, up to 262144·10⁻⁶ m³ for H; class limits
//! at 32, 128, 512, … ·10⁻⁶ m³). Source: ISO 8608:2016 "Mechanical vibration — Road surface
//! profiles — Reporting of measured data" (paywalled; its table was not read here). Checked
//! against M. Agostinacchio, D. Ciampa, S. Olita, "The vibrations induced by surface
//! irregularities in road pavements — a Matlab® approach", Eur. Transp. Res. Rev. 6 (2014)
//! 267–275, doi:10.1007/s12544-013-0127-8, whose generator amplitude 2^k·10⁻³·(n₀/n)·√Δn with
//! k = 3 for the A/B class limit equals √(2 G_d(n) Δn) with G_d(n₀) = 32·10⁻⁶ m³ (the limit
//! between A = 16 and B = 64), and against several public generators listing the same means
//! (see also G. Loprencipe, P. Zoccali, J. Mod. Transport. 25 (2017) 24–33,
//! doi:10.1007/s40534-017-0122-1). Beware: some published generators use the class *upper
//! limits* (32, 128, …) as the class values; this module uses the geometric means.
//!
//! Construction. The band [n_min, n_max] (default 0.011–2.83 cycles/m, the standard's
//! wavelength range ≈ 91 m down to ≈ 0.35 m) is cut into N bins with geometrically spaced edges
//! e₀ < … < e_N. Harmonic i has spatial frequency n_i drawn log-uniformly inside bin i, a random
//! phase φ_i, and amplitude a_i = √(2 ∫ G_d over bin i) (the exact bin integral, so the profile
//! variance Σ a_i²/2 equals ∫ G_d over the band exactly). The road height is
//! s(x) = Σ a_i cos(2π n_i x + φ_i), its slope ds/dx is evaluated analytically, and the wheel
//! at x = v·t sees u = s(x), du/dt = v·ds/dx — exact, with no interpolation.
//!
//! Entry onto the profile: the road is flat for x < 0 and s(x) is faded in over the first
//! `fade_in_m` metres by a C¹ half-cosine window w(x), u = w·s, so u and du/dt are continuous
//! when a wheel drives onto the profile (fade_in_m = 0 gives a jump of s(0) at x = 0).
//!
//! Cost: each evaluation is N `sin_cos` calls and ~4N flops, per wheel (2N `sin_cos` per tick
//! for both wheels; measured ≈ 35–45 µs per tick for N = 400 on the shared 2-core VM). Nothing
//! grows with run time. On a uniform tick grid [`Iso8608Ticker`](super::Iso8608Ticker) gives the
//! same samples by rotating phasors (~10N flops per wheel, no trigonometry).
//!
//! Randomness comes from [`SplitMix64`] (no dependency): a given seed gives the same random
//! draws everywhere and the same road bit for bit on one platform and build (across platforms
//! libm's `exp`/`powf`/`sin_cos` may differ in the last bit).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::profile::{
    half_cosine_rise, rear_delay_from, RoadProfile, DEFAULT_SPEED_M_S, DEFAULT_WHEELBASE_M, OWNER,
};
use crate::error::{require_non_negative, require_positive, ParamError};

/// ISO 8608 reference spatial frequency n₀ (cycles/m).
pub const ISO_N0_CYCLES_M: f64 = 0.1;
/// ISO 8608 waviness w used for the classification (the PSD slope on log–log axes is −w).
pub const ISO_WAVINESS: f64 = 2.0;
/// Lower end of the default band (cycles/m): wavelength ≈ 91 m.
pub const ISO_BAND_MIN_CYCLES_M: f64 = 0.011;
/// Upper end of the default band (cycles/m): wavelength ≈ 0.35 m.
pub const ISO_BAND_MAX_CYCLES_M: f64 = 2.83;
/// Geometric-mean G_d(n₀) (m³) of class A; each further class is 4× the previous.
pub const ISO_CLASS_A_GD_N0_M3: f64 = 16e-6;
/// Default number of harmonics N.
pub const DEFAULT_HARMONICS: usize = 400;
/// Largest accepted number of harmonics (bounds the per-tick cost).
pub const MAX_HARMONICS: usize = 100_000;
/// Default length (m) over which the profile is faded in from flat.
pub const DEFAULT_FADE_IN_M: f64 = 10.0;

/// ISO 8608 road roughness class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RoadClass {
    /// Class A, G_d(n₀) = 16·10⁻⁶ m³ (very good).
    A,
    /// Class B, G_d(n₀) = 64·10⁻⁶ m³.
    B,
    /// Class C, G_d(n₀) = 256·10⁻⁶ m³.
    C,
    /// Class D, G_d(n₀) = 1024·10⁻⁶ m³.
    D,
    /// Class E, G_d(n₀) = 4096·10⁻⁶ m³.
    E,
    /// Class F, G_d(n₀) = 16384·10⁻⁶ m³.
    F,
    /// Class G, G_d(n₀) = 65536·10⁻⁶ m³.
    G,
    /// Class H, G_d(n₀) = 262144·10⁻⁶ m³ (very poor).
    H,
}

impl RoadClass {
    /// Every class, smoothest first.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// Position in [`RoadClass::ALL`]: A = 0 … H = 7.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The class with index `index` (0 = A … 7 = H).
    pub fn from_index(index: usize) -> Result<Self, ParamError> {
        Self::ALL.get(index).copied().ok_or(ParamError::new(
            OWNER,
            "class",
            index as f64,
            "must be 0 (A) … 7 (H)",
        ))
    }

    /// Geometric-mean degree of roughness G_d(n₀) of the class (m³): 16·10⁻⁶·4^index.
    pub fn gd_n0_m3(self) -> f64 {
        ISO_CLASS_A_GD_N0_M3 * 4f64.powi(self.index() as i32)
    }
}

/// SplitMix64 (G. Steele, D. Lea, C. Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014; reference code <https://prng.di.unimi.it/splitmix64.c>): a 64-bit state advanced
/// by the golden-ratio increment 0x9E3779B97F4A7C15 and mixed by two xor-shift-multiply
/// rounds. Every seed (0 included) is valid; the period is 2⁶⁴. Seed 0 yields 0xE220A8397B1DCDAF,
/// 0x6E789E6AA1B965F4, 0x06C45D188009454F, … . Not cryptographic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Next uniform number in [0, 1): the top 53 bits of [`SplitMix64::next_u64`] times 2⁻⁵³.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// One harmonic of the profile: a·cos(2π n x + φ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Spatial frequency n (cycles/m).
    pub frequency_cycles_m: f64,
    /// Width Δn of the frequency bin the harmonic represents (cycles/m).
    pub bin_width_cycles_m: f64,
    /// Amplitude a = √(2 ∫ G_d over the bin) (m).
    pub amplitude_m: f64,
    /// Phase φ (rad), uniform in [0, 2π).
    pub phase_rad: f64,
}

/// Parameters of an ISO 8608 random road.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Iso8608Params {
    /// Roughness class A–H (sets G_d(n₀)).
    pub class: RoadClass,
    /// Vehicle speed v (m/s), > 0.
    pub speed_m_s: f64,
    /// Wheelbase (m), ≥ 0: the rear wheel follows the same track wheelbase / v later.
    pub wheelbase_m: f64,
    /// Seed of the [`SplitMix64`] generator; every value is valid, equal seeds give equal roads.
    pub seed: u64,
    /// Number of harmonics N, 1 ≤ N ≤ [`MAX_HARMONICS`]; the per-evaluation cost is O(N).
    pub harmonics: usize,
    /// Lower band edge n_min (cycles/m), > 0.
    pub n_min_cycles_m: f64,
    /// Upper band edge n_max (cycles/m), > n_min.
    pub n_max_cycles_m: f64,
    /// Waviness w (PSD slope −w on log–log axes), > 0; ISO 8608 classifies with w = 2.
    pub waviness: f64,
    /// Length (m) of the C¹ fade-in from flat road onto the profile, ≥ 0.
    pub fade_in_m: f64,
}

impl Default for Iso8608Params {
    /// Class C at 60 km/h with seed 000's wheelbase, seed 0, 400 harmonics over 0.011–2.83
    /// cycles/m, w = 2, 10 m fade-in.
    fn default() -> Self {
        Self {
            class: RoadClass::C,
            speed_m_s: DEFAULT_SPEED_M_S,
            wheelbase_m: DEFAULT_WHEELBASE_M,
            seed: 0,
            harmonics: DEFAULT_HARMONICS,
            n_min_cycles_m: ISO_BAND_MIN_CYCLES_M,
            n_max_cycles_m: ISO_BAND_MAX_CYCLES_M,
            waviness: ISO_WAVINESS,
            fade_in_m: DEFAULT_FADE_IN_M,
        }
    }
}

impl Iso8608Params {
    /// Rejects speed ≤ 0, wheelbase < 0, N outside 1..=[`MAX_HARMONICS`], n_min ≤ 0,
    /// n_max ≤ n_min, w ≤ 0, fade-in < 0 and any NaN or ±∞, naming the field (owner `road`).
    /// The class is valid by type and every seed is valid.
    pub fn validate(&self) -> Result<(), ParamError> {
        rear_delay_from(self.speed_m_s, self.wheelbase_m)?;
        if self.harmonics == 0 || self.harmonics > MAX_HARMONICS {
            return Err(ParamError::new(OWNER, "harmonics", self.harmonics as f64, "must be in 1..=100000"));
        }
        let n_min = require_positive(OWNER, "n_min_cycles_m", self.n_min_cycles_m)?;
        let n_max = require_positive(OWNER, "n_max_cycles_m", self.n_max_cycles_m)?;
        if n_max <= n_min {
            return Err(ParamError::new(OWNER, "n_max_cycles_m", n_max, "must be > n_min_cycles_m"));
        }
        require_positive(OWNER, "waviness", self.waviness)?;
        require_non_negative(OWNER, "fade_in_m", self.fade_in_m)?;
        Ok(())
    }

    /// The fitted displacement PSD G_d(n) = G_d(n₀)·(n/n₀)^(−w) (m³) at `n_cycles_m`.
    pub fn psd_m3(&self, n_cycles_m: f64) -> f64 {
        self.class.gd_n0_m3() * (n_cycles_m / ISO_N0_CYCLES_M).powf(-self.waviness)
    }

    /// ∫ G_d(n) dn over [a, b] (m²) in closed form: G_d(n₀) n₀^w (a^(1−w) − b^(1−w))/(w − 1),
    /// or G_d(n₀) n₀ ln(b/a) for w = 1.
    pub fn psd_integral_m2(&self, a_cycles_m: f64, b_cycles_m: f64) -> f64 {
        let (g0, n0, w) = (self.class.gd_n0_m3(), ISO_N0_CYCLES_M, self.waviness);
        if (w - 1.0).abs() < 1e-12 {
            g0 * n0 * (b_cycles_m / a_cycles_m).ln()
        } else {
            g0 * n0.powf(w) * (a_cycles_m.powf(1.0 - w) - b_cycles_m.powf(1.0 - w)) / (w - 1.0)
        }
    }

    /// Target displacement variance (m²): ∫ G_d over the band [n_min, n_max].
    pub fn band_variance_m2(&self) -> f64 {
        self.psd_integral_m2(self.n_min_cycles_m, self.n_max_cycles_m)
    }
}

/// Precomputed evaluation terms of one harmonic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Term {
    /// Wavenumber k = 2π n (rad/m).
    pub(crate) k_rad_m: f64,
    /// Amplitude a (m).
    pub(crate) a_m: f64,
    /// a·k (dimensionless slope amplitude).
    pub(crate) ak: f64,
    /// Phase φ (rad).
    pub(crate) phi_rad: f64,
}

/// A validated, generated ISO 8608 random road.
#[derive(Debug, Clone, PartialEq)]
pub struct Iso8608Road {
    params: Iso8608Params,
    harmonics: Vec<Harmonic>,
    terms: Vec<Term>,
    rear_delay_s: f64,
}

impl Iso8608Road {
    /// Validates `params` and generates the harmonics. The generator draws, for each bin from
    /// the lowest frequency up, first the log-position of n_i in the bin, then the phase φ_i.
    /// The draws do not depend on the class or the speed, so one seed gives the same road shape
    /// in every class (scaled by √G_d(n₀)) and at every speed.
    pub fn new(params: Iso8608Params) -> Result<Self, ParamError> {
        params.validate()?;
        let rear_delay_s = rear_delay_from(params.speed_m_s, params.wheelbase_m)?;
        let (n_min, n_max, count) = (params.n_min_cycles_m, params.n_max_cycles_m, params.harmonics);
        let log_ratio = (n_max / n_min).ln();
        let edge = |k: usize| {
            if k == count {
                n_max
            } else {
                n_min * (log_ratio * k as f64 / count as f64).exp()
            }
        };
        let mut rng = SplitMix64::new(params.seed);
        let mut harmonics = Vec::with_capacity(count);
        for i in 0..count {
            let (lo, hi) = (edge(i), edge(i + 1));
            let position = rng.next_f64();
            let phase_rad = 2.0 * PI * rng.next_f64();
            harmonics.push(Harmonic {
                frequency_cycles_m: lo * (hi / lo).powf(position),
                bin_width_cycles_m: hi - lo,
                amplitude_m: (2.0 * params.psd_integral_m2(lo, hi)).sqrt(),
                phase_rad,
            });
        }
        let terms = harmonics
            .iter()
            .map(|h| {
                let k_rad_m = 2.0 * PI * h.frequency_cycles_m;
                Term { k_rad_m, a_m: h.amplitude_m, ak: h.amplitude_m * k_rad_m, phi_rad: h.phase_rad }
            })
            .collect();
        Ok(Self { params, harmonics, terms, rear_delay_s })
    }

    /// The parameters the road was built from.
    pub fn params(&self) -> &Iso8608Params {
        &self.params
    }

    /// The generated harmonics, lowest frequency first.
    pub fn harmonics(&self) -> &[Harmonic] {
        &self.harmonics
    }

    /// Variance of the stationary profile s(x) (m²): Σ a_i²/2 (equals
    /// [`Iso8608Params::band_variance_m2`] up to rounding).
    pub fn variance_m2(&self) -> f64 {
        self.harmonics.iter().map(|h| 0.5 * h.amplitude_m * h.amplitude_m).sum()
    }

    /// The stationary profile s(x) (m) and its slope ds/dx at road position `x_m`, without the
    /// fade-in (defined for every x).
    pub fn stationary_at(&self, x_m: f64) -> (f64, f64) {
        let (mut s, mut slope) = (0.0, 0.0);
        for t in &self.terms {
            let (sin, cos) = (t.k_rad_m * x_m + t.phi_rad).sin_cos();
            s += t.a_m * cos;
            slope -= t.ak * sin;
        }
        (s, slope)
    }

    /// Road height u (m) and slope du/dx at road position `x_m`: 0 for x < 0, the faded-in
    /// profile w(x)·s(x) over the fade-in, s(x) after it.
    pub fn at_position(&self, x_m: f64) -> (f64, f64) {
        if x_m < 0.0 {
            return (0.0, 0.0);
        }
        let (s, slope) = self.stationary_at(x_m);
        self.windowed(x_m, s, slope)
    }

    /// The evaluation terms, lowest frequency first.
    pub(crate) fn terms(&self) -> &[Term] {
        &self.terms
    }

    /// Applies the entry window at `x_m` to the stationary value `s` and slope `slope` there.
    pub(crate) fn windowed(&self, x_m: f64, s: f64, slope: f64) -> (f64, f64) {
        if x_m < 0.0 {
            return (0.0, 0.0);
        }
        let fade = self.params.fade_in_m;
        if fade > 0.0 && x_m < fade {
            let (w, dw) = half_cosine_rise(x_m / fade);
            (w * s, dw / fade * s + w * slope)
        } else {
            (s, slope)
        }
    }
}

impl RoadProfile for Iso8608Road {
    /// u₁ = u(v t), du₁/dt = v·du/dx (flat before t = 0).
    fn front(&self, t_s: f64) -> (f64, f64) {
        let v = self.params.speed_m_s;
        let (u, slope) = self.at_position(v * t_s);
        (u, v * slope)
    }

    fn rear_delay_s(&self) -> f64 {
        self.rear_delay_s
    }
}
