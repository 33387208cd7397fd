//! Before a node's first sample: wait until the subscribers its graph expects on each ROS 2
//! topic have matched. DDS topics are volatile, so a sample written before a subscription
//! matched never reaches it — in lockstep, state 0 sent into the void stalls the graph at
//! tick 0. iceoryx2 and crossbeam ports need no wait (the launcher starts subscribers first and
//! they attach without discovery) and report no count.
//!
//! A writer-side match is what counts: from then on a reliable writer owes the subscription
//! every sample, retransmitting what the reader missed while it was still discovering the
//! writer. Best-effort samples in that window may still be lost (real time counts them).

use std::time::{Duration, Instant};

use fracsim_msgs::Message;

use crate::ports::FanoutPublisher;
use crate::ros2::{ClockPublisher, Ros2Publisher};
use crate::TransportError;

/// How often [`wait_for_subscribers`] looks at the counts (ms).
pub const MATCH_POLL_MS: u64 = 5;

/// A publisher that can tell how many subscriptions have matched it.
pub trait MatchCount {
    /// Subscriptions matched over ROS 2, or `None` when the publisher has no ROS 2 port.
    fn matched_subscribers(&self) -> Option<usize>;
}

impl<M> MatchCount for Ros2Publisher<M> {
    fn matched_subscribers(&self) -> Option<usize> {
        Some(self.matched_subscriptions())
    }
}

impl MatchCount for ClockPublisher {
    fn matched_subscribers(&self) -> Option<usize> {
        Some(self.port().matched_subscriptions())
    }
}

impl<M: Message> MatchCount for FanoutPublisher<M> {
    /// The count of its ROS 2 port, if it has one.
    fn matched_subscribers(&self) -> Option<usize> {
        crate::Publisher::matched_subscribers(self)
    }
}

/// One publisher to wait for, with the graph's nodes expected to subscribe to it over ROS 2.
pub struct Awaited<'a> {
    /// The topic as the ROS 2 graph shows it (namespace included).
    pub topic: String,
    /// The nodes expected to read it (`"sim"`, `"recorder"`, ...): the count to reach.
    pub subscribers: Vec<&'static str>,
    /// The publisher.
    pub port: &'a dyn MatchCount,
}

/// [`wait_for_subscribers`] for a node's `publishers`, given as (topic, port): `readers_of(topic)`
/// names the topic as the ROS 2 graph shows it and the nodes expected to read it over ROS 2
/// (the scenario's graph, `fracsim_scenario::graph::ros2_readers`); topics nobody reads over
/// ROS 2 are not waited for.
pub fn wait_for_readers(
    publishers: &[(&str, &dyn MatchCount)],
    readers_of: impl Fn(&str) -> (String, Vec<&'static str>),
    timeout: Duration,
    stop: &dyn Fn() -> bool,
) -> Result<Duration, TransportError> {
    let awaited: Vec<Awaited<'_>> = publishers
        .iter()
        .map(|&(topic, port)| {
            let (topic, subscribers) = readers_of(topic);
            Awaited { topic, subscribers, port }
        })
        .filter(|a| !a.subscribers.is_empty())
        .collect();
    wait_for_subscribers(&awaited, timeout, stop)
}

/// Waits until every publisher of `awaited` has at least as many matched subscriptions as it
/// expects subscribers (publishers without a ROS 2 port are skipped), or `stop()` holds (then
/// `Ok`: the caller sees its own stop request). After `timeout`, fails with
/// [`TransportError::Unmatched`] naming the first topic still short. Returns the time waited
/// (zero for nothing to wait for).
pub fn wait_for_subscribers(
    awaited: &[Awaited<'_>],
    timeout: Duration,
    stop: &dyn Fn() -> bool,
) -> Result<Duration, TransportError> {
    if awaited.is_empty() {
        return Ok(Duration::ZERO);
    }
    let start = Instant::now();
    loop {
        let short = awaited.iter().find_map(|a| {
            let matched = a.port.matched_subscribers()?;
            (matched < a.subscribers.len()).then_some((a, matched))
        });
        let Some((a, matched)) = short else { return Ok(start.elapsed()) };
        if stop() {
            return Ok(start.elapsed());
        }
        if start.elapsed() >= timeout {
            return Err(TransportError::Unmatched {
                topic: a.topic.clone(),
                matched,
                expected: a.subscribers.join(", "),
                expected_count: a.subscribers.len(),
                timeout_ms: u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX),
            });
        }
        std::thread::sleep(Duration::from_millis(MATCH_POLL_MS));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    struct Fake(Cell<usize>, Option<usize>);
    impl MatchCount for Fake {
        fn matched_subscribers(&self) -> Option<usize> {
            // Each look, one more subscription matches, up to the limit (None: no ROS 2 port).
            let n = self.0.get();
            self.0.set(n + 1);
            self.1.map(|limit| n.min(limit))
        }
    }

    fn awaited<'a>(port: &'a Fake, subscribers: &[&'static str]) -> Awaited<'a> {
        Awaited { topic: "/ns/fracsim/road".into(), subscribers: subscribers.to_vec(), port }
    }

    #[test]
    fn returns_once_every_expected_subscriber_matched() {
        let (road, none) = (Fake(Cell::new(0), Some(2)), Fake(Cell::new(0), None));
        let ports = [awaited(&road, &["sim", "recorder"]), awaited(&none, &["recorder"])];
        wait_for_subscribers(&ports, Duration::from_secs(5), &|| false).unwrap();
        assert!(road.0.get() >= 3, "looked until 2 matched");
    }

    #[test]
    fn times_out_naming_topic_count_and_nodes() {
        let road = Fake(Cell::new(0), Some(1));
        let e =
            wait_for_subscribers(&[awaited(&road, &["sim", "recorder"])], Duration::from_millis(30), &|| {
                false
            })
            .unwrap_err()
            .to_string();
        assert!(e.contains("/ns/fracsim/road") && e.contains("1 of 2") && e.contains("sim, recorder"), "{e}");
        assert!(e.contains("30 ms") && e.contains("match_timeout_ms"), "{e}");
    }

    #[test]
    fn readers_are_asked_per_topic_and_unread_topics_are_not_waited_for() {
        let (road, status) = (Fake(Cell::new(0), Some(0)), Fake(Cell::new(0), Some(0)));
        let readers = |t: &str| {
            let nodes = if t == "/fracsim/road" { vec!["sim"] } else { Vec::new() };
            (format!("/ns{t}"), nodes)
        };
        let ports: [(&str, &dyn MatchCount); 2] =
            [("/fracsim/road", &road), ("/fracsim/sim/status", &status)];
        let e =
            wait_for_readers(&ports, readers, Duration::from_millis(20), &|| false).unwrap_err().to_string();
        assert!(e.contains("/ns/fracsim/road") && e.contains("0 of 1") && e.contains("sim"), "{e}");
        assert_eq!(status.0.get(), 0, "nobody reads the status over ROS 2: never looked at");
    }

    #[test]
    fn a_stop_request_ends_the_wait() {
        let road = Fake(Cell::new(0), Some(0));
        let waited =
            wait_for_subscribers(&[awaited(&road, &["sim"])], Duration::from_secs(60), &|| true).unwrap();
        assert!(waited < Duration::from_secs(1));
    }
}
