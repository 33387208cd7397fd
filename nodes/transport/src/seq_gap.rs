//! Loss detection from the `seq` field every message carries.

/// Counts samples lost in transit from gaps in the tick index of the samples received.
///
/// A sample whose `seq` is `last + 1` is in order; `last + 1 + g` means `g` samples were lost.
/// A `seq` at or below the last one (a restarted publisher, or a duplicate) is not a gap: the
/// counter re-bases on it.
#[derive(Debug, Clone, Copy, Default)]
pub struct SeqGapCounter {
    last: Option<u64>,
    missed: u64,
}

impl SeqGapCounter {
    /// A counter that has seen nothing.
    pub const fn new() -> Self {
        Self { last: None, missed: 0 }
    }

    /// Notes a received `seq`.
    pub fn observe(&mut self, seq: u64) {
        if let Some(last) = self.last {
            if seq > last {
                self.missed += seq - last - 1;
            }
        }
        self.last = Some(seq);
    }

    /// Samples lost so far.
    pub fn missed(&self) -> u64 {
        self.missed
    }

    /// The last `seq` seen.
    pub fn last(&self) -> Option<u64> {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_counted_and_restarts_rebase() {
        let mut c = SeqGapCounter::new();
        for s in [0, 1, 2, 5, 6, 10] {
            c.observe(s);
        }
        // 3,4 and 7,8,9 are missing: 2 + 3.
        assert_eq!(c.missed(), 5);
        // A restart back at 0 is not a gap; continuing from it counts normally.
        c.observe(0);
        c.observe(2);
        assert_eq!(c.missed(), 6);
        assert_eq!(c.last(), Some(2));
    }
}
