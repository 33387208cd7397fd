//! The conformance suite over in-process crossbeam channels.

use crate::conformance::{Harness, Overflow};
use fracsim_transport::local::LocalBus;

/// Channel capacity used here (small, so the burst test overflows it).
const CAPACITY: usize = 256;

struct Crossbeam;

impl Harness for Crossbeam {
    type Opener = LocalBus;
    fn opener(&self, _test: &str) -> LocalBus {
        LocalBus::new(CAPACITY)
    }
    fn capacity(&self) -> usize {
        CAPACITY
    }
    fn overflow(&self) -> Overflow {
        Overflow::RefuseNewest
    }
}

#[test]
fn ordering() {
    crate::conformance::ordering(&Crossbeam);
}

#[test]
fn no_loss_at_1khz() {
    crate::conformance::no_loss_at_1khz(&Crossbeam);
}

#[test]
fn late_joiner() {
    crate::conformance::late_joiner(&Crossbeam);
}

#[test]
fn large_bursts() {
    crate::conformance::large_bursts(&Crossbeam);
}

#[test]
fn type_mismatch() {
    crate::conformance::type_mismatch(&Crossbeam);
}

#[test]
fn send_times() {
    crate::conformance::send_times(&Crossbeam);
}
