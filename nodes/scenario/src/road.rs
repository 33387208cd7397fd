//! The `[road]` section: the road profile under the wheels and the vehicle speed.

use fracsim_dynamics::error::number_text;
use fracsim_dynamics::ranges;
use fracsim_dynamics::road::RoadClass;
use serde::{Deserialize, Serialize};

use crate::{ScenarioError, MAX_TIME_S};

/// Default [`RoadSection::lookahead_ticks`]: 32 ms at 1 kHz, more than this VM's usual stalls of
/// 12–28 ms (DESIGN §8), and a start-up burst of 33 samples fits the default 64-deep queues.
pub const DEFAULT_LOOKAHEAD_TICKS: u64 = 32;
/// Largest [`RoadSection::lookahead_ticks`]: the sim keeps road samples up to this far ahead
/// (half of its 128-sample road ring) and the start-up burst must fit a 64-deep queue.
pub const MAX_LOOKAHEAD_TICKS: u64 = 63;

/// Which road profile the road node publishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoadProfileKind {
    /// Seed 000's harmonic road (reconstructed): u₁ = A sin(2π v t / L), rear delayed.
    #[default]
    Harmonic,
    /// ISO 8608 random road of a class, reproducible from a seed.
    Iso8608,
    /// A single (1 − cos) bump.
    Bump,
    /// A step (with an optional smooth rise).
    Step,
    /// No road input (u = 0).
    Flat,
}

/// `[road.harmonic]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HarmonicSection {
    /// Amplitude A (m), in [0, 1e3] ([`ranges::ROAD_AMPLITUDE_M`]).
    pub amplitude_m: f64,
    /// Wavelength L (m), in [1e-6, 1e3] ([`ranges::LENGTH_M`]).
    pub wavelength_m: f64,
}

impl Default for HarmonicSection {
    fn default() -> Self {
        Self { amplitude_m: 0.05, wavelength_m: 15.0 }
    }
}

/// `[road.iso8608]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Iso8608Section {
    /// Road class A–H.
    pub class: RoadClass,
    /// Seed of the random phases: the same seed gives the same road.
    pub seed: u64,
    /// Number of harmonics in the sum.
    pub harmonics: usize,
}

impl Default for Iso8608Section {
    fn default() -> Self {
        Self { class: RoadClass::C, seed: 0, harmonics: 400 }
    }
}

/// `[road.bump]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BumpSection {
    /// Height (m), |height| ≤ 1e3 ([`ranges::ROAD_HEIGHT_M`]; negative: a pothole).
    pub height_m: f64,
    /// Length along the road (m), in [1e-6, 1e3] ([`ranges::LENGTH_M`]).
    pub length_m: f64,
    /// Where the front wheel meets it (m from the start), in [0, 1e10]
    /// ([`ranges::ROAD_DISTANCE_M`]).
    pub start_m: f64,
}

impl Default for BumpSection {
    fn default() -> Self {
        Self { height_m: 0.05, length_m: 1.0, start_m: 5.0 }
    }
}

/// `[road.step]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepSection {
    /// Height (m), |height| ≤ 1e3 ([`ranges::ROAD_HEIGHT_M`]).
    pub height_m: f64,
    /// When the front wheel meets it (s).
    pub start_s: f64,
    /// Half-cosine rise time (s); 0 for an ideal step.
    pub rise_s: f64,
}

impl Default for StepSection {
    fn default() -> Self {
        Self { height_m: 0.02, start_s: 1.0, rise_s: 0.01 }
    }
}

/// The `[road]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoadSection {
    /// The profile.
    pub profile: RoadProfileKind,
    /// Vehicle speed (km/h), in [1e-3, 1e3] ([`ranges::SPEED_KMH`]).
    pub speed_kmh: f64,
    /// How many ticks ahead of the newest state the road node publishes (both modes: the road
    /// follows the sim's state stream, so sample j is sent once state j − lookahead_ticks is
    /// seen). In real time this is the slack the road has before a sample is late.
    pub lookahead_ticks: u64,
    /// Harmonic profile settings.
    pub harmonic: HarmonicSection,
    /// ISO 8608 settings.
    pub iso8608: Iso8608Section,
    /// Bump settings.
    pub bump: BumpSection,
    /// Step settings.
    pub step: StepSection,
}

impl Default for RoadSection {
    fn default() -> Self {
        Self {
            profile: RoadProfileKind::default(),
            speed_kmh: 60.0,
            lookahead_ticks: DEFAULT_LOOKAHEAD_TICKS,
            harmonic: HarmonicSection::default(),
            iso8608: Iso8608Section::default(),
            bump: BumpSection::default(),
            step: StepSection::default(),
        }
    }
}

impl RoadSection {
    /// Vehicle speed (m/s).
    pub fn speed_m_s(&self) -> f64 {
        self.speed_kmh / 3.6
    }

    /// Checks the speed and the selected profile's settings that do not need the model (the
    /// road node validates the rest when it builds the profile).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        ScenarioError::check_range("road", "speed_kmh", self.speed_kmh, &ranges::SPEED_KMH)?;
        if !(1..=MAX_LOOKAHEAD_TICKS).contains(&self.lookahead_ticks) {
            return Err(ScenarioError::invalid(
                "road",
                "lookahead_ticks",
                self.lookahead_ticks,
                format!("must be in 1..={MAX_LOOKAHEAD_TICKS} (the sim keeps that many future road samples)"),
            ));
        }
        let check = ScenarioError::check_range;
        match self.profile {
            RoadProfileKind::Harmonic => {
                let h = &self.harmonic;
                check("road.harmonic", "amplitude_m", h.amplitude_m, &ranges::ROAD_AMPLITUDE_M)?;
                check("road.harmonic", "wavelength_m", h.wavelength_m, &ranges::LENGTH_M)?;
            }
            RoadProfileKind::Iso8608 => {
                if self.iso8608.harmonics == 0 {
                    return Err(ScenarioError::invalid("road.iso8608", "harmonics", 0, "must be at least 1"));
                }
            }
            RoadProfileKind::Bump => {
                check("road.bump", "height_m", self.bump.height_m, &ranges::ROAD_HEIGHT_M)?;
                check("road.bump", "length_m", self.bump.length_m, &ranges::LENGTH_M)?;
                check("road.bump", "start_m", self.bump.start_m, &ranges::ROAD_DISTANCE_M)?;
            }
            RoadProfileKind::Step => {
                check("road.step", "height_m", self.step.height_m, &ranges::ROAD_HEIGHT_M)?;
                let (start, rise) = (self.step.start_s, self.step.rise_s);
                if !(start.is_finite() && start.abs() <= MAX_TIME_S) {
                    return Err(ScenarioError::invalid(
                        "road.step",
                        "start_s",
                        number_text(&start),
                        format!("must be in [-{MAX_TIME_S}, {MAX_TIME_S}] s"),
                    ));
                }
                if !(rise.is_finite() && (0.0..=MAX_TIME_S).contains(&rise)) {
                    return Err(ScenarioError::invalid(
                        "road.step",
                        "rise_s",
                        number_text(&rise),
                        format!("must be in [0, {MAX_TIME_S}] s"),
                    ));
                }
            }
            RoadProfileKind::Flat => {}
        }
        Ok(())
    }
}
