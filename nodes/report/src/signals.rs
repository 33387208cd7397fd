//! Reading a recorded state topic: one message per tick, in tick order.

use std::path::Path;

use fracsim_msgs::Message;
use fracsim_plot::recording::Recording;
use fracsim_plot::series::{by_tick, Signal};

use crate::ReportError;

/// Every `M` of the recording at `path`, one per tick (a finalised recording with at least two).
pub fn states<M: Message>(path: &Path) -> Result<Vec<M>, ReportError> {
    let bad = |message: String| ReportError::Recording { path: path.to_path_buf(), message };
    let rec = Recording::open(path).map_err(|e| bad(e.to_string()))?;
    if !rec.finalised {
        return Err(bad("the recording is not finalised".into()));
    }
    let states = by_tick::<M>(&rec).map_err(|e| bad(e.to_string()))?;
    if states.len() < 2 {
        return Err(bad(format!("{} holds {} messages; a run needs at least two", M::TOPIC, states.len())));
    }
    Ok(states)
}

/// A named signal of `states` over their stamps.
pub fn signal<M>(name: &str, states: &[M], stamp: impl Fn(&M) -> f64, value: impl Fn(&M) -> f64) -> Signal {
    Signal {
        name: name.into(),
        t_s: states.iter().map(&stamp).collect(),
        values: states.iter().map(value).collect(),
    }
}

/// (t, value) points of `states`, every `stride`-th one.
pub fn points<M>(
    states: &[M],
    stride: usize,
    x: impl Fn(&M) -> f64,
    y: impl Fn(&M) -> f64,
) -> Vec<(f64, f64)> {
    states.iter().step_by(stride.max(1)).map(|m| (x(m), y(m))).collect()
}
