//! Test helper: publishes `RoadInput` over iceoryx2 at a fixed rate until stdin closes (clean
//! exit) or the process is killed.
//!
//! `iox_publisher <file_prefix> <namespace> <rate_hz> <first_seq>`; prints
//! `dead_nodes_cleaned=<n>` once the node exists, then `publishing` once its publisher does.
//! `--help` describes the arguments; bad arguments: a message and exit code 2.
#![forbid(unsafe_code)]

use std::io::{BufRead, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use clap::Parser;
use fracsim_msgs::{Message, RoadInput, Time};
use fracsim_transport::cli::positive_finite;
use fracsim_transport::clock::{FixedRateClock, OverrunPolicy, SystemClock, DEFAULT_SPIN_MARGIN_US};
use fracsim_transport::config::Iceoryx2Config;
use fracsim_transport::iox::IoxNode;
use fracsim_transport::ports::PortMessage;
use fracsim_transport::Publisher;

/// Test helper: publishes `RoadInput` (u1 = seq) over iceoryx2 at a fixed rate until stdin
/// closes or the process is killed.
#[derive(Debug, Parser)]
#[command(name = "iox_publisher")]
struct Cli {
    /// iceoryx2 file prefix (isolates the test's shared-memory segments).
    file_prefix: String,
    /// Service namespace prepended to the topic.
    namespace: String,
    /// Publish rate (Hz, > 0).
    #[arg(value_parser = positive_finite, allow_negative_numbers = true)]
    rate_hz: f64,
    /// seq of the first sample (tick k publishes first_seq + k).
    first_seq: u64,
}

fn run(cli: Cli) -> Result<(), String> {
    let Cli { file_prefix: prefix, namespace, rate_hz: rate, first_seq: first } = cli;
    let settings = Iceoryx2Config { file_prefix: Some(prefix), ..Iceoryx2Config::default() };
    let node = IoxNode::new("fracsim_test_publisher", &namespace, &settings).map_err(|e| e.to_string())?;
    let mut out = std::io::stdout();
    writeln!(out, "dead_nodes_cleaned={}", node.dead_nodes_cleaned()).map_err(|e| e.to_string())?;
    let mut publisher = RoadInput::iox_publisher(&node, RoadInput::TOPIC).map_err(|e| e.to_string())?;
    writeln!(out, "publishing").map_err(|e| e.to_string())?;
    out.flush().map_err(|e| e.to_string())?;

    let stop = Arc::new(AtomicBool::new(false));
    let stop_reader = Arc::clone(&stop);
    std::thread::spawn(move || {
        let stdin = std::io::stdin();
        for _ in stdin.lock().lines() {}
        stop_reader.store(true, Ordering::SeqCst);
    });

    let spin = Duration::from_micros(DEFAULT_SPIN_MARGIN_US);
    let mut clock = FixedRateClock::with_rate(SystemClock::new(), rate, spin, OverrunPolicy::Skip)
        .map_err(|e| e.to_string())?;
    let step_ns = clock.period().as_nanos() as u64;
    while !stop.load(Ordering::SeqCst) {
        let tick = clock.wait();
        let seq = first + tick.index;
        let mut msg = RoadInput { u1: seq as f64, ..RoadInput::default() };
        msg.set_header(Time::from_tick(tick.index, step_ns), seq);
        publisher.publish(&msg).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("iox_publisher: {e}");
        std::process::exit(1);
    }
}
