//! The run summary printed by the launcher: per-topic counts and tick gaps, the model's metrics
//! beside the reference values, and the sim's last status. The recording streams twice: a
//! [`scan`] and a [`MetricsPass`], in memory that does not grow with the file (the MSD's step
//! segment aside: 16 bytes per tick of it).

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use fracsim_msgs::{
    Command, FaultStatus, Message, Reference, RoadInput, SimStatus, EVENT_TOPICS, STATUS_FLAGS_FINAL,
    STATUS_FLAG_COMMAND_TIMEOUT, STATUS_FLAG_DIVERGED, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED,
    STATUS_FLAG_INPUT_HELD, STATUS_FLAG_INPUT_LOST, STATUS_FLAG_INPUT_STARVED, STATUS_FLAG_OVERLOADED,
    STATUS_FLAG_STOPPED, STATUS_PERIOD_TOPICS,
};
use fracsim_scenario::{RoadProfileKind, Scenario};

use crate::metrics::{
    half_car_steady_state, oscillation_growth, quarter_car_steady_state, tail_amplitude, HalfCarSteadyState,
    OscillationGrowth, QuarterCarSteadyState, RoadExcitation, StepResponse,
};
use crate::metrics_pass::MetricsPass;
use crate::recording::{stream_messages, RecordingError};
use crate::scan::{self, ScanResult, TopicTally};
use crate::series::{RecordedModel, Signal};

/// Message count and tick coverage of one topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicStats {
    /// The topic.
    pub topic: String,
    /// Its schema name.
    pub schema_name: String,
    /// Messages recorded.
    pub count: u64,
    /// Smallest and largest record sequence number.
    pub seq_range: Option<(u32, u32)>,
    /// Sequence numbers missing inside the range (for per-tick topics: lost samples).
    pub missing: u64,
    /// A per-tick topic of a run that ended with a final status at tick N: the ticks of 0..=N
    /// before its first and after its last recorded seq (samples lost at the start or end of
    /// the run, which no gap shows). 0 for the topics sent once per status period and without a
    /// final status.
    pub missing_at_ends: (u64, u64),
    /// Messages beyond the first of their sequence number (identical or not).
    pub duplicates: u64,
    /// Sequence numbers recorded more than once with different contents.
    pub conflicting: u64,
}

/// Identical repeats a topic may hold in one run: a road restarted within its lookahead sends
/// again at most `road.lookahead_ticks` (≤ 63) samples the sim had already been sent. More, or
/// any repeat with different contents, means the streams of more than one run are mixed (two
/// graphs on one iceoryx2 namespace or ROS 2 domain: two controllers answering one sim).
pub const REPEATS_IN_ONE_RUN: u64 = 63;

impl TopicStats {
    /// Whether this topic holds the streams of more than one run.
    pub fn mixed(&self) -> bool {
        self.conflicting > 0 || self.duplicates > REPEATS_IN_ONE_RUN
    }
}

/// The model's headline numbers.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelMetrics {
    /// Half-car on a harmonic road.
    HalfCar(HalfCarSteadyState),
    /// Quarter-car on a harmonic road.
    QuarterCar(QuarterCarSteadyState),
    /// MSD step response.
    Msd(StepResponse),
    /// Amplitude growth of an oscillator's first state field (VdP x, third order x,
    /// Bagley–Torvik y).
    Oscillation {
        /// The state field measured (the model's first).
        what: &'static str,
        /// Its amplitudes.
        growth: OscillationGrowth,
    },
    /// Amplitude of a signal over whole periods (harmonic road without a scenario to compare to).
    Amplitude {
        /// What was measured.
        what: String,
        /// Half peak-to-peak (model units).
        amplitude: f64,
        /// Window (s).
        window_s: f64,
    },
}

/// Everything the summary prints.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The recording file.
    pub path: String,
    /// Its size (bytes).
    pub size_bytes: u64,
    /// Footer and summary present.
    pub finalised: bool,
    /// Why reading stopped early, if it did.
    pub truncated: Option<String>,
    /// Per-topic statistics.
    pub topics: Vec<TopicStats>,
    /// The model recorded.
    pub model: Option<RecordedModel>,
    /// Its metrics, where they apply.
    pub metrics: Option<ModelMetrics>,
    /// The sim's last status message.
    pub last_status: Option<SimStatus>,
    /// The last fault counts (`/fracsim/faults`), if faults were injected.
    pub last_faults: Option<FaultStatus>,
    /// Input topics the recording carries (road, command, reference), for the input lines.
    pub input_topics: Vec<&'static str>,
    /// Why the run is not complete, if it is not (then no metrics are shown).
    pub incomplete: Option<String>,
    /// Parameters changed while the run went on (then the metrics, computed for the configured
    /// values, are left out).
    pub changed_while_running: Vec<String>,
    /// Per topic, the ticks the recorder itself counted missing between its messages.
    pub recorder_gaps: BTreeMap<String, u64>,
}

/// Why a recording does not hold a complete run: its last status is not a FINISHED final status.
pub fn incomplete_reason(last: Option<&SimStatus>) -> Option<String> {
    let Some(s) = last else { return Some("no sim status recorded".to_string()) };
    if s.flags & STATUS_FLAG_FINISHED != 0 && s.flags & (STATUS_FLAGS_FINAL & !STATUS_FLAG_FINISHED) == 0 {
        return None;
    }
    Some(if s.flags & STATUS_FLAG_DIVERGED != 0 {
        format!("the sim diverged at tick {}", s.seq)
    } else if s.flags & STATUS_FLAG_FAILED != 0 && s.flags & STATUS_FLAG_OVERLOADED != 0 {
        format!(
            "the run was overloaded at tick {}: more deadlines missed than its budget allows \
             (sim.max_overrun_fraction, sim.max_lateness_ms; sim.overload = \"fail\")",
            s.seq
        )
    } else if s.flags & STATUS_FLAG_FAILED != 0 && s.flags & STATUS_FLAG_INPUT_STARVED != 0 {
        format!(
            "an input was missing at more ticks than sim.max_held_fraction allows: the run stopped at tick {}",
            s.seq
        )
    } else if s.flags & STATUS_FLAG_FAILED != 0 {
        format!("the sim failed at tick {}", s.seq)
    } else if s.flags & STATUS_FLAG_STOPPED != 0 {
        format!("the sim was stopped by a signal at tick {}", s.seq)
    } else {
        format!("the recording ends at the sim's tick {} without a final status", s.seq)
    })
}

/// The last tick of a run whose last status is a final one (finished, stopped, diverged,
/// failed): every per-tick topic should run 0..=that tick.
fn final_tick(last: Option<&SimStatus>) -> Option<u64> {
    last.filter(|s| s.flags & STATUS_FLAGS_FINAL != 0).map(|s| s.seq)
}

/// The ticks of 0..=`last_tick` before `first` and after `last`.
fn outside(range: Option<(u32, u32)>, last_tick: u64) -> (u64, u64) {
    match range {
        Some((first, last)) => (u64::from(first), last_tick.saturating_sub(u64::from(last))),
        None => (0, last_tick + 1),
    }
}

fn topic_stats(scan: &ScanResult, conflicting: &BTreeMap<String, u64>) -> Vec<TopicStats> {
    let last_tick = final_tick(scan.last_status.as_ref());
    let stats = |(name, t): (&String, &TopicTally)| TopicStats {
        topic: name.clone(),
        schema_name: t.schema_name.clone(),
        count: t.count,
        seq_range: t.seqs.range(),
        // An event topic's seq says when the event took effect: its gaps lose nothing.
        missing: if EVENT_TOPICS.contains(&name.as_str()) { 0 } else { t.seqs.missing() },
        missing_at_ends: match last_tick {
            Some(n)
                if !STATUS_PERIOD_TOPICS.contains(&name.as_str())
                    && !EVENT_TOPICS.contains(&name.as_str()) =>
            {
                outside(t.seqs.range(), n)
            }
            _ => (0, 0),
        },
        // Several events may take effect at one tick.
        duplicates: if EVENT_TOPICS.contains(&name.as_str()) { 0 } else { t.repeats },
        conflicting: if EVENT_TOPICS.contains(&name.as_str()) {
            0
        } else {
            conflicting.get(name).copied().unwrap_or(0)
        },
    };
    scan.topics.iter().map(stats).collect()
}

/// The harmonic road of the scenario, or (without one) a road whose period is estimated from
/// the recorded u₁ and whose speed is unknown (NaN).
fn road_of(scenario: Option<&Scenario>) -> Option<RoadExcitation> {
    let s = scenario?;
    (s.road.profile == RoadProfileKind::Harmonic).then_some(RoadExcitation {
        speed_kmh: s.road.speed_kmh,
        amplitude_m: s.road.harmonic.amplitude_m,
        wavelength_m: s.road.harmonic.wavelength_m,
    })
}

fn whole_period_amplitude(what: &str, sig: &Signal, period_s: Option<f64>) -> Option<ModelMetrics> {
    let duration = sig.t_s.last()? - sig.t_s.first()?;
    let (_, window_s) = crate::metrics::whole_periods_window(duration, period_s?)?;
    Some(ModelMetrics::Amplitude {
        what: what.to_string(),
        amplitude: tail_amplitude(sig, window_s)?,
        window_s,
    })
}

/// The road period the vehicle models' windows use: the scenario's harmonic road, else the
/// period of the recorded road input.
fn road_period(scan: &ScanResult, scenario: Option<&Scenario>) -> Option<f64> {
    road_of(scenario).map_or_else(|| scan.shape.crossings.period_s(), |road| Some(road.period_s()))
}

fn model_metrics(
    scan: &ScanResult,
    pass: &MetricsPass,
    scenario: Option<&Scenario>,
) -> Result<Option<ModelMetrics>, SummaryError> {
    let Some(model) = scan.model else { return Ok(None) };
    let road = road_of(scenario);
    let period = road_period(scan, scenario);
    Ok(match model {
        RecordedModel::HalfCar => {
            let (y, phi) = (pass.signal("y_C", 0), pass.signal("φ", 1));
            match (road, scenario) {
                (Some(road), Some(sc)) => {
                    half_car_steady_state(&y, &phi, &road, &sc.sim.half_car)?.map(ModelMetrics::HalfCar)
                }
                _ => whole_period_amplitude("y_C (m)", &y, period),
            }
        }
        RecordedModel::QuarterCar => {
            let z = pass.signal("z_s", 0);
            match (road, scenario) {
                (Some(road), Some(sc)) => {
                    quarter_car_steady_state(&z, &road, &sc.sim.quarter_car)?.map(ModelMetrics::QuarterCar)
                }
                _ => whole_period_amplitude("z_s (m)", &z, period),
            }
        }
        RecordedModel::Msd => pass.step().map(ModelMetrics::Msd),
        other => {
            let name = crate::series::first_field(other);
            oscillation_growth(&pass.signal(name, 0))
                .map(|growth| ModelMetrics::Oscillation { what: name, growth })
        }
    })
}

/// Why a summary could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    /// Reading or decoding the recording failed.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// The frequency response could not be computed from the scenario's parameters.
    #[error("frequency response: {0}")]
    Param(#[from] fracsim_dynamics::ParamError),
}

/// Streams the recording at `path` once (twice when a topic repeats a tick) and summarises it;
/// `scenario` (the one it was recorded from) adds the frequency response and the paper's values
/// for the vehicle models.
pub fn summarize(path: &Path, scenario: Option<&Scenario>) -> Result<Summary, SummaryError> {
    let (info, scan) = scan::scan(path, false)?;
    let mut pass = MetricsPass::new(&scan, road_period(&scan, scenario));
    if pass.needed() {
        stream_messages(path, |channel, m| {
            pass.add(&channel.topic, m.sequence, &m.data).map_err(|f| scan::decode_error(path, f))
        })?;
    }
    let metrics = model_metrics(&scan, &pass, scenario)?;
    let last_status = scan.last_status;
    // A file closed by rotation holds part of a run: its end is in a later file.
    let part = info.recorder_stop.as_deref() == Some("rotated");
    let topics = topic_stats(&scan, &pass.conflicting());
    // Two runs in one file make every number meaningless, whatever the last status says.
    let mixed = topics.iter().find(|t| t.mixed()).map(|t| {
        format!(
            "streams of more than one run are mixed: {} holds {} repeated ticks, {} of them with \
             different contents (two graphs on one iceoryx2 namespace or ROS 2 domain?)",
            t.topic, t.duplicates, t.conflicting
        )
    });
    let incomplete = match mixed {
        Some(why) => Some(why),
        None if part => None,
        None => incomplete_reason(last_status.as_ref()),
    };
    let input_topics = [RoadInput::TOPIC, Command::TOPIC, Reference::TOPIC]
        .into_iter()
        .filter(|t| scan.topics.contains_key(*t))
        .collect();
    // Metrics of an incomplete run would be read as results, and those of a run whose
    // parameters changed compare it with a scenario it no longer was: leave them out.
    let changed_while_running = scan.changed_while_running.clone();
    let metrics = if incomplete.is_some() || !changed_while_running.is_empty() { None } else { metrics };
    Ok(Summary {
        path: info.path.display().to_string(),
        size_bytes: info.size_bytes,
        finalised: info.finalised,
        truncated: info.truncated,
        topics,
        model: scan.model,
        metrics,
        last_status,
        last_faults: scan.last_faults,
        input_topics,
        incomplete,
        changed_while_running,
        recorder_gaps: info.recorder_gaps,
    })
}

fn pct(measured: f64, reference: f64) -> f64 {
    100.0 * (measured - reference) / reference
}

impl fmt::Display for ModelMetrics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::HalfCar(h) => {
                writeln!(f, "steady state over the last {} road periods ({:.2} s):", h.periods, h.window_s)?;
                writeln!(
                    f,
                    "  {:<6} {:>10} {:>20} {:>18}",
                    "", "measured", "frequency response", "paper (seed 000)"
                )?;
                let paper = |v: Option<f64>| v.map_or("-".to_string(), |p| format!("{p}"));
                writeln!(
                    f,
                    "  {:<6} {:>8.4} m {:>11.4} m ({:+.1} %) {:>16}",
                    "y_C",
                    h.y_c,
                    h.fr_y_c,
                    pct(h.y_c, h.fr_y_c),
                    paper(h.paper.map(|p| p.0)) + " m"
                )?;
                writeln!(
                    f,
                    "  {:<6} {:>6.4} rad {:>9.4} rad ({:+.1} %) {:>14}",
                    "φ",
                    h.phi,
                    h.fr_phi,
                    pct(h.phi, h.fr_phi),
                    paper(h.paper.map(|p| p.1)) + " rad"
                )
            }
            Self::QuarterCar(q) => writeln!(
                f,
                "z_s amplitude over the last {:.2} s: {:.4} m (passive frequency response {:.4} m)",
                q.window_s, q.z_s, q.fr_z_s_passive
            ),
            Self::Msd(s) => {
                let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4} s"));
                writeln!(f, "step to r = {} at t = {:.3} s:", s.final_value, s.start_s)?;
                writeln!(
                    f,
                    "  rise (10→90 %) {}, settling (2 %) {}, overshoot {:.2} %, steady-state error {:.2e}",
                    opt(s.metrics.rise_time_s),
                    opt(s.metrics.settling_time_s),
                    s.metrics.overshoot_pct,
                    s.metrics.steady_state_error
                )
            }
            Self::Oscillation { what, growth: o } => writeln!(
                f,
                "{what} amplitude: {:.4} over the third quarter, {:.4} over the last (ratio {:.4})",
                o.previous,
                o.last,
                o.ratio()
            ),
            Self::Amplitude { what, amplitude, window_s } => {
                writeln!(f, "{what} amplitude over the last {window_s:.2} s: {amplitude:.4}")
            }
        }
    }
}

/// The status's drop count, with the publishers that dropped: `0`, or
/// `36708 (/clock 36700, state 8)`.
pub fn dropped_text(s: &SimStatus) -> String {
    let parts: Vec<String> = [
        ("state", s.dropped_state),
        ("measured state", s.dropped_measured_state),
        ("DAC", s.dropped_dac),
        ("status", s.dropped_status),
        ("faults", s.dropped_fault_status),
        ("/clock", s.dropped_clock),
    ]
    .iter()
    .filter(|(_, n)| *n > 0)
    .map(|(what, n)| format!("{what} {n}"))
    .collect();
    if parts.is_empty() {
        s.dropped.to_string()
    } else {
        format!("{} ({})", s.dropped, parts.join(", "))
    }
}

fn flags(bits: u32) -> String {
    let names: Vec<&str> = [
        (STATUS_FLAG_FINISHED, "finished"),
        (STATUS_FLAG_DIVERGED, "DIVERGED"),
        (STATUS_FLAG_FAILED, "FAILED"),
        (STATUS_FLAG_STOPPED, "STOPPED"),
        (STATUS_FLAG_COMMAND_TIMEOUT, "command timeout"),
        (STATUS_FLAG_INPUT_HELD, "input held"),
        (STATUS_FLAG_INPUT_LOST, "INPUT LOST"),
        (STATUS_FLAG_OVERLOADED, "OVERLOADED"),
        (STATUS_FLAG_INPUT_STARVED, "INPUT STARVED"),
    ]
    .iter()
    .filter(|(b, _)| bits & b != 0)
    .map(|(_, n)| *n)
    .collect();
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let state = if self.finalised {
            "finalised"
        } else {
            "NOT finalised (no footer/summary; `fracsim-recorder recover IN OUT` rewrites it)"
        };
        writeln!(f, "recording: {} ({:.1} kB, {state})", self.path, self.size_bytes as f64 / 1e3)?;
        if let Some(t) = &self.truncated {
            writeln!(f, "  read stopped early: {t}")?;
        }
        let width = self.topics.iter().map(|t| t.topic.len()).max().unwrap_or(0).max(28);
        for t in &self.topics {
            let range = t.seq_range.map_or("-".to_string(), |(a, b)| format!("seq {a}..={b}"));
            let conflicting = if t.duplicates > 0 {
                format!(" repeated {} (different contents {})", t.duplicates, t.conflicting)
            } else {
                String::new()
            };
            let ends = match t.missing_at_ends {
                (0, 0) => String::new(),
                (before, 0) => format!(" + {before} not recorded at the start"),
                (0, after) => format!(" + {after} not recorded at the end"),
                (before, after) => format!(" + {before} not recorded at the start and {after} at the end"),
            };
            writeln!(
                f,
                "  {:<width$} {:>7} msgs  {:<18} missing {:<5} {}{conflicting}{ends}",
                t.topic, t.count, range, t.missing, t.schema_name
            )?;
        }
        if let Some(why) = &self.incomplete {
            writeln!(f, "RUN INCOMPLETE: {why}; no metrics (they would not be this scenario's results)")?;
        } else {
            if let Some(s) = self.last_status.filter(|s| s.flags & STATUS_FLAG_OVERLOADED != 0) {
                writeln!(
                    f,
                    "WARNING: OVERLOADED (sim.overload = \"count\"): {} ticks overran their deadline, \
                     lateness max {:.1} µs, beyond the run's budget; the metrics come from a run that \
                     missed its deadlines",
                    s.overruns, s.lateness_max_us
                )?;
            }
            if self.last_status.is_some_and(|s| s.flags & STATUS_FLAG_INPUT_STARVED != 0) {
                writeln!(
                    f,
                    "WARNING: INPUT STARVED (sim.overload = \"count\"): an input was missing at more \
                     ticks than sim.max_held_fraction allows (see the input lines)"
                )?;
            }
            if self.last_status.is_some_and(|s| s.flags & STATUS_FLAG_INPUT_LOST != 0) {
                writeln!(
                    f,
                    "WARNING: an input was lost during the run (see the input lines): the metrics include \
                     ticks run on held inputs"
                )?;
            }
            if !self.changed_while_running.is_empty() {
                writeln!(
                    f,
                    "parameters changed while running (ROS 2): {}; no comparison with the \
                     configured scenario's frequency response or paper values",
                    self.changed_while_running.join(", ")
                )?;
            }
            if let Some(m) = &self.metrics {
                write!(f, "{m}")?;
            }
        }
        match &self.last_status {
            Some(s) => {
                writeln!(
                    f,
                    "sim status (last, tick {}): overruns {}, lateness p50 {:.1} µs / p99 {:.1} µs / max {:.1} µs, \
                     step cost {:.2} µs, real-time factor {:.2}, ticks with an input held {}, dropped {}, flags: {}",
                    s.seq,
                    s.overruns,
                    s.lateness_p50_us,
                    s.lateness_p99_us,
                    s.lateness_max_us,
                    s.step_cost_us,
                    s.rtf,
                    s.stale_inputs,
                    dropped_text(s),
                    flags(s.flags)
                )?;
                for topic in &self.input_topics {
                    writeln!(f, "  {}", input_line(topic, s))?;
                }
                if let Some(faults) = &self.last_faults {
                    writeln!(f, "{}", faults_line(faults))?;
                }
                Ok(())
            }
            None => writeln!(f, "sim status: none recorded"),
        }
    }
}

/// What the fault injection did, from the last `/fracsim/faults`: the non-zero counts per input.
pub fn faults_line(s: &FaultStatus) -> String {
    let part = |name: &str, counts: &[(&str, u64)]| {
        let set: Vec<String> =
            counts.iter().filter(|(_, n)| *n > 0).map(|(what, n)| format!("{what} {n}")).collect();
        (!set.is_empty()).then(|| format!("{name} {}", set.join(", ")))
    };
    // What every input can have: dropped, delayed, stuck, noisy.
    let input = |d, l, st, n| vec![("dropped", d), ("delayed", l), ("stuck", st), ("noisy", n)];
    let mut command = input(s.command_dropped, s.command_delayed, s.command_stuck, s.command_noisy);
    command.extend([("saturated", s.command_saturated), ("rate-limited", s.command_rate_limited)]);
    let inputs = [
        part("road", &input(s.road_dropped, s.road_delayed, s.road_stuck, s.road_noisy)),
        part("command", &command),
        part("measured state", &input(s.state_dropped, s.state_delayed, s.state_stuck, s.state_noisy)),
    ];
    let done: Vec<String> = inputs.into_iter().flatten().collect();
    let what = if done.is_empty() { "none fired".to_string() } else { done.join("; ") };
    format!("faults injected (ticks, to tick {}): {what}", s.seq)
}

/// One input's accounting from a status, as the summary prints it.
pub fn input_line(topic: &str, s: &SimStatus) -> String {
    let (p50, p99, max, held, late, lost, resumed) = match topic {
        t if t == RoadInput::TOPIC => (
            s.road_age_p50,
            s.road_age_p99,
            s.road_age_max,
            s.road_held,
            s.road_late,
            s.road_lost,
            s.road_resumed,
        ),
        t if t == Command::TOPIC => (
            s.command_age_p50,
            s.command_age_p99,
            s.command_age_max,
            s.command_held,
            s.command_late,
            s.command_lost,
            s.command_resumed,
        ),
        _ => (
            s.reference_age_p50,
            s.reference_age_p99,
            s.reference_age_max,
            s.reference_held,
            s.reference_late,
            s.reference_lost,
            s.reference_resumed,
        ),
    };
    format!(
        "input {topic:<20} age (ticks) p50 {p50} / p99 {p99} / max {max}, held {held} ticks, late {late}, \
         lost {lost}, resumed {resumed}"
    )
}

#[cfg(test)]
#[path = "summary_tests.rs"]
mod tests;
