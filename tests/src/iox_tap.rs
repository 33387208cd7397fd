//! An independent listener on a graph run's iceoryx2 topics: what the nodes published, as a
//! second subscriber beside the recorder received it, to compare recordings against.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use fracsim_msgs::{HalfCarState, MsdState, QuarterCarState};
use fracsim_transport::config::{Iceoryx2Config, IoxDelivery};
use fracsim_transport::iox::IoxNode;
use fracsim_transport::ports::PortMessage;
use fracsim_transport::Subscriber;
use serde_json::Value;

use crate::graph::GraphRun;

/// Every message received per topic, in arrival order, as JSON of our structs.
pub type Received = BTreeMap<String, Vec<Value>>;

type Poll = Box<dyn FnMut() -> Result<Option<Value>> + Send>;

fn poll_of<M: PortMessage>(node: &IoxNode) -> Result<(String, Poll)> {
    poll_on::<M>(node, M::TOPIC)
}

/// A poll of `topic`, which carries `M`.
fn poll_on<M: PortMessage>(node: &IoxNode, topic: &str) -> Result<(String, Poll)> {
    let mut sub = M::iox_subscriber(node, topic)?;
    let poll: Poll = Box::new(move || match sub.try_recv()? {
        Some(m) => Ok(Some(serde_json::to_value(m)?)),
        None => Ok(None),
    });
    Ok((topic.to_string(), poll))
}

/// A poll of the measured-state topic of `M` (`[faults.state]`).
fn poll_measured<M: PortMessage>(node: &IoxNode) -> Result<(String, Poll)> {
    let topic = fracsim_msgs::measured_topic_of(M::TOPIC)
        .ok_or_else(|| anyhow!("{}: no measured state", M::TOPIC))?;
    poll_on::<M>(node, topic)
}

fn open_all(node: &IoxNode) -> Result<Vec<(String, Poll)>> {
    macro_rules! polls_of {
        ($($t:ty),*) => {
            vec![$(poll_of::<$t>(node)?),*]
        };
    }
    let mut polls = fracsim_msgs::for_each_message_type!(polls_of);
    polls.extend([
        poll_measured::<HalfCarState>(node)?,
        poll_measured::<QuarterCarState>(node)?,
        poll_measured::<MsdState>(node)?,
    ]);
    Ok(polls)
}

/// A thread subscribed to every fracsim topic of one [`GraphRun`] (its namespace and iceoryx2
/// file prefix), started before the graph.
pub struct IoxTap {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<Result<Received>>,
}

impl IoxTap {
    /// Subscribes (creating the services, for back-pressure like a lockstep graph would) and
    /// starts receiving; returns once every subscriber is open.
    pub fn start(run: &GraphRun) -> Result<Self> {
        let settings = Iceoryx2Config {
            file_prefix: Some(format!("{}_", run.id)),
            delivery: Some(IoxDelivery::Backpressure),
            ..Iceoryx2Config::default()
        };
        let namespace = run.id.clone();
        let stop = Arc::new(AtomicBool::new(false));
        let stop_thread = Arc::clone(&stop);
        let (ready_tx, ready_rx) = mpsc::channel::<Result<()>>();
        let handle = std::thread::spawn(move || -> Result<Received> {
            let opened = IoxNode::new("fracsim_test_tap", &namespace, &settings)
                .map_err(anyhow::Error::from)
                .and_then(|node| Ok((open_all(&node)?, node)));
            let (mut polls, _node) = match opened {
                Ok(v) => {
                    let _ = ready_tx.send(Ok(()));
                    v
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(anyhow!("{e:#}")));
                    return Err(e);
                }
            };
            let mut received = Received::new();
            let mut idle_since: Option<Instant> = None;
            loop {
                let mut got = 0;
                for (topic, poll) in &mut polls {
                    while let Some(v) = poll()? {
                        received.entry(topic.clone()).or_default().push(v);
                        got += 1;
                    }
                }
                if got > 0 {
                    idle_since = None;
                } else if stop_thread.load(Ordering::Acquire) {
                    // Asked to stop: finish once nothing came for a while.
                    let since = *idle_since.get_or_insert_with(Instant::now);
                    if since.elapsed() > Duration::from_millis(100) {
                        return Ok(received);
                    }
                } else {
                    std::thread::yield_now();
                }
            }
        });
        ready_rx.recv().context("tap thread ended before opening")??;
        Ok(Self { stop, handle })
    }

    /// Stops receiving and returns what arrived.
    pub fn finish(self) -> Result<Received> {
        self.stop.store(true, Ordering::Release);
        self.handle.join().map_err(|_| anyhow!("tap thread panicked"))?
    }
}
