//! Test helper: publishes every fracsim message type and `/clock` over ROS 2 (ros2-client) with
//! the known values of `fracsim_tests::ros2_pattern`, at a fixed rate on absolute deadlines.
//!
//! `ros2_interop_pub [--domain D] [--count N] [--rate-hz R] [--match-timeout-s S]`
//! (without `--domain`, the domain is `ROS_DOMAIN_ID`, as for every fracsim node).
//!
//! Waits until every topic has a matched subscription (samples sent before are lost: volatile
//! QoS), publishes seq = 1..=N on every topic each tick, flushes, and prints one line per topic:
//! `STAT topic=... queued=N dropped_full=N written=N write_failures=N`.

use std::{
    process::ExitCode,
    thread,
    time::{Duration, Instant},
};

use anyhow::{bail, Context, Result};
use fracsim_msgs::{
    Command, DacOutput, HalfCarState, MsdState, QuarterCarState, Reference, RoadInput, SimStatus,
    ThirdOrderState, VdpState,
};
use fracsim_tests::ros2_pattern::{clock, Pattern};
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

struct Args {
    domain: Option<u16>,
    count: u64,
    rate_hz: f64,
    match_timeout: Duration,
}

fn parse_args() -> Result<Args> {
    let mut args =
        Args { domain: None, count: 2000, rate_hz: 1000.0, match_timeout: Duration::from_secs(10) };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().with_context(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--domain" => args.domain = Some(value.parse().context("--domain")?),
            "--count" => args.count = value.parse().context("--count")?,
            "--rate-hz" => args.rate_hz = value.parse().context("--rate-hz")?,
            "--match-timeout-s" => {
                args.match_timeout = Duration::from_secs_f64(value.parse().context("--match-timeout-s")?)
            }
            _ => bail!("unknown argument {flag}"),
        }
    }
    if !(args.rate_hz.is_finite() && args.rate_hz > 0.0) {
        bail!("--rate-hz must be a positive number, got {}", args.rate_hz);
    }
    Ok(args)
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
        Box::new(port::<Command>(node)?),
        Box::new(port::<Reference>(node)?),
        Box::new(port::<SimStatus>(node)?),
        Box::new(node.clock_publisher(QUEUE_CAPACITY)?),
    ])
}

fn port<M: Pattern>(node: &mut Ros2Node) -> Result<Ros2Publisher<M>> {
    let qos = fracsim_transport::ros2::TopicQos::for_type::<M>();
    Ok(node.create_publisher::<M>(M::TOPIC, qos, QUEUE_CAPACITY)?)
}

fn run() -> Result<()> {
    let args = parse_args()?;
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
