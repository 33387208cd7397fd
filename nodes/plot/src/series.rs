//! Time series of a recording's model state: which model was recorded, the few fields of its
//! state the summary and the plots use, by tick, and the panels the papers plot.

use fracsim_dynamics::models::MAX_OUTPUTS;
use fracsim_msgs::{Message, Reference, RosMessage, StateMessage};
use serde::de::DeserializeOwned;

use crate::metrics_pass::Extremes;
use crate::recording::{decode_cdr, Recording, RecordingError};

/// Fields kept per tick of a tracked topic (see [`RecordedModel::row`]).
pub const SERIES_COLUMNS: usize = 4;

/// The model a recording holds, found from its state topic: one of the sim's models.
pub use fracsim_scenario::ModelKind as RecordedModel;

/// One tick of a tracked topic: its tick, simulation time and the fields kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Tick index.
    pub seq: u64,
    /// Simulation time (s).
    pub t_s: f64,
    /// The fields, in the order [`RecordedModel::row`] gives for the topic.
    pub values: [f64; SERIES_COLUMNS],
}

fn row<M: Message + DeserializeOwned>(
    data: &[u8],
    f: impl Fn(&M) -> [f64; SERIES_COLUMNS],
) -> Result<Row, String> {
    let m = decode_cdr::<M>(data)?;
    Ok(Row { seq: m.seq(), t_s: m.stamp().as_secs_f64(), values: f(&m) })
}

/// The first model (in [`RecordedModel::ALL`] order) whose state topic `has_state` says the
/// recording holds.
pub fn detect_model(has_state: impl Fn(&str) -> bool) -> Option<RecordedModel> {
    RecordedModel::ALL.iter().copied().find(|m| has_state(m.state_topic()))
}

/// The model whose state topic is `topic`.
pub fn model_of_topic(topic: &str) -> Option<RecordedModel> {
    detect_model(|t| t == topic)
}

/// What the plot reads from a model's state messages.
pub trait RecordedState {
    /// The model's state message type (`pkg/msg/Type`).
    fn ros_type(self) -> &'static str;
    /// The column of [`RecordedState::row`] holding the front road input, where there is one.
    fn road_column(self) -> Option<usize>;
    /// The column holding the reference r, where there is one (the MSD).
    fn reference_column(self) -> Option<usize>;
    /// Decodes one state message and keeps the fields used: half-car (y_C, φ, u₁),
    /// quarter-car (z_s, z_u, u, f), MSD (y, r, u), the others their first two fields (VdP
    /// x, y; third order x, x'; Bagley–Torvik y, ẏ).
    fn row(self, data: &[u8]) -> Result<Row, String>;
}

/// The state fields kept per tick, by name (the first two fields for a model not listed).
fn kept_fields(model: RecordedModel) -> Option<[&'static str; SERIES_COLUMNS]> {
    match model {
        RecordedModel::HalfCar => Some(["y_c", "phi", "u1", ""]),
        RecordedModel::QuarterCar => Some(["z_s", "z_u", "u", "f"]),
        RecordedModel::Msd => Some(["y", "r", "u", ""]),
        _ => None,
    }
}

/// A row of `S` keeping `kept` (names of `S::FIELDS`; an empty or unknown name is 0), or its
/// first two fields.
fn state_row<S: StateMessage>(
    data: &[u8],
    kept: Option<[&'static str; SERIES_COLUMNS]>,
) -> Result<Row, String> {
    row::<S>(data, |m| {
        let mut all = [0.0; MAX_OUTPUTS];
        m.fields_into(&mut all);
        let index = |name: &str| S::FIELDS.iter().position(|f| *f == name);
        let kept = kept.unwrap_or([S::FIELDS[0], S::FIELDS.get(1).copied().unwrap_or(""), "", ""]);
        kept.map(|name| index(name).map_or(0.0, |i| all[i]))
    })
}

macro_rules! recorded_state {
    ($(($kind:ident, $name:ident, $model:ty, $state:ty, $controlled:tt, $doc:literal)),+ $(,)?) => {
        impl RecordedState for RecordedModel {
            fn ros_type(self) -> &'static str {
                match self { $(Self::$kind => <$state as RosMessage>::ROS_TYPE,)+ }
            }
            fn road_column(self) -> Option<usize> {
                self.has_road().then_some(2)
            }
            fn reference_column(self) -> Option<usize> {
                matches!(self, Self::Msd).then_some(1)
            }
            fn row(self, data: &[u8]) -> Result<Row, String> {
                match self { $(Self::$kind => state_row::<$state>(data, kept_fields(self)),)+ }
            }
        }

        /// The names of the first two state fields of `model` (the panels of the models without
        /// panels of their own).
        pub fn first_fields(model: RecordedModel) -> [&'static str; 2] {
            let two = |f: &'static [&'static str]| [f[0], f.get(1).copied().unwrap_or("")];
            match model { $(RecordedModel::$kind => two(<$state as StateMessage>::FIELDS),)+ }
        }
    };
}
fracsim_scenario::for_each_model!(recorded_state);

/// The name of the first state field of `model`.
pub fn first_field(model: RecordedModel) -> &'static str {
    first_fields(model)[0]
}

/// Decodes one reference message: (r).
pub fn reference_row(data: &[u8]) -> Result<Row, String> {
    row::<Reference>(data, |m| [m.r, 0.0, 0.0, 0.0])
}

/// The rows of one topic sorted by tick, one per tick: a repeated tick keeps the one received
/// last (a sim stopped right after a periodic status sends its final status with the same tick;
/// the other repeats of one run are identical).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TickSeries {
    rows: Vec<Row>,
}

impl TickSeries {
    /// Sorts `rows` (in file order) by tick, keeping the last received of each tick.
    pub fn by_tick(rows: Vec<Row>) -> Self {
        let mut rows = last_received_by_tick(rows, |r| r.seq);
        rows.shrink_to_fit();
        Self { rows }
    }

    /// The tick of each row, in order.
    pub fn seqs(&self) -> impl Iterator<Item = u64> + '_ {
        self.rows.iter().map(|r| r.seq)
    }

    /// Number of ticks.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there is no tick.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Field `column` against simulation time, named `name`.
    pub fn signal(&self, name: &str, column: usize) -> Signal {
        Signal {
            name: name.to_string(),
            t_s: self.rows.iter().map(|r| r.t_s).collect(),
            values: self.rows.iter().map(|r| r.values.get(column).copied().unwrap_or(f64::NAN)).collect(),
        }
    }
}

/// `items` (in file order) sorted by tick, one per tick: the last received of a repeated tick.
fn last_received_by_tick<T>(mut items: Vec<T>, tick: impl Fn(&T) -> u64) -> Vec<T> {
    items.reverse();
    // Stable: within a tick the last received comes first, and dedup keeps it.
    items.sort_by_key(&tick);
    items.dedup_by(|a, b| tick(a) == tick(b));
    items
}

/// Every message of `M::TOPIC` in an in-memory [`Recording`], decoded, sorted by tick, one per
/// tick as [`TickSeries::by_tick`] keeps them.
pub fn by_tick<M: Message + DeserializeOwned>(rec: &Recording) -> Result<Vec<M>, RecordingError> {
    by_tick_on(rec, M::TOPIC)
}

/// [`by_tick`] for `topic`, which carries `M` (a measured-state topic).
pub fn by_tick_on<M: Message + DeserializeOwned>(
    rec: &Recording,
    topic: &str,
) -> Result<Vec<M>, RecordingError> {
    Ok(last_received_by_tick(rec.decode_topic::<M>(topic)?, M::seq))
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

impl Signal {
    /// A signal of `samples` (t, value), sorted by time, one per time.
    pub fn from_samples(name: &str, mut samples: Vec<(f64, f64)>) -> Self {
        samples.sort_by(|a, b| a.0.total_cmp(&b.0));
        samples.dedup_by(|a, b| a.0 == b.0);
        Self {
            name: name.to_string(),
            t_s: samples.iter().map(|s| s.0).collect(),
            values: samples.iter().map(|s| s.1).collect(),
        }
    }
}

/// Where the plotted signals come from: the whole series ([`TickSeries`]) or one decimated to
/// the picture ([`Decimated`]).
pub trait SignalSource {
    /// Field `column` against simulation time, named `name`.
    fn signal(&self, name: &str, column: usize) -> Signal;
    /// Whether there is no sample.
    fn is_empty(&self) -> bool;
}

impl SignalSource for TickSeries {
    fn signal(&self, name: &str, column: usize) -> Signal {
        TickSeries::signal(self, name, column)
    }
    fn is_empty(&self) -> bool {
        TickSeries::is_empty(self)
    }
}

/// A series decimated for a picture `buckets` pixels wide: per pixel column and field, the
/// first, smallest, largest and last sample (a line through them looks like the line through
/// every sample), in memory that does not grow with the series.
#[derive(Debug, Clone)]
pub struct Decimated {
    t0_s: f64,
    t1_s: f64,
    buckets: Vec<[Extremes; SERIES_COLUMNS]>,
}

impl Decimated {
    /// Buckets over `t0_s..=t1_s` (the series' first and last tick).
    pub fn new(t0_s: f64, t1_s: f64, buckets: usize) -> Self {
        Self { t0_s, t1_s, buckets: vec![[Extremes::default(); SERIES_COLUMNS]; buckets.max(1)] }
    }

    /// Adds a row (any order).
    pub fn add(&mut self, row: &Row) {
        let n = self.buckets.len();
        let span = self.t1_s - self.t0_s;
        let x = if span > 0.0 { (row.t_s - self.t0_s) / span } else { 0.0 };
        // Truncation to a bucket index; NaN and times outside the span land in the end buckets.
        let b = ((x * n as f64) as usize).min(n - 1);
        for (e, v) in self.buckets[b].iter_mut().zip(row.values) {
            e.add(row.t_s, v);
        }
    }
}

impl SignalSource for Decimated {
    fn signal(&self, name: &str, column: usize) -> Signal {
        let samples = self.buckets.iter().filter_map(|b| b.get(column)).flat_map(Extremes::samples).collect();
        Signal::from_samples(name, samples)
    }
    fn is_empty(&self) -> bool {
        self.buckets.iter().all(|b| b[0].is_empty())
    }
}

/// A group of signals drawn on one set of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Axis label with unit, e.g. `y_C (m)`.
    pub y_desc: String,
    /// The signals.
    pub signals: Vec<Signal>,
}

/// The reference r by tick: the `/fracsim/reference` topic if recorded, else the MSD state's r.
pub fn msd_reference(references: &impl SignalSource, states: &impl SignalSource) -> Signal {
    if references.is_empty() {
        states.signal("r", 1)
    } else {
        references.signal("r", 0)
    }
}

/// The panels plotted for `model` from its `states` (and, for the MSD, the `references`): the
/// quantities the papers plot.
pub fn panels(
    model: RecordedModel,
    states: &impl SignalSource,
    references: &impl SignalSource,
) -> Vec<Panel> {
    let panel = |y_desc: &str, signals: Vec<Signal>| Panel { y_desc: y_desc.to_string(), signals };
    let s = |name: &str, column: usize| states.signal(name, column);
    match model {
        RecordedModel::HalfCar => vec![
            panel("y_C (m)", vec![s("y_C", 0), s("u1 (road, front)", 2)]),
            panel("φ (rad)", vec![s("φ", 1)]),
        ],
        RecordedModel::QuarterCar => vec![
            panel("displacement (m)", vec![s("z_s", 0), s("z_u", 1), s("u (road)", 2)]),
            panel("actuator force f (N)", vec![s("f", 3)]),
        ],
        RecordedModel::Msd => vec![
            panel("position (m)", vec![s("y", 0), msd_reference(references, states)]),
            panel("force u (N)", vec![s("u", 2)]),
        ],
        RecordedModel::ThirdOrder => vec![panel("x", vec![s("x", 0)]), panel("x'", vec![s("x'", 1)])],
        other => {
            let [a, b] = first_fields(other);
            vec![panel(a, vec![s(a, 0)]), panel(b, vec![s(b, 1)])]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Decimated, Row, SignalSource, TickSeries};

    #[test]
    fn a_decimated_series_keeps_each_columns_extremes_in_at_most_four_samples() {
        let rows: Vec<Row> = (0..100_000u64)
            .map(|k| {
                let t = k as f64 * 1e-3;
                Row { seq: k, t_s: t, values: [(7.0 * t).sin() + (k % 13) as f64 * 1e-3, -t, 0.0, 0.0] }
            })
            .collect();
        let mut d = Decimated::new(0.0, 99.999, 1000);
        rows.iter().for_each(|r| d.add(r));
        let whole = TickSeries::by_tick(rows);
        for column in [0, 1] {
            let (w, s) = (whole.signal("s", column), d.signal("s", column));
            assert!(s.t_s.len() <= 4 * 1000 && s.t_s.len() >= 2 * 1000, "{} samples", s.t_s.len());
            // Each pixel column: the same extremes as the whole series over its time span.
            for b in 0..1000 {
                let in_bucket = |t: &f64| ((t / 99.999 * 1000.0) as usize).min(999) == b;
                let extremes = |sig: &super::Signal| {
                    sig.t_s
                        .iter()
                        .zip(&sig.values)
                        .filter(|(t, _)| in_bucket(t))
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, v)| (lo.min(*v), hi.max(*v)))
                };
                assert_eq!(extremes(&w), extremes(&s), "column {column}, bucket {b}");
            }
            assert_eq!((s.t_s[0], s.t_s.last()), (0.0, w.t_s.last()), "ends kept");
        }
        assert!(!SignalSource::is_empty(&d));
    }
}
