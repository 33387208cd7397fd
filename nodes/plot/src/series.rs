//! Time series of a recording's model state: which model was recorded, and its signals against
//! simulation time (from the messages' stamps, sorted by tick).

use fracsim_msgs::{HalfCarState, Message, MsdState, QuarterCarState, Reference, ThirdOrderState, VdpState};

use crate::recording::{Recording, RecordingError};

/// The model a recording holds, found from its state topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordedModel {
    /// `/fracsim/half_car/state`.
    HalfCar,
    /// `/fracsim/quarter_car/state`.
    QuarterCar,
    /// `/fracsim/msd/state`.
    Msd,
    /// `/fracsim/vdp/state`.
    Vdp,
    /// `/fracsim/third_order/state`.
    ThirdOrder,
}

impl RecordedModel {
    /// The first model whose state topic is in the recording.
    pub fn detect(rec: &Recording) -> Option<Self> {
        [
            (HalfCarState::TOPIC, Self::HalfCar),
            (QuarterCarState::TOPIC, Self::QuarterCar),
            (MsdState::TOPIC, Self::Msd),
            (VdpState::TOPIC, Self::Vdp),
            (ThirdOrderState::TOPIC, Self::ThirdOrder),
        ]
        .into_iter()
        .find(|(topic, _)| rec.topics.get(*topic).is_some_and(|t| !t.messages.is_empty()))
        .map(|(_, m)| m)
    }
}

/// One sampled signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// Legend text, e.g. `y_C`.
    pub name: String,
    /// Simulation time of each sample (s).
    pub t_s: Vec<f64>,
    /// The values.
    pub values: Vec<f64>,
}

/// A group of signals drawn on one set of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Axis label with unit, e.g. `y_C (m)`.
    pub y_desc: String,
    /// The signals.
    pub signals: Vec<Signal>,
}

/// Messages of `M::TOPIC` sorted by tick, one per tick: a repeated tick keeps the one received
/// last (a sim stopped right after a periodic status sends its final status with the same tick;
/// the other repeats of one run are identical).
pub fn by_tick<M: Message>(rec: &Recording) -> Result<Vec<M>, RecordingError> {
    let mut msgs = rec.decode::<M>()?;
    msgs.reverse();
    // Stable: within a tick the last received comes first, and dedup keeps it.
    msgs.sort_by_key(|m| m.seq());
    msgs.dedup_by_key(|m| m.seq());
    Ok(msgs)
}

fn signal<M: Message>(name: &str, msgs: &[M], f: impl Fn(&M) -> f64) -> Signal {
    Signal {
        name: name.to_string(),
        t_s: msgs.iter().map(|m| m.stamp().as_secs_f64()).collect(),
        values: msgs.iter().map(f).collect(),
    }
}

/// The reference r by tick: the `/fracsim/reference` topic if recorded, else the MSD state's r.
pub fn msd_reference(rec: &Recording, states: &[MsdState]) -> Result<Signal, RecordingError> {
    let refs = by_tick::<Reference>(rec)?;
    if refs.is_empty() {
        return Ok(signal("r", states, |m| m.r));
    }
    Ok(signal("r", &refs, |m| m.r))
}

/// The panels plotted for `model`: the quantities the papers plot.
pub fn panels(rec: &Recording, model: RecordedModel) -> Result<Vec<Panel>, RecordingError> {
    let panel = |y_desc: &str, signals: Vec<Signal>| Panel { y_desc: y_desc.to_string(), signals };
    Ok(match model {
        RecordedModel::HalfCar => {
            let s = by_tick::<HalfCarState>(rec)?;
            vec![
                panel(
                    "y_C (m)",
                    vec![signal("y_C", &s, |m| m.y_c), signal("u1 (road, front)", &s, |m| m.u1)],
                ),
                panel("φ (rad)", vec![signal("φ", &s, |m| m.phi)]),
            ]
        }
        RecordedModel::QuarterCar => {
            let s = by_tick::<QuarterCarState>(rec)?;
            vec![
                panel(
                    "displacement (m)",
                    vec![
                        signal("z_s", &s, |m| m.z_s),
                        signal("z_u", &s, |m| m.z_u),
                        signal("u (road)", &s, |m| m.u),
                    ],
                ),
                panel("actuator force f (N)", vec![signal("f", &s, |m| m.f)]),
            ]
        }
        RecordedModel::Msd => {
            let s = by_tick::<MsdState>(rec)?;
            let r = msd_reference(rec, &s)?;
            vec![
                panel("position (m)", vec![signal("y", &s, |m| m.y), r]),
                panel("force u (N)", vec![signal("u", &s, |m| m.u)]),
            ]
        }
        RecordedModel::Vdp => {
            let s = by_tick::<VdpState>(rec)?;
            vec![panel("x", vec![signal("x", &s, |m| m.x)]), panel("y", vec![signal("y", &s, |m| m.y)])]
        }
        RecordedModel::ThirdOrder => {
            let s = by_tick::<ThirdOrderState>(rec)?;
            vec![panel("x", vec![signal("x", &s, |m| m.x)]), panel("x'", vec![signal("x'", &s, |m| m.dx)])]
        }
    })
}
