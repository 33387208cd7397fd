//! Test helper: publishes every fracsim message type and `/clock` over ROS 2 (ros2-client) with
//! the known values of `fracsim_tests::ros2_pattern`, at a fixed rate on absolute deadlines.
//!
//! `ros2_interop_pub [--domain D] [--count N] [--rate-hz R] [--match-timeout-s S]`
//! (without `--domain`, the domain is `ROS_DOMAIN_ID`, as for every fracsim node; `--help`
//! lists the options; bad arguments: a message and exit code 2).
//!
//! Waits until every topic has a matched subscription (samples sent before are lost: volatile
//! QoS), publishes seq = 1..=N on every topic each tick, flushes, and prints one line per topic:
//! `STAT topic=... queued=N dropped_full=N written=N write_failures=N`.
#![forbid(unsafe_code)]

use std::{
    process::ExitCode,
    thread,
    time::{Duration, Instant},
};

use anyhow::{bail, Result};
use clap::Parser;
use fracsim_msgs::{
    BagleyTorvikState, Command, DacOutput, FaultStatus, HalfCarState, MsdState, QuarterCarState, Reference,
    RoadInput, SimStatus, ThirdOrderState, VdpState,
};
use fracsim_tests::ros2_pattern::{clock, Pattern};
use fracsim_transport::cli::positive_finite;
use fracsim_transport::{
    ros2::{ClockPublisher, PublisherCounts, Ros2Node, Ros2Publisher},
    Publisher,
};

/// Queue between the publishing loop and each DDS thread: 1 s at 1 kHz, so a VM stall of the DDS
/// thread does not drop anything on our side.
const QUEUE_CAPACITY: usize = 1000;
/// How long the queued samples may take to reach DDS at the end (s).
const FLUSH_TIMEOUT_S: u64 = 5;
/// After flushing: time for the last datagrams (and reliable repairs) to be delivered (ms).
const LINGER_MS: u64 = 500;

/// One topic of the run, whatever its type.
trait Stream {
    fn topic(&self) -> &str;
    fn send(&mut self, seq: u64) -> Result<()>;
    fn matched(&self, timeout: Duration) -> bool;
    fn flush(&self, timeout: Duration) -> bool;
    fn counts(&self) -> PublisherCounts;
}

impl<M: Pattern> Stream for Ros2Publisher<M> {
    fn topic(&self) -> &str {
        Ros2Publisher::topic(self)
    }
    fn send(&mut self, seq: u64) -> Result<()> {
        Ok(self.publish(&M::pattern(seq))?)
    }
    fn matched(&self, timeout: Duration) -> bool {
        self.wait_for_subscriptions(1, timeout)
    }
    fn flush(&self, timeout: Duration) -> bool {
        Ros2Publisher::flush(self, timeout)
    }
    fn counts(&self) -> PublisherCounts {
        Ros2Publisher::counts(self)
    }
}

impl Stream for ClockPublisher {
    fn topic(&self) -> &str {
        self.port().topic()
    }
    fn send(&mut self, seq: u64) -> Result<()> {
        Ok(self.publish_time(clock(seq).clock)?)
    }
    fn matched(&self, timeout: Duration) -> bool {
        self.port().wait_for_subscriptions(1, timeout)
    }
    fn flush(&self, timeout: Duration) -> bool {
        self.port().flush(timeout)
    }
    fn counts(&self) -> PublisherCounts {
        self.port().counts()
    }
}

/// Test helper: publishes every fracsim message type and `/clock` over ROS 2 with known values,
/// seq = 1..=COUNT at a fixed rate, once every topic has a matched subscription.
#[derive(Debug, Parser)]
#[command(name = "ros2_interop_pub")]
struct Args {
    /// DDS domain ID (0..=232; default: ROS_DOMAIN_ID, as for every fracsim node).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    domain: Option<u16>,
    /// Samples per topic.
    #[arg(long, default_value_t = 2000)]
    count: u64,
    /// Publish rate (Hz, > 0).
    #[arg(long, default_value_t = 1000.0, value_parser = positive_finite, allow_negative_numbers = true)]
    rate_hz: f64,
    /// How long to wait for every topic's subscription to match (s, > 0).
    #[arg(long = "match-timeout-s", value_name = "SECONDS", default_value = "10")]
    #[arg(value_parser = seconds, allow_negative_numbers = true)]
    match_timeout: Duration,
}

/// Parses a duration in seconds, finite and > 0.
fn seconds(text: &str) -> Result<Duration, String> {
    positive_finite(text).and_then(|s| Duration::try_from_secs_f64(s).map_err(|e| e.to_string()))
}

fn streams(node: &mut Ros2Node) -> Result<Vec<Box<dyn Stream>>> {
    Ok(vec![
        Box::new(port::<RoadInput>(node)?),
        Box::new(port::<HalfCarState>(node)?),
        Box::new(port::<QuarterCarState>(node)?),
        Box::new(port::<MsdState>(node)?),
        Box::new(port::<VdpState>(node)?),
        Box::new(port::<DacOutput>(node)?),
        Box::new(port::<ThirdOrderState>(node)?),
        Box::new(port::<BagleyTorvikState>(node)?),
        Box::new(port::<Command>(node)?),
        Box::new(port::<Reference>(node)?),
        Box::new(port::<SimStatus>(node)?),
        Box::new(port::<FaultStatus>(node)?),
        Box::new(node.clock_publisher(QUEUE_CAPACITY)?),
    ])
}

fn port<M: Pattern>(node: &mut Ros2Node) -> Result<Ros2Publisher<M>> {
    let qos = fracsim_transport::ros2::TopicQos::for_type::<M>();
    Ok(node.create_publisher::<M>(M::TOPIC, qos, QUEUE_CAPACITY)?)
}

fn run() -> Result<()> {
    let args = Args::parse();
    let mut node = match args.domain {
        Some(d) => Ros2Node::with_domain("interop_pub", d)?,
        None => Ros2Node::new("interop_pub")?,
    };
    let mut streams = streams(&mut node)?;
    for s in &streams {
        if !s.matched(args.match_timeout) {
            bail!("no subscription matched {} within {:?}", s.topic(), args.match_timeout);
        }
    }
    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    let start = Instant::now();
    for seq in 1..=args.count {
        let due = start + period.mul_f64((seq - 1) as f64);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            thread::sleep(wait);
        }
        for s in &mut streams {
            s.send(seq)?;
        }
    }
    for s in &streams {
        if !s.flush(Duration::from_secs(FLUSH_TIMEOUT_S)) {
            bail!("{}: queue not drained within {FLUSH_TIMEOUT_S} s", s.topic());
        }
    }
    thread::sleep(Duration::from_millis(LINGER_MS));
    for s in &streams {
        let c = s.counts();
        println!(
            "STAT topic={} queued={} dropped_full={} written={} write_failures={}",
            s.topic(),
            c.queued,
            c.dropped_full,
            c.written,
            c.write_failures
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ros2_interop_pub: {e:#}");
            ExitCode::FAILURE
        }
    }
}
