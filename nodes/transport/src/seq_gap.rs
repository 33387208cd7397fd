//! Loss detection from the `seq` field every message carries.

/// Counts samples lost in transit from gaps in the tick index of the samples received.
///
/// A sample whose `seq` is `last + 1` is in order; `last + 1 + g` means `g` samples were lost.
/// A `seq` at or below the last one (a restarted publisher, or a duplicate) is not a gap: the
/// counter re-bases on it. Topics sent every `stride` ticks (the sim status) count on their
/// stride: `last + stride·(g + 1)` means `g` lost, and a step shorter than the stride (the final
/// status, off the period) loses nothing.
#[derive(Debug, Clone, Copy)]
pub struct SeqGapCounter {
    last: Option<u64>,
    missed: u64,
    stride: u64,
}

impl Default for SeqGapCounter {
    fn default() -> Self {
        Self::new()
    }
}

impl SeqGapCounter {
    /// A counter that has seen nothing, for a topic sent every tick.
    pub const fn new() -> Self {
        Self::with_stride(1)
    }

    /// A counter for a topic sent every `stride_ticks` ticks (0 is taken as 1).
    pub const fn with_stride(stride_ticks: u64) -> Self {
        let stride = if stride_ticks == 0 { 1 } else { stride_ticks };
        Self { last: None, missed: 0, stride }
    }

    /// Counts on a stride of `stride_ticks` from now on (0 is taken as 1), keeping what was seen.
    pub fn set_stride(&mut self, stride_ticks: u64) {
        self.stride = stride_ticks.max(1);
    }

    /// Notes a received `seq`.
    pub fn observe(&mut self, seq: u64) {
        if let Some(last) = self.last {
            if seq > last {
                self.missed += ((seq - last) / self.stride).saturating_sub(1);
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

    #[test]
    fn a_stride_set_later_applies_from_then_on() {
        // A subscriber told after opening that its topic (the status) comes every 100 ticks.
        let mut c = SeqGapCounter::new();
        c.set_stride(100);
        for s in [100, 200, 300, 500] {
            c.observe(s);
        }
        assert_eq!((c.missed(), c.last()), (1, Some(500)), "only 400 is missing");
        c.set_stride(0);
        c.observe(502);
        assert_eq!(c.missed(), 2, "stride 0 is taken as 1: 501 missing");
    }

    #[test]
    fn strided_topics_count_on_their_stride() {
        // A 10 Hz status of a 1 kHz sim, 300 lost, then the final status off the period at 512.
        let mut c = SeqGapCounter::with_stride(100);
        for s in [0, 100, 200, 400, 500, 512] {
            c.observe(s);
        }
        assert_eq!(c.missed(), 1);
        // Two periods lost at once.
        c.observe(812);
        assert_eq!(c.missed(), 3);
    }
}
