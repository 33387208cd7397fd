//! The summary's second pass over a recording: what the model's metrics need, in memory that
//! does not grow with the run (the MSD's step segment aside), and the repeated ticks' hashes.
//!
//! The metrics are extremes over time windows (steady-state amplitudes over the last whole road
//! periods, an oscillation's third and last quarter) and, for the MSD, the step's segment. The
//! first pass ([`crate::scan`]) gives each series' first and last tick and the road's period, so
//! the windows are known before the second pass; it keeps, per window, the first, smallest,
//! largest and last sample. [`MetricsPass::signal`] returns those with the series' first and last
//! sample: a signal on which the metric functions of [`crate::metrics`] give exactly what they
//! give on the whole series, since they read the series only through its ends and the extremes
//! inside those windows.

use crate::metrics::{
    quarter_edges, step_response, tail_start, whole_periods_window, StepResponse, StepSpan,
};
use crate::scan::{ConflictCheck, DecodeFailure, ScanResult};
use crate::series::{RecordedModel, RecordedState, Signal};

/// The first, smallest, largest and last sample seen in one window.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Extremes {
    first: Option<(f64, f64)>,
    min: Option<(f64, f64)>,
    max: Option<(f64, f64)>,
    last: Option<(f64, f64)>,
}

impl Extremes {
    pub(crate) fn add(&mut self, t: f64, v: f64) {
        self.first.get_or_insert((t, v));
        if self.min.is_none_or(|(_, m)| v < m) {
            self.min = Some((t, v));
        }
        if self.max.is_none_or(|(_, m)| v > m) {
            self.max = Some((t, v));
        }
        self.last = Some((t, v));
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.first.is_none()
    }

    pub(crate) fn samples(&self) -> impl Iterator<Item = (f64, f64)> {
        [self.first, self.min, self.max, self.last].into_iter().flatten()
    }
}

/// One window of one column: samples with `lo_s` ≤ t < `hi_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window {
    column: usize,
    lo_s: f64,
    hi_s: f64,
}

/// The windows `model`'s metrics read, from the first pass's shape; `period_s` is the road's
/// (vehicle models).
fn windows(model: RecordedModel, scan: &ScanResult, period_s: Option<f64>) -> Vec<Window> {
    let (Some(first), Some(last)) = (scan.shape.first, scan.shape.last) else { return Vec::new() };
    let tail = |columns: &[usize]| -> Vec<Window> {
        let Some((_, window_s)) = period_s.and_then(|p| whole_periods_window(scan.shape.duration_s(), p))
        else {
            return Vec::new();
        };
        let lo_s = tail_start(last.t_s, window_s);
        columns.iter().map(|c| Window { column: *c, lo_s, hi_s: f64::INFINITY }).collect()
    };
    match model {
        RecordedModel::HalfCar => tail(&[0, 1]),
        RecordedModel::QuarterCar => tail(&[0]),
        RecordedModel::Msd => Vec::new(),
        // The oscillators: the third and last quarter of the run (growth or steady state).
        _ => {
            let (third, fourth) = quarter_edges(first.t_s, last.t_s);
            vec![
                Window { column: 0, lo_s: third, hi_s: fourth },
                Window { column: 0, lo_s: fourth, hi_s: f64::INFINITY },
            ]
        }
    }
}

/// The MSD's first step, from the reference topic if recorded, else the state's r.
fn msd_step(scan: &ScanResult) -> Option<StepSpan> {
    let states = &scan.shape;
    if scan.reference_shape.in_order > 0 {
        let n = states.in_order.min(scan.reference_shape.in_order);
        scan.reference_shape.steps.span(n)
    } else {
        states.steps.span(states.in_order)
    }
}

/// The second pass (see the module documentation).
#[derive(Debug)]
pub struct MetricsPass<'a> {
    scan: &'a ScanResult,
    windows: Vec<Window>,
    extremes: Vec<Extremes>,
    step: Option<StepSpan>,
    /// (t, y) of the step's segment.
    segment: Vec<(f64, f64)>,
    newest: Option<u64>,
    in_order: usize,
    conflicts: ConflictCheck,
}

impl<'a> MetricsPass<'a> {
    /// The pass for the model `scan` found; `period_s` is the road's (vehicle models: the
    /// scenario's harmonic road, else the period of the recorded road input).
    pub fn new(scan: &'a ScanResult, period_s: Option<f64>) -> Self {
        let windows = scan.model.map(|m| windows(m, scan, period_s)).unwrap_or_default();
        let step = (scan.model == Some(RecordedModel::Msd)).then(|| msd_step(scan)).flatten();
        Self {
            scan,
            extremes: vec![Extremes::default(); windows.len()],
            windows,
            step,
            segment: Vec::new(),
            newest: None,
            in_order: 0,
            conflicts: ConflictCheck::default(),
        }
    }

    /// Whether the pass has anything to read.
    pub fn needed(&self) -> bool {
        !self.windows.is_empty() || self.step.is_some() || self.scan.has_repeats()
    }

    /// Adds one message (the same stream as the first pass).
    pub fn add(&mut self, topic: &str, seq: u32, data: &[u8]) -> Result<(), DecodeFailure> {
        self.conflicts.add(self.scan, topic, seq, data);
        let Some(model) = self.scan.model.filter(|m| m.state_topic() == topic) else { return Ok(()) };
        let row = model.row(data).map_err(|message| DecodeFailure {
            topic: topic.to_string(),
            index: 0,
            ros_type: model.ros_type(),
            message,
        })?;
        for (w, e) in self.windows.iter().zip(&mut self.extremes) {
            if row.t_s >= w.lo_s && row.t_s < w.hi_s {
                e.add(row.t_s, row.values[w.column]);
            }
        }
        // Taken in order as the first pass took it: the step's segment is by that index.
        if self.newest.is_none_or(|n| row.seq > n) {
            self.newest = Some(row.seq);
            if self.step.is_some_and(|s| (s.start..s.end).contains(&self.in_order)) {
                self.segment.push((row.t_s, row.values[0]));
            }
            self.in_order += 1;
        }
        Ok(())
    }

    /// Column `column` of the model's state, as much of it as the metrics read (see the module
    /// documentation).
    pub fn signal(&self, name: &str, column: usize) -> Signal {
        let ends = [self.scan.shape.first, self.scan.shape.last].into_iter().flatten();
        let mut samples: Vec<(f64, f64)> = ends.map(|r| (r.t_s, r.values[column])).collect();
        for (w, e) in self.windows.iter().zip(&self.extremes) {
            if w.column == column {
                samples.extend(e.samples());
            }
        }
        Signal::from_samples(name, samples)
    }

    /// The MSD's response to the first step of its reference.
    pub fn step(&self) -> Option<StepResponse> {
        let level = self.step?.level;
        let (t, y): (Vec<f64>, Vec<f64>) = self.segment.iter().copied().unzip();
        step_response(&t, &y, level)
    }

    /// Sequence numbers recorded with different contents, per topic.
    pub fn conflicting(&self) -> std::collections::BTreeMap<String, u64> {
        self.conflicts.conflicting()
    }
}

#[cfg(test)]
#[path = "metrics_pass_tests.rs"]
mod tests;
