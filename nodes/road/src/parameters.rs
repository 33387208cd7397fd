//! The road node's ROS 2 parameters: the speed and the profile's amplitude, changeable while it
//! runs.
//!
//! | profile | parameters (`ros2 param` names = `[road]` fields) |
//! |---|---|
//! | harmonic | `speed_kmh`, `harmonic.amplitude_m` |
//! | bump | `speed_kmh`, `bump.height_m` |
//! | step | `speed_kmh`, `step.height_m` |
//! | iso8608 | `speed_kmh` (the class sets the amplitude) |
//!
//! A new value is checked as `--set road.<name>=<value>` would be at start-up and the profile
//! built again with it ([`RoadSource::from_scenario`]); a refusal is the
//! `SetParametersResult.reason` the client gets. The node's loop takes an accepted profile at
//! the next sample it publishes — the first one computed with it, recorded as a
//! [`fracsim_msgs::ParameterChange`] with that tick — and keeps the distance travelled: the
//! vehicle goes on from where it is on the road at the new speed ([`RoadClock`]).

use crossbeam_channel::Receiver;
use fracsim_dynamics::road::RoadSample;
use fracsim_scenario::{RoadProfileKind, Scenario};
use fracsim_transport::ros2::{parameters_with_changes, Accepted, NodeParameters, ParamValue};

use crate::profile::RoadSource;

/// A profile built with an accepted change (and every change before it), and its speed (m/s).
#[derive(Debug)]
pub struct RebuiltRoad {
    /// The profile.
    pub source: RoadSource,
    /// The speed it runs at (m/s).
    pub speed_m_s: f64,
}

/// An accepted parameter change and the road built with it.
pub type RoadChange = Accepted<RebuiltRoad>;

/// The parameters the scenario's road offers, with their configured values.
pub fn declared(scenario: &Scenario) -> Vec<(String, ParamValue)> {
    let road = &scenario.road;
    let mut params = vec![("speed_kmh".to_string(), ParamValue::Double(road.speed_kmh))];
    let amplitude = match road.profile {
        RoadProfileKind::Harmonic => Some(("harmonic.amplitude_m", road.harmonic.amplitude_m)),
        RoadProfileKind::Bump => Some(("bump.height_m", road.bump.height_m)),
        RoadProfileKind::Step => Some(("step.height_m", road.step.height_m)),
        RoadProfileKind::Iso8608 | RoadProfileKind::Flat => None,
    };
    params.extend(amplitude.map(|(n, x)| (n.to_string(), ParamValue::Double(x))));
    params
}

fn rebuild(current: &Scenario, name: &str, value: &ParamValue) -> Result<(Scenario, RebuiltRoad), String> {
    let changed = current.with_set(&format!("road.{name}"), &value.to_toml()).map_err(|e| e.to_string())?;
    let source = RoadSource::from_scenario(&changed).map_err(|e| e.to_string())?;
    let speed_m_s = changed.road.speed_m_s();
    Ok((changed, RebuiltRoad { source, speed_m_s }))
}

/// The parameters for the ROS 2 node, and the receiver of the changes it accepts (first the
/// start-up values).
pub fn parameters(scenario: &Scenario) -> (NodeParameters, Receiver<RoadChange>) {
    parameters_with_changes(declared(scenario), scenario.clone(), rebuild)
}

/// The road's own time: where on its profile tick j is. Until the speed changes, t_j = j·h
/// exactly (the profile is stepped tick by tick). A new speed v' at tick j keeps the distance
/// travelled x = v·(t_j + shift): the shift becomes x / v' − t_j, and the profile is then
/// evaluated at t_j + shift.
#[derive(Debug, Clone)]
pub struct RoadClock {
    source: RoadSource,
    speed_m_s: f64,
    shift_s: f64,
}

impl RoadClock {
    /// The profile as configured, at `speed_m_s`.
    pub fn new(source: RoadSource, speed_m_s: f64) -> Self {
        Self { source, speed_m_s, shift_s: 0.0 }
    }

    /// Runs `change`'s profile from tick `j` on, at the same place on the road.
    pub fn take(&mut self, road: RebuiltRoad, j: u64, step_s: f64) {
        if road.speed_m_s != self.speed_m_s {
            let t = j as f64 * step_s;
            let x_m = self.speed_m_s * (t + self.shift_s);
            self.shift_s = x_m / road.speed_m_s - t;
            self.speed_m_s = road.speed_m_s;
        }
        self.source = road.source;
    }

    /// The inputs at tick `j`.
    pub fn sample(&mut self, j: u64, step_s: f64) -> RoadSample {
        if self.shift_s == 0.0 {
            self.source.sample(j, step_s)
        } else {
            self.source.sample_at(j as f64 * step_s + self.shift_s)
        }
    }
}
