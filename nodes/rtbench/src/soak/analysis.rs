//! What a soak's recording shows: for each restart, the gap in the restarted node's stream and
//! how fast the new process was picked up; tick for tick, which input the sim applied at every
//! state (its own sample, or an earlier one held) against the holds its status counted; and
//! whether anything is missing outside the counted gaps.

use std::collections::BTreeMap;

use anyhow::{Context, Result};
use fracsim_msgs::{Command, Message, QuarterCarState, RoadInput, SimStatus};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use serde::Serialize;

/// One restart of the soak, as the driver made it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Restart {
    /// `road` or `controller`.
    pub node: &'static str,
    /// When it was killed (ns since the UNIX epoch).
    pub killed_ns: u64,
    /// When the new process was started (ns since the UNIX epoch).
    pub started_ns: u64,
}

/// One restart, as the recording shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pickup {
    /// The restarted node.
    pub node: &'static str,
    /// The last tick the old process sent and the first the new one did.
    pub gap: (u64, u64),
    /// From the new process's start to its first recorded sample's publish time (ms).
    pub pickup_ms: f64,
}

/// The whole recording's streams of the quarter-car closed loop, across rotated files.
pub struct Streams {
    states: BTreeMap<u64, QuarterCarState>,
    road: BTreeMap<u64, (RoadInput, u64)>,
    commands: BTreeMap<u64, (Command, u64)>,
    last: SimStatus,
}

/// Reads every file (in order) of a rotated recording.
pub fn streams(files: &[std::path::PathBuf]) -> Result<Streams> {
    let (mut states, mut road, mut commands) = (BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    let mut last = None;
    for f in files {
        let rec = Recording::open(f).with_context(|| format!("reading {}", f.display()))?;
        states.extend(by_tick::<QuarterCarState>(&rec)?.into_iter().map(|s| (s.seq, s)));
        let sent = |topic: &str| -> BTreeMap<u32, u64> {
            rec.topics.get(topic).map_or_else(BTreeMap::new, |t| {
                t.messages.iter().map(|m| (m.sequence, m.publish_time_ns)).collect()
            })
        };
        let (road_sent, command_sent) = (sent(RoadInput::TOPIC), sent(Command::TOPIC));
        for r in by_tick::<RoadInput>(&rec)? {
            let at = u32::try_from(r.seq).ok().and_then(|s| road_sent.get(&s)).copied().unwrap_or(0);
            road.entry(r.seq).or_insert((r, at));
        }
        for c in by_tick::<Command>(&rec)? {
            let at = u32::try_from(c.seq).ok().and_then(|s| command_sent.get(&s)).copied().unwrap_or(0);
            commands.entry(c.seq).or_insert((c, at));
        }
        if let Some(s) = by_tick::<SimStatus>(&rec)?.last() {
            last = Some(*s);
        }
    }
    Ok(Streams { states, road, commands, last: last.context("no sim status recorded")? })
}

/// How many runs of missing states [`Accounting::missing_state_runs`] lists.
pub const MISSING_RUNS_SHOWN: usize = 50;

/// The runs of consecutive ticks in `0..=last` not in `present`, as (first, last), the first
/// `most` of them.
fn missing_runs<V>(present: &BTreeMap<u64, V>, last: u64, most: usize) -> Vec<(u64, u64)> {
    let mut runs: Vec<(u64, u64)> = Vec::new();
    for k in (0..=last).filter(|k| !present.contains_key(k)) {
        let len = runs.len();
        match runs.last_mut() {
            Some(run) if run.1 + 1 == k => run.1 = k,
            _ if len == most => break,
            _ => runs.push((k, k)),
        }
    }
    runs
}

/// What the recording says of the whole run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Accounting {
    /// The last tick.
    pub ticks: u64,
    /// States recorded (of ticks + 1).
    pub states: u64,
    /// The runs of ticks whose state is missing, as (first, last) — the first
    /// [`MISSING_RUNS_SHOWN`] of them: where in the run (at a rotation? a restart?) they fell.
    pub missing_state_runs: Vec<(u64, u64)>,
    /// Ticks whose state applied an earlier road sample than its own (from the recording).
    pub road_held_recorded: u64,
    /// The same, as the sim's status counted it.
    pub road_held_counted: u64,
    /// Ticks whose state applied an earlier command than its own (from the recording).
    pub command_held_recorded: u64,
    /// The same, as the sim's status counted it.
    pub command_held_counted: u64,
    /// Road and command ticks missing from the recording outside every restart's gap.
    pub missing_outside_gaps: u64,
    /// The sim status's lost / resumed events (road + command).
    pub lost: u64,
    /// Resumed events.
    pub resumed: u64,
}

impl Streams {
    /// Each restart's gap and pick-up: the new process's first sample after `r.started_ns`.
    pub fn pickups(&self, restarts: &[Restart]) -> Vec<Pickup> {
        restarts
            .iter()
            .filter_map(|r| {
                let sent: Vec<(u64, u64)> = match r.node {
                    "road" => self.road.iter().map(|(k, (_, at))| (*k, *at)).collect(),
                    _ => self.commands.iter().map(|(k, (_, at))| (*k, *at)).collect(),
                };
                let before = sent.iter().filter(|(_, at)| *at < r.killed_ns).map(|(k, _)| *k).max()?;
                let (first, at) =
                    sent.iter().filter(|(_, at)| *at >= r.started_ns).min_by_key(|(_, at)| *at)?;
                Some(Pickup {
                    node: r.node,
                    gap: (before, *first),
                    pickup_ms: at.saturating_sub(r.started_ns) as f64 * 1e-6,
                })
            })
            .collect()
    }

    /// The tick-for-tick accounting; `gaps` are the restarts' (their ticks may be missing).
    pub fn accounting(&self, gaps: &[Pickup]) -> Accounting {
        let (mut road_held, mut command_held) = (0, 0);
        for (&k, s) in self.states.range(1..) {
            // State k applied road k (the end of step k − 1) and the command of tick k − 1.
            if self.road.get(&k).is_none_or(|(r, _)| r.u1 != s.u) {
                road_held += 1;
            }
            if self.commands.get(&(k - 1)).is_none_or(|(c, _)| c.u1 != s.f) {
                command_held += 1;
            }
        }
        let in_gap = |node: &str, k: u64| gaps.iter().any(|g| g.node == node && k > g.gap.0 && k < g.gap.1);
        let n = self.last.seq;
        let missing_road = (0..=n).filter(|k| !self.road.contains_key(k) && !in_gap("road", *k)).count();
        let missing_commands =
            (0..=n).filter(|k| !self.commands.contains_key(k) && !in_gap("controller", *k)).count();
        let s = &self.last;
        Accounting {
            ticks: n,
            states: self.states.len() as u64,
            missing_state_runs: missing_runs(&self.states, n, MISSING_RUNS_SHOWN),
            road_held_recorded: road_held,
            road_held_counted: s.road_held,
            command_held_recorded: command_held,
            command_held_counted: s.command_held,
            missing_outside_gaps: (missing_road + missing_commands) as u64,
            lost: s.road_lost + s.command_lost,
            resumed: s.road_resumed + s.command_resumed,
        }
    }
}

impl Accounting {
    /// Whether the recording and the status agree and nothing went missing uncounted: every
    /// state recorded, each held tick counted, nothing missing outside the restarts' gaps.
    pub fn holds(&self) -> bool {
        self.states == self.ticks + 1
            && self.road_held_recorded == self.road_held_counted
            && self.command_held_recorded == self.command_held_counted
            && self.missing_outside_gaps == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_runs_are_the_consecutive_absent_ticks() {
        let present: BTreeMap<u64, ()> = [0, 1, 4, 5, 7, 10].into_iter().map(|k| (k, ())).collect();
        assert_eq!(missing_runs(&present, 12, 10), vec![(2, 3), (6, 6), (8, 9), (11, 12)]);
        assert_eq!(missing_runs(&present, 12, 2), vec![(2, 3), (6, 6)]);
        assert_eq!(missing_runs(&present, 10, 10), vec![(2, 3), (6, 6), (8, 9)]);
    }
}
