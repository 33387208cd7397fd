//! The road the node publishes, built from the scenario's `[road]` section and the vehicle
//! model's geometry, sampled on the tick grid t_j = j·h.

use fracsim_dynamics::models::HarmonicRoad;
use fracsim_dynamics::road::{
    BumpParams, BumpRoad, Iso8608Params, Iso8608Road, Iso8608Ticker, RoadProfile, RoadSample, StepParams,
    StepRoad,
};
use fracsim_dynamics::ParamError;
use fracsim_scenario::{ModelKind, RoadProfileKind, Scenario, ScenarioError};

use crate::NodeError;

/// A road profile sampled tick by tick.
#[derive(Debug, Clone)]
pub enum RoadSource {
    /// Seed 000's harmonic road.
    Harmonic(HarmonicRoad),
    /// ISO 8608 random road, stepped on the tick grid without trigonometry.
    Iso8608(Box<Iso8608Ticker>),
    /// A single (1 − cos) bump.
    Bump(BumpRoad),
    /// A (smoothed) step.
    Step(StepRoad),
    /// u = 0 everywhere.
    Flat,
}

/// Wheelbase (m) the rear input is delayed by: a₁ + a₂ of the half-car; 0 for the quarter-car,
/// which has one wheel and reads u₁ only (u₂ then equals u₁).
pub fn wheelbase_m(scenario: &Scenario) -> Result<f64, NodeError> {
    match scenario.sim.model {
        ModelKind::HalfCar => Ok(scenario.sim.half_car.wheelbase_m()),
        ModelKind::QuarterCar => Ok(0.0),
        other => Err(NodeError::NotAVehicle { model: other.name() }),
    }
}

impl RoadSource {
    /// Builds the profile `road.profile` selects, at `road.speed_kmh`, for the scenario's
    /// vehicle model. Bad values are configuration errors naming `road.<profile>` and the field.
    pub fn from_scenario(scenario: &Scenario) -> Result<Self, NodeError> {
        let road = &scenario.road;
        let wheelbase_m = wheelbase_m(scenario)?;
        let speed_m_s = road.speed_m_s();
        let in_section = |section: &'static str| {
            move |e: ParamError| NodeError::Config(ScenarioError::from_param(section, e))
        };
        Ok(match road.profile {
            RoadProfileKind::Harmonic => {
                let h = HarmonicRoad {
                    amplitude_m: road.harmonic.amplitude_m,
                    wavelength_m: road.harmonic.wavelength_m,
                    speed_m_s,
                    wheelbase_m,
                };
                h.validate().map_err(in_section("road.harmonic"))?;
                Self::Harmonic(h)
            }
            RoadProfileKind::Iso8608 => {
                let params = Iso8608Params {
                    class: road.iso8608.class,
                    seed: road.iso8608.seed,
                    harmonics: road.iso8608.harmonics,
                    speed_m_s,
                    wheelbase_m,
                    ..Iso8608Params::default()
                };
                let iso = Iso8608Road::new(params).map_err(in_section("road.iso8608"))?;
                let ticker = Iso8608Ticker::new(iso, scenario.step_s()).map_err(in_section("sim"))?;
                Self::Iso8608(Box::new(ticker))
            }
            RoadProfileKind::Bump => Self::Bump(
                BumpRoad::new(BumpParams {
                    height_m: road.bump.height_m,
                    length_m: road.bump.length_m,
                    start_m: road.bump.start_m,
                    speed_m_s,
                    wheelbase_m,
                })
                .map_err(in_section("road.bump"))?,
            ),
            RoadProfileKind::Step => Self::Step(
                StepRoad::new(StepParams {
                    height_m: road.step.height_m,
                    start_s: road.step.start_s,
                    rise_s: road.step.rise_s,
                    speed_m_s,
                    wheelbase_m,
                })
                .map_err(in_section("road.step"))?,
            ),
            RoadProfileKind::Flat => Self::Flat,
        })
    }

    /// The inputs at tick `j`, t_j = j·`step_s`. Ticks must not go backwards for the ISO 8608
    /// ticker (an earlier tick is evaluated exactly instead, at O(N) trigonometry).
    pub fn sample(&mut self, j: u64, step_s: f64) -> RoadSample {
        let t = j as f64 * step_s;
        match self {
            Self::Harmonic(r) => RoadProfile::sample(r, t),
            Self::Iso8608(ticker) => {
                if ticker.tick() > j {
                    return ticker.road().sample(t);
                }
                while ticker.tick() < j {
                    ticker.advance();
                }
                ticker.sample()
            }
            Self::Bump(r) => r.sample(t),
            Self::Step(r) => r.sample(t),
            Self::Flat => RoadSample::default(),
        }
    }

    /// The inputs at time `t_s` on the profile, evaluated there (the ISO 8608 road exactly, at
    /// O(N) trigonometry): for a road whose time no longer is the tick's ([`crate::parameters::RoadClock`]).
    pub fn sample_at(&self, t_s: f64) -> RoadSample {
        match self {
            Self::Harmonic(r) => RoadProfile::sample(r, t_s),
            Self::Iso8608(ticker) => ticker.road().sample(t_s),
            Self::Bump(r) => r.sample(t_s),
            Self::Step(r) => r.sample(t_s),
            Self::Flat => RoadSample::default(),
        }
    }
}
