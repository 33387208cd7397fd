//! The reference generator r(t) of `[controller.reference]` (seed 001, Figs. 6–10): zero, a step,
//! or a square wave. Times are compared in integer nanoseconds, so the wave switches exactly at
//! the tick whose stamp reaches the switching instant (no floating-point drift over long runs).

use fracsim_msgs::Time;
use fracsim_scenario::{ReferenceKind, ReferenceSection};

/// Nanoseconds per second, as a float for converting configured times.
const NS_PER_S: f64 = 1e9;

/// r(t) for one configured reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceGenerator {
    kind: ReferenceKind,
    amplitude: f64,
    offset: f64,
    start_ns: i128,
    period_ns: i128,
}

impl ReferenceGenerator {
    /// The generator of a (validated) `[controller.reference]` section.
    pub fn new(section: &ReferenceSection) -> Self {
        // Float-to-int `as` saturates, so huge configured times stay ordered.
        let start_ns = (section.start_s * NS_PER_S).round() as i128;
        let period_ns = ((section.period_s * NS_PER_S).round() as i128).max(1);
        Self { kind: section.kind, amplitude: section.amplitude, offset: section.offset, start_ns, period_ns }
    }

    /// r at simulation time `t_ns` (ns):
    /// - zero: 0;
    /// - step: 0 before `start_s`, `amplitude` from `start_s` on;
    /// - square: 0 before `start_s`; from it, `offset + amplitude` for the first half of every
    ///   period and `offset − amplitude` for the second half.
    pub fn at_nanos(&self, t_ns: u64) -> f64 {
        let t = i128::from(t_ns);
        match self.kind {
            ReferenceKind::Zero => 0.0,
            _ if t < self.start_ns => 0.0,
            ReferenceKind::Step => self.amplitude,
            ReferenceKind::Square => {
                let phase = (t - self.start_ns).rem_euclid(self.period_ns);
                if 2 * phase < self.period_ns {
                    self.offset + self.amplitude
                } else {
                    self.offset - self.amplitude
                }
            }
        }
    }

    /// r at the stamp `t`.
    pub fn at(&self, t: Time) -> f64 {
        self.at_nanos(t.as_nanos())
    }
}
