//! Per-input accounting of the tick loop: the age of the sample applied at each tick (a
//! histogram in whole ticks, so percentiles are exact and recording never allocates), ticks
//! held, ticks whose own sample was missing, samples late, and lost / resumed events.

/// Ages of 0..AGE_BINS−1 ticks get a bin each; older ones share the last bin (their exact
/// maximum is kept apart).
pub const AGE_BINS: usize = 1024;

/// One input's counters over the run so far.
#[derive(Debug, Clone)]
pub struct InputAccount {
    ages: Box<[u64; AGE_BINS]>,
    ticks: u64,
    age_max: i64,
    held: u64,
    missing: u64,
    late: u64,
    lost: u64,
    resumed: u64,
}

/// What [`InputAccount::summary`] reports (the `SimStatus.<input>_*` fields).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct InputSummary {
    /// Median age of the sample applied (ticks).
    pub age_p50: i64,
    /// 99th percentile age (ticks).
    pub age_p99: i64,
    /// Largest age (ticks).
    pub age_max: i64,
    /// Ticks at which the plant got an earlier sample than the tick's own (held): its own had
    /// not arrived, or a fault (delay, dropout, stuck-at) held it.
    pub held: u64,
    /// Ticks at which the input's own sample had not arrived when the tick needed it (real
    /// time; always 0 in lockstep, which waits): what `sim.max_held_fraction` bounds.
    pub missing: u64,
    /// Samples that arrived after their tick.
    pub late: u64,
    /// Times the input went silent.
    pub lost: u64,
    /// Times it came back.
    pub resumed: u64,
}

impl Default for InputAccount {
    fn default() -> Self {
        Self::new()
    }
}

impl InputAccount {
    /// An empty account (allocates its histogram once, here).
    pub fn new() -> Self {
        Self {
            ages: Box::new([0; AGE_BINS]),
            ticks: 0,
            age_max: 0,
            held: 0,
            missing: 0,
            late: 0,
            lost: 0,
            resumed: 0,
        }
    }

    /// Records the age (ticks) of the sample applied at one tick; `held` when it was not the
    /// tick's own sample.
    pub fn record(&mut self, age: i64, held: bool) {
        let bin = usize::try_from(age.max(0)).unwrap_or(usize::MAX).min(AGE_BINS - 1);
        self.ages[bin] += 1;
        self.age_max = if self.ticks == 0 { age } else { self.age_max.max(age) };
        self.ticks += 1;
        self.held += u64::from(held);
    }

    /// Counts a tick whose own sample had not arrived when the tick needed it.
    pub fn record_missing(&mut self) {
        self.missing += 1;
    }

    /// Counts a sample that arrived after its tick.
    pub fn record_late(&mut self) {
        self.late += 1;
    }

    /// Counts the input going silent.
    pub fn record_lost(&mut self) {
        self.lost += 1;
    }

    /// Counts a lost input coming back.
    pub fn record_resumed(&mut self) {
        self.resumed += 1;
    }

    /// Ticks whose own sample was missing so far.
    pub fn missing(&self) -> u64 {
        self.missing
    }

    /// Ticks recorded.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The smallest age a fraction `q` of the recorded ticks do not exceed (0 before any).
    pub fn age_quantile(&self, q: f64) -> i64 {
        if self.ticks == 0 {
            return 0;
        }
        let rank = ((q * self.ticks as f64).ceil() as u64).clamp(1, self.ticks);
        let mut seen = 0;
        for (age, &n) in self.ages.iter().enumerate() {
            seen += n;
            if seen >= rank {
                // The last bin holds every older age: report the true maximum there.
                return if age == AGE_BINS - 1 { self.age_max } else { age as i64 };
            }
        }
        self.age_max
    }

    /// The counters as the status reports them.
    pub fn summary(&self) -> InputSummary {
        InputSummary {
            age_p50: self.age_quantile(0.50),
            age_p99: self.age_quantile(0.99),
            age_max: self.age_max,
            held: self.held,
            missing: self.missing,
            late: self.late,
            lost: self.lost,
            resumed: self.resumed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_exact_in_whole_ticks() {
        let mut a = InputAccount::new();
        // 990 ticks on time, 9 one tick old, 1 held for 40 ticks' worth.
        for _ in 0..990 {
            a.record(0, false);
        }
        for _ in 0..9 {
            a.record(1, true);
        }
        a.record(40, true);
        let s = a.summary();
        assert_eq!((s.age_p50, s.age_p99, s.age_max, s.held), (0, 0, 40, 10));
        // One more old tick pushes the 99th percentile to 1.
        for _ in 0..11 {
            a.record(1, true);
        }
        assert_eq!(a.age_quantile(0.99), 1);
        assert_eq!(a.age_quantile(1.0), 40);
    }

    #[test]
    fn ages_beyond_the_histogram_keep_their_maximum() {
        let mut a = InputAccount::new();
        a.record(5000, true);
        assert_eq!(a.summary().age_p50, 5000);
        assert_eq!(InputAccount::new().summary(), InputSummary::default());
    }
}
