//! Benchmark: ROS 2 publish→receive latency, Rust → Rust through our ports, at a fixed rate.
//!
//! `cargo run --release -p fracsim-transport --bin ros2_latency -- [--rate-hz 1000]
//!  [--duration-s 5] [--domain D]` (`--help` lists them; bad arguments: message, exit 2)
//!
//! Two `Ros2Node`s (two DDS participants) in one process; a loop on absolute deadlines publishes
//! `HalfCarState` (best-effort keep-last 5, the state QoS) and notes the send time; a reader
//! thread notes the receive time. Latency = from `publish` (the real-time thread's `try_send`)
//! to the sample leaving our subscriber's channel: channel → DDS thread → RustDDS over loopback
//! UDP → reader thread → channel. As a control, the same loop sends over a bare crossbeam channel
//! to a thread in the same run (what this VM's scheduling alone costs). Prints a markdown table.
#![forbid(unsafe_code)]

use std::{
    process::ExitCode,
    thread,
    time::{Duration, Instant},
};

use clap::Parser;
use fracsim_msgs::{HalfCarState, Time};
use fracsim_transport::cli::positive_finite;
use fracsim_transport::{
    ros2::{Ros2Node, TopicQos},
    Publisher,
};

/// Channel capacity of both ports (samples).
const QUEUE_CAPACITY: usize = 1000;
/// How long to wait for discovery (s).
const MATCH_TIMEOUT_S: u64 = 15;
/// Samples sent before measuring, to let both sides settle.
const WARMUP_SAMPLES: u64 = 200;

/// Latency statistics of one path.
struct Row {
    path: &'static str,
    sent: u64,
    latencies_us: Vec<f64>,
}

impl Row {
    fn percentile(&self, q: f64) -> f64 {
        let mut v = self.latencies_us.clone();
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            return f64::NAN;
        }
        let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
        v[rank - 1]
    }
}

/// Runs one fixed-rate send loop; `send(seq)` publishes; returns the send instants by seq.
fn paced(count: u64, rate_hz: f64, mut send: impl FnMut(u64)) -> Vec<Instant> {
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let start = Instant::now();
    let mut sent = Vec::with_capacity(count as usize);
    for seq in 0..count {
        let due = start + period.mul_f64(seq as f64);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            thread::sleep(wait);
        }
        sent.push(Instant::now());
        send(seq);
    }
    sent
}

fn latencies(sent: &[Instant], received: &[(u64, Instant)]) -> Vec<f64> {
    received
        .iter()
        .filter(|(seq, _)| *seq >= WARMUP_SAMPLES)
        .filter_map(|(seq, at)| sent.get(*seq as usize).map(|s| at.duration_since(*s).as_secs_f64() * 1e6))
        .collect()
}

fn ros2_row(domain: u16, count: u64, rate_hz: f64) -> Result<Row, String> {
    let pub_node = Ros2Node::with_domain("bench_pub", domain).map_err(|e| e.to_string())?;
    let sub_node = Ros2Node::with_domain("bench_sub", domain).map_err(|e| e.to_string())?;
    let topic = "/fracsim/bench/latency";
    let qos = TopicQos::for_type::<HalfCarState>();
    let mut publisher =
        pub_node.create_publisher::<HalfCarState>(topic, qos, QUEUE_CAPACITY).map_err(|e| e.to_string())?;
    let subscriber =
        sub_node.create_subscriber::<HalfCarState>(topic, qos, QUEUE_CAPACITY).map_err(|e| e.to_string())?;
    if !publisher.wait_for_subscriptions(1, Duration::from_secs(MATCH_TIMEOUT_S)) {
        return Err(format!("no match on {topic} within {MATCH_TIMEOUT_S} s (domain {domain})"));
    }
    let reader = thread::spawn(move || {
        let mut got = Vec::with_capacity(count as usize);
        while let Ok(Some(m)) = subscriber.recv_timeout(Duration::from_secs(1)) {
            got.push((m.seq, Instant::now()));
        }
        got
    });
    let mut msg = HalfCarState::default();
    let sent = paced(count, rate_hz, |seq| {
        msg.seq = seq;
        msg.stamp = Time::from_tick(seq, 1_000_000);
        let _ = publisher.publish(&msg);
    });
    let received = reader.join().map_err(|_| "reader thread panicked".to_string())?;
    Ok(Row {
        path: "ROS 2 (ros2-client) Rust→Rust",
        sent: count - WARMUP_SAMPLES,
        latencies_us: latencies(&sent, &received),
    })
}

fn control_row(count: u64, rate_hz: f64) -> Result<Row, String> {
    let (tx, rx) = crossbeam_channel::bounded::<u64>(QUEUE_CAPACITY);
    let reader = thread::spawn(move || {
        let mut got = Vec::with_capacity(count as usize);
        while let Ok(seq) = rx.recv() {
            got.push((seq, Instant::now()));
        }
        got
    });
    let sent = paced(count, rate_hz, |seq| {
        let _ = tx.try_send(seq);
    });
    drop(tx);
    let received = reader.join().map_err(|_| "reader thread panicked".to_string())?;
    Ok(Row {
        path: "control: crossbeam thread→thread",
        sent: count - WARMUP_SAMPLES,
        latencies_us: latencies(&sent, &received),
    })
}

/// ROS 2 publish→receive latency, Rust → Rust through fracsim's ports, at a fixed rate, beside
/// a crossbeam thread→thread control in the same run. Prints a markdown table.
#[derive(Debug, Parser)]
#[command(name = "ros2_latency")]
struct Cli {
    /// Publish rate (Hz, > 0).
    #[arg(long, default_value_t = 1000.0, value_parser = positive_finite, allow_negative_numbers = true)]
    rate_hz: f64,
    /// Measured duration after the warm-up samples (s, > 0).
    #[arg(long, default_value_t = 5.0, value_parser = positive_finite, allow_negative_numbers = true)]
    duration_s: f64,
    /// DDS domain ID (0..=232; default: 1 + process id mod 200, so parallel runs do not meet).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    domain: Option<u16>,
}

fn run(cli: Cli) -> Result<(), String> {
    let Cli { rate_hz, duration_s, domain } = cli;
    let domain = domain.unwrap_or((std::process::id() % 200 + 1) as u16);
    let count = WARMUP_SAMPLES + (rate_hz * duration_s).round() as u64;
    let rows = [ros2_row(domain, count, rate_hz)?, control_row(count, rate_hz)?];
    println!("ROS 2 publish→receive latency at {rate_hz} Hz for {duration_s} s (after {WARMUP_SAMPLES} warm-up samples)\n");
    println!("| path | sent | received | p50 (µs) | p99 (µs) | max (µs) |");
    println!("|---|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.1} |",
            r.path,
            r.sent,
            r.latencies_us.len(),
            r.percentile(0.50),
            r.percentile(0.99),
            r.percentile(1.0)
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ros2_latency: {e}");
            ExitCode::FAILURE
        }
    }
}
