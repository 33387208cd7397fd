//! A set of record sequence numbers kept as runs of arithmetic progressions, so that a topic's
//! coverage (distinct ticks, range, holes on its own stride) is counted while the file streams, in
//! memory that grows with the number of runs (holes and out-of-order arrivals), not with the
//! number of messages: a per-tick topic in order is one run, a 10 Hz status one run per hole.

use std::collections::BTreeMap;

/// One run: `start`, `start + stride`, …, `count` elements (`stride` is unused when `count` is 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Run {
    stride: u32,
    count: u32,
}

impl Run {
    fn last(&self, start: u32) -> u64 {
        u64::from(start) + u64::from(self.count - 1) * u64::from(self.stride)
    }
}

/// A set of `u32` sequence numbers (see the module documentation).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SeqRuns {
    /// Runs by their first element; disjoint and ordered: a run ends before the next one starts.
    runs: BTreeMap<u32, Run>,
    distinct: u64,
}

impl SeqRuns {
    /// Adds `seq`; `false` if it was already in the set.
    pub fn insert(&mut self, seq: u32) -> bool {
        let before = self.runs.range(..=seq).next_back().map(|(s, r)| (*s, *r));
        let Some((start, run)) = before else {
            self.runs.insert(seq, Run { stride: 1, count: 1 });
            self.distinct += 1;
            return true;
        };
        let last = run.last(start);
        let offset = seq - start;
        if u64::from(seq) <= last {
            if offset.is_multiple_of(run.stride) {
                return false;
            }
            // Inside the run's range, off its lattice: split it around `seq`.
            let k = offset / run.stride;
            self.runs.insert(start, Run { stride: run.stride, count: k + 1 });
            self.runs
                .insert(start + (k + 1) * run.stride, Run { stride: run.stride, count: run.count - k - 1 });
            self.runs.insert(seq, Run { stride: 1, count: 1 });
        } else if run.count == 1 {
            self.runs.insert(start, Run { stride: offset, count: 2 });
        } else if u64::from(seq) == last + u64::from(run.stride) {
            self.runs.insert(start, Run { stride: run.stride, count: run.count + 1 });
        } else {
            self.runs.insert(seq, Run { stride: 1, count: 1 });
        }
        self.distinct += 1;
        true
    }

    /// Whether `seq` is in the set.
    pub fn contains(&self, seq: u32) -> bool {
        self.runs.range(..=seq).next_back().is_some_and(|(start, run)| {
            u64::from(seq) <= run.last(*start) && (seq - start).is_multiple_of(run.stride)
        })
    }

    /// Number of distinct sequence numbers.
    pub fn len(&self) -> u64 {
        self.distinct
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.distinct == 0
    }

    /// Smallest and largest element.
    pub fn range(&self) -> Option<(u32, u32)> {
        let (first, _) = self.runs.first_key_value()?;
        let (start, run) = self.runs.last_key_value()?;
        Some((*first, u32::try_from(run.last(*start)).unwrap_or(u32::MAX)))
    }

    /// Number of runs held (the memory used).
    pub fn runs(&self) -> usize {
        self.runs.len()
    }

    /// Sequence numbers missing inside the range on the set's own stride: the most common step
    /// between neighbours (1 for per-tick topics, the status period for the sim status; among
    /// equally common steps the smallest). A step shorter than the stride (a final status off the
    /// period) misses nothing.
    pub fn missing(&self) -> u64 {
        // Steps between neighbours, with their multiplicity.
        let mut steps = BTreeMap::<u64, u64>::new();
        let mut previous_last: Option<u64> = None;
        for (start, run) in &self.runs {
            if let Some(p) = previous_last {
                *steps.entry(u64::from(*start) - p).or_default() += 1;
            }
            if run.count > 1 {
                *steps.entry(u64::from(run.stride)).or_default() += u64::from(run.count - 1);
            }
            previous_last = Some(run.last(*start));
        }
        let common = steps.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0))).map(|(s, _)| *s);
        let Some(stride) = common else { return 0 };
        steps.iter().map(|(step, n)| n * (step / stride).saturating_sub(1)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::SeqRuns;

    /// The plain definition: sorted, deduplicated, steps between neighbours.
    fn missing_by_definition(seqs: &[u32]) -> u64 {
        let mut s = seqs.to_vec();
        s.sort_unstable();
        s.dedup();
        let steps: Vec<u32> = s.windows(2).map(|w| w[1] - w[0]).collect();
        let mut counts = std::collections::BTreeMap::<u32, usize>::new();
        for st in &steps {
            *counts.entry(*st).or_default() += 1;
        }
        let Some(stride) = counts.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0))).map(|(s, _)| *s)
        else {
            return 0;
        };
        steps.iter().map(|st| u64::from(st / stride).saturating_sub(1)).sum()
    }

    fn runs_of(seqs: &[u32]) -> SeqRuns {
        let mut r = SeqRuns::default();
        for s in seqs {
            r.insert(*s);
        }
        r
    }

    #[test]
    fn per_tick_topic_counts_each_hole() {
        // 0..=9 without 3, 4 and 7: three missing.
        assert_eq!(runs_of(&[0, 1, 2, 5, 6, 8, 9]).missing(), 3);
        assert_eq!(runs_of(&[]).missing(), 0);
        assert_eq!(runs_of(&[42]).missing(), 0);
    }

    #[test]
    fn decimated_topic_counts_on_its_stride() {
        // A 10 Hz status of a 1 kHz sim: every 100th tick, a final status at 1234; 400 is lost.
        let seqs = [0, 100, 200, 300, 500, 600, 700, 800, 900, 1000, 1100, 1200, 1234];
        assert_eq!(runs_of(&seqs).missing(), 1);
        let whole: Vec<u32> = (0..=12).map(|k| k * 100).chain([1234]).collect();
        assert_eq!(runs_of(&whole).missing(), 0);
    }

    #[test]
    fn a_stream_in_order_is_one_run_whatever_its_length() {
        let r = runs_of(&(0..1_000_000).collect::<Vec<_>>());
        assert_eq!((r.runs(), r.len(), r.range(), r.missing()), (1, 1_000_000, Some((0, 999_999)), 0));
        let status = runs_of(&(0..10_000).map(|k| k * 100).collect::<Vec<_>>());
        assert_eq!((status.runs(), status.missing()), (1, 0));
    }

    #[test]
    fn agrees_with_the_definition_on_shuffled_repeated_and_holed_streams() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for case in 0..2000 {
            let stride = [1u32, 1, 2, 3, 100][case % 5];
            let n = (next() % 300) as u32;
            let mut seqs: Vec<u32> = (0..n).map(|k| k * stride).collect();
            // Holes, repeats, late arrivals, off-stride values, extremes.
            for _ in 0..next() % 6 {
                match next() % 5 {
                    0 if !seqs.is_empty() => {
                        let i = (next() % seqs.len() as u64) as usize;
                        seqs.remove(i);
                    }
                    1 if !seqs.is_empty() => {
                        let i = (next() % seqs.len() as u64) as usize;
                        seqs.push(seqs[i]);
                    }
                    2 if seqs.len() > 1 => {
                        let (i, j) =
                            ((next() % seqs.len() as u64) as usize, (next() % seqs.len() as u64) as usize);
                        seqs.swap(i, j);
                    }
                    3 => seqs.push((next() % 40_000) as u32),
                    _ => seqs.push([0, u32::MAX, u32::MAX - 1][(next() % 3) as usize]),
                }
            }
            let r = runs_of(&seqs);
            let mut distinct = seqs.clone();
            distinct.sort_unstable();
            distinct.dedup();
            assert_eq!(r.missing(), missing_by_definition(&seqs), "case {case}: {seqs:?}");
            assert_eq!(r.len(), distinct.len() as u64, "case {case}");
            assert_eq!(
                r.range(),
                distinct.first().zip(distinct.last()).map(|(a, b)| (*a, *b)),
                "case {case}"
            );
            for probe in distinct.iter().copied().chain([1, 7, 99, 101, 39_999]) {
                assert_eq!(
                    r.contains(probe),
                    distinct.binary_search(&probe).is_ok(),
                    "case {case} probe {probe}"
                );
            }
        }
    }
}
