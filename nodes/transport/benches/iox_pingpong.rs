//! Ping-pong round trip through our iceoryx2 ports vs raw iceoryx2, in the same run, and through
//! our in-process bus (crossbeam, the ports of `fracsim-run`).
//!
//! Two threads busy-poll: the pinger publishes `RoadInput{seq}` on `ping` and spins on `pong`
//! until the echo of that seq returns; the echoer copies every ping back to `pong`. Variants run
//! in interleaved rounds so host load (2 shared cores) hits them alike.
//!
//! `cargo bench -p fracsim-transport --bench iox_pingpong` (≈10–20 s). Prints a markdown table.
#![forbid(unsafe_code)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use fracsim_msgs::RoadInput;
use fracsim_transport::config::{Iceoryx2Config, TransportConfig, TransportKind};
use fracsim_transport::iox::IoxNode;
use fracsim_transport::local::LocalBus;
use fracsim_transport::ports::Transports;
use fracsim_transport::{Publisher, Subscriber};
use hdrhistogram::Histogram;
use iceoryx2::prelude::*;

/// The bus of the [`Variant::Local`] rounds (both threads of a round share it).
static LOCAL_BUS: std::sync::OnceLock<LocalBus> = std::sync::OnceLock::new();

/// Round trips per round and variant.
const TRIPS_PER_ROUND: u64 = 5_000;
/// Interleaved rounds.
const ROUNDS: u64 = 4;
/// Round trips before each round that are not recorded (connection set-up, caches).
const WARMUP_TRIPS: u64 = 500;
/// A round trip that takes longer than this is abandoned (the echo was lost) (ms).
const TRIP_TIMEOUT_MS: u64 = 500;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Variant {
    Raw,
    RawThreadsafe,
    Ports,
    Facade,
    Local,
}

impl Variant {
    fn label(self) -> &'static str {
        match self {
            Variant::Raw => "raw iceoryx2, `ipc::Service` (loan_uninit/write_payload/send, receive)",
            Variant::RawThreadsafe => "raw iceoryx2, `ipc_threadsafe::Service` (the flavour our ports use)",
            Variant::Ports => "our `IoxPublisher` / `IoxSubscriber`",
            Variant::Facade => "our facade (`Transports`, iceoryx2 only, `dyn` ports)",
            Variant::Local => "our in-process bus (`LocalBus`, crossbeam; `fracsim-run`)",
        }
    }
}

type BoxErr = Box<dyn std::error::Error>;

/// One side's ports, whatever the variant.
trait Side {
    fn send(&mut self, msg: &RoadInput) -> Result<(), BoxErr>;
    fn recv(&mut self) -> Result<Option<RoadInput>, BoxErr>;
}

struct Raw<S: Service> {
    _node: Node<S>,
    publ: iceoryx2::port::publisher::Publisher<S, RoadInput, ()>,
    sub: iceoryx2::port::subscriber::Subscriber<S, RoadInput, ()>,
}

impl<S: Service> Raw<S> {
    fn open(ns: &str, out: &str, inp: &str) -> Result<Self, BoxErr> {
        let node = NodeBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled).create::<S>()?;
        let open = |name: &str| {
            let svc: ServiceName =
                format!("{ns}/raw/{}/{name}", core::any::type_name::<S>()).as_str().try_into()?;
            let d = Iceoryx2Config::default();
            Ok::<_, BoxErr>(
                node.service_builder(&svc)
                    .publish_subscribe::<RoadInput>()
                    .max_publishers(d.max_publishers)
                    .max_subscribers(d.max_subscribers)
                    .subscriber_max_buffer_size(d.subscriber_buffer)
                    .open_or_create()?,
            )
        };
        let publ = open(out)?.publisher_builder().create()?;
        let sub = open(inp)?.subscriber_builder().create()?;
        Ok(Self { _node: node, publ, sub })
    }
}

impl<S: Service> Side for Raw<S> {
    fn send(&mut self, msg: &RoadInput) -> Result<(), BoxErr> {
        self.publ.loan_uninit()?.write_payload(*msg).send()?;
        Ok(())
    }
    fn recv(&mut self) -> Result<Option<RoadInput>, BoxErr> {
        Ok(self.sub.receive()?.map(|s| *s.payload()))
    }
}

struct Ours<P, S>(P, S);

impl<P: Publisher<RoadInput>, S: Subscriber<RoadInput>> Side for Ours<P, S> {
    fn send(&mut self, msg: &RoadInput) -> Result<(), BoxErr> {
        Ok(self.0.publish(msg)?)
    }
    fn recv(&mut self) -> Result<Option<RoadInput>, BoxErr> {
        Ok(self.1.try_recv()?)
    }
}

fn open_side(v: Variant, ns: &str, out: &str, inp: &str) -> Result<Box<dyn Side>, BoxErr> {
    let topic = |t: &str| format!("/{v:?}/{t}").to_lowercase();
    Ok(match v {
        Variant::Raw => Box::new(Raw::<ipc::Service>::open(ns, out, inp)?),
        Variant::RawThreadsafe => Box::new(Raw::<ipc_threadsafe::Service>::open(ns, out, inp)?),
        Variant::Ports => {
            let node = IoxNode::new("fracsim_bench", ns, &Iceoryx2Config::default())?;
            let p = node.publisher::<RoadInput>(&topic(out))?;
            let s = node.subscriber::<RoadInput>(&topic(inp))?;
            Box::new(Ours(p, s))
        }
        Variant::Local => {
            let bus = LOCAL_BUS.get_or_init(|| LocalBus::new(Iceoryx2Config::default().subscriber_buffer));
            let (t_out, t_in) = (format!("{ns}{}", topic(out)), format!("{ns}{}", topic(inp)));
            Box::new(Ours(bus.publisher::<RoadInput>(&t_out)?, bus.subscriber::<RoadInput>(&t_in)?))
        }
        Variant::Facade => {
            let mut cfg = TransportConfig::with_transports(&[TransportKind::Iceoryx2]);
            cfg.namespace = ns.to_string();
            let t = Transports::open("fracsim_bench", &cfg, None)?;
            Box::new(Ours(t.publisher::<RoadInput>(&topic(out))?, t.subscriber::<RoadInput>(&topic(inp))?))
        }
    })
}

/// Runs one round of `v`; records round-trip times (ns) into `hist`; returns lost trips.
fn round(v: Variant, ns: &str, hist: &mut Histogram<u64>) -> Result<u64, BoxErr> {
    let stop = Arc::new(AtomicBool::new(false));
    let ready = Arc::new(AtomicBool::new(false));
    let (stop_e, ready_e, ns_e) = (Arc::clone(&stop), Arc::clone(&ready), ns.to_string());
    let echo = thread::spawn(move || -> Result<(), String> {
        let mut side = open_side(v, &ns_e, "pong", "ping").map_err(|e| e.to_string())?;
        ready_e.store(true, Ordering::SeqCst);
        while !stop_e.load(Ordering::Relaxed) {
            match side.recv().map_err(|e| e.to_string())? {
                Some(m) => side.send(&m).map_err(|e| e.to_string())?,
                None => std::hint::spin_loop(),
            }
        }
        Ok(())
    });
    let mut side = open_side(v, ns, "ping", "pong")?;
    while !ready.load(Ordering::SeqCst) {
        thread::sleep(Duration::from_millis(1));
    }
    let mut lost = 0;
    let timeout = Duration::from_millis(TRIP_TIMEOUT_MS);
    for seq in 0..WARMUP_TRIPS + TRIPS_PER_ROUND {
        let msg = RoadInput { seq, u1: seq as f64, ..RoadInput::default() };
        let t0 = Instant::now();
        side.send(&msg)?;
        let got = loop {
            match side.recv()? {
                Some(m) if m.seq == seq => break true,
                Some(_) => {}
                None if t0.elapsed() > timeout => break false,
                None => std::hint::spin_loop(),
            }
        };
        let rtt = t0.elapsed();
        if seq >= WARMUP_TRIPS {
            if got {
                hist.saturating_record(rtt.as_nanos() as u64);
            } else {
                lost += 1;
            }
        }
    }
    stop.store(true, Ordering::SeqCst);
    echo.join().map_err(|_| "echo thread panicked")??;
    Ok(lost)
}

fn main() -> Result<(), BoxErr> {
    set_log_level(LogLevel::Error);
    let variants = [Variant::Raw, Variant::RawThreadsafe, Variant::Ports, Variant::Facade, Variant::Local];
    let mut hists: Vec<Histogram<u64>> = variants
        .iter()
        .map(|_| Histogram::new_with_bounds(1, 10_000_000_000, 3))
        .collect::<Result<_, _>>()?;
    let mut lost = [0u64; 5];
    let ns = format!("bench_pingpong_{}", std::process::id());
    for r in 0..ROUNDS {
        for (i, v) in variants.iter().enumerate() {
            lost[i] += round(*v, &format!("{ns}_{r}"), &mut hists[i])?;
        }
    }
    let us = |h: &Histogram<u64>, q: f64| h.value_at_quantile(q) as f64 * 1e-3;
    let (raw_p50, raw_ts_p50) = (us(&hists[0], 0.5), us(&hists[1], 0.5));
    println!("\nPing-pong round trip, two busy-polling threads, `RoadInput` (64 B), {} trips per variant in {ROUNDS} interleaved rounds\n", ROUNDS * TRIPS_PER_ROUND);
    println!("| path | p50 (µs) | p99 (µs) | max (µs) | p50 / raw ipc | p50 / raw threadsafe | lost |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    for (i, v) in variants.iter().enumerate() {
        let h = &hists[i];
        println!(
            "| {} | {:.2} | {:.2} | {:.1} | {:.2} | {:.2} | {} |",
            v.label(),
            us(h, 0.5),
            us(h, 0.99),
            h.max() as f64 * 1e-3,
            us(h, 0.5) / raw_p50,
            us(h, 0.5) / raw_ts_p50,
            lost[i]
        );
    }
    println!("\nTarget: our iceoryx2 ports within 1.2× of raw iceoryx2 at p50.");
    Ok(())
}
