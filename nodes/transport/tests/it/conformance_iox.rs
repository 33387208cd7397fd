//! The conformance suite over iceoryx2.

use crate::conformance::{Harness, Overflow};
use fracsim_transport::config::Iceoryx2Config;
use fracsim_transport::iox::IoxNode;

struct Iox {
    settings: Iceoryx2Config,
}

impl Iox {
    fn new() -> Self {
        Self { settings: Iceoryx2Config::default() }
    }
}

impl Harness for Iox {
    type Opener = IoxNode;
    fn opener(&self, test: &str) -> IoxNode {
        let ns = format!("conf-{}-{test}", std::process::id());
        IoxNode::new(&format!("fracsim_conf_{test}"), &ns, &self.settings).unwrap()
    }
    fn capacity(&self) -> usize {
        self.settings.subscriber_buffer
    }
    fn overflow(&self) -> Overflow {
        Overflow::OverwriteOldest
    }
}

#[test]
fn ordering() {
    crate::conformance::ordering(&Iox::new());
}

#[test]
fn no_loss_at_1khz() {
    crate::conformance::no_loss_at_1khz(&Iox::new());
}

#[test]
fn late_joiner() {
    crate::conformance::late_joiner(&Iox::new());
}

#[test]
fn large_bursts() {
    crate::conformance::large_bursts(&Iox::new());
}

#[test]
fn type_mismatch() {
    crate::conformance::type_mismatch(&Iox::new());
}

#[test]
fn send_times() {
    crate::conformance::send_times(&Iox::new());
}
