//! A controller written outside fracsim, on iceoryx2 with nothing of fracsim but its message
//! crate: it joins a running mass–spring–damper rig (`run.sh msd-state-feedback --set
//! sim.mode="realtime" --external controller`) and closes the loop with full-state feedback
//! u = −K·x + N̄·r, as docs/hil.md describes. K = [99, 18] and N̄ = 100 place the closed-loop
//! poles at −10, −10 for m = 1, k = 1, d = 2 (seed 001); r is a unit step at t = 0.
//!
//! ```text
//! cargo run --example msd_controller_iox -p fracsim-msgs -- --namespace run_123_4 [--iox-prefix P]
//! ```
//!
//! The contract it follows (docs/hil.md): the services are `<namespace>/fracsim/msd/state`
//! (read), `<namespace>/fracsim/reference` and `<namespace>/fracsim/command` (written) and
//! `<namespace>/fracsim/status` (read, for the end of the run); every service carries the user
//! header [`SendHeader`]; for each state k it sends Reference k and Command k, stamped as state
//! k, before the sim's next tick. It opens the services the rig created (waiting for them if it
//! starts first), so it needs none of their settings.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use fracsim_msgs::{Command, Message, MsdState, Reference, SendHeader, SimStatus, STATUS_FLAGS_FINAL};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

/// The state-feedback gain for poles −10, −10 (seed 001).
const K: [f64; 2] = [99.0, 18.0];
/// The reference gain N̄ for the same design.
const N_BAR: f64 = 100.0;
/// The reference: a unit step at t = 0 (so r = 1 at every tick).
const STEP: f64 = 1.0;
/// How long it waits for the rig's services (s).
const JOIN_TIMEOUT_S: u64 = 60;

type Error = Box<dyn std::error::Error>;

/// The command-line options: the run's namespace and iceoryx2 file prefix (the join line's
/// `transport.namespace` and `transport.iceoryx2.file_prefix`).
struct Options {
    namespace: String,
    iox_prefix: Option<String>,
}

fn options() -> Result<Options, Error> {
    let mut args = std::env::args().skip(1);
    let (mut namespace, mut iox_prefix) = (None, None);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--namespace" => namespace = args.next(),
            "--iox-prefix" => iox_prefix = args.next(),
            other => return Err(format!("unknown argument {other} (--namespace NS [--iox-prefix P])").into()),
        }
    }
    Ok(Options {
        namespace: namespace.ok_or("--namespace NS is required (the run's transport.namespace)")?,
        iox_prefix,
    })
}

/// The system clock in ns since the UNIX epoch, for the send-time header.
fn now_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

/// Opens the rig's service of `M` on `<namespace><M::TOPIC>`, waiting until the rig has made it.
fn service<M: Message>(
    node: &Node<ipc::Service>,
    namespace: &str,
) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, M, SendHeader>, Error>
{
    let topic = M::TOPIC.trim_start_matches('/');
    let name = ServiceName::new(&if namespace.is_empty() {
        topic.to_string()
    } else {
        format!("{namespace}/{topic}")
    })?;
    let start = Instant::now();
    loop {
        match node.service_builder(&name).publish_subscribe::<M>().user_header::<SendHeader>().open() {
            Ok(service) => return Ok(service),
            Err(e) if start.elapsed() < Duration::from_secs(JOIN_TIMEOUT_S) => {
                let _ = e;
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => {
                return Err(
                    format!("{}: no such service after {JOIN_TIMEOUT_S} s: {e:?}", name.as_str()).into()
                )
            }
        }
    }
}

fn send<M: Message>(publisher: &Publisher<ipc::Service, M, SendHeader>, msg: M) -> Result<(), Error> {
    let mut sample = publisher.loan_uninit()?;
    sample.user_header_mut().send_time_ns = now_ns();
    sample.write_payload(msg).send()?;
    Ok(())
}

/// Answers `state` (Reference k, then Command k); returns the force.
fn answer(
    state: &MsdState,
    references: &Publisher<ipc::Service, Reference, SendHeader>,
    commands: &Publisher<ipc::Service, Command, SendHeader>,
) -> Result<f64, Error> {
    let r = STEP;
    let u = -K[0] * state.y - K[1] * state.dy + N_BAR * r;
    send(references, Reference { stamp: state.stamp, seq: state.seq, r })?;
    send(commands, Command { stamp: state.stamp, seq: state.seq, u1: u, u2: 0.0 })?;
    Ok(u)
}

fn main() -> Result<(), Error> {
    let opts = options()?;
    // iceoryx2 says at info level that no config file was loaded: errors only.
    set_log_level_from_env_or(LogLevel::Error);
    let mut config = Config::global_config().clone();
    if let Some(prefix) = &opts.iox_prefix {
        config.global.prefix = FileName::new(prefix.as_bytes())?;
    }
    let node = NodeBuilder::new().config(&config).create::<ipc::Service>()?;
    // A namespace prefixes every service: "<namespace>/fracsim/...".
    let states: Subscriber<ipc::Service, MsdState, SendHeader> =
        service::<MsdState>(&node, &opts.namespace)?.subscriber_builder().create()?;
    let status: Subscriber<ipc::Service, SimStatus, SendHeader> =
        service::<SimStatus>(&node, &opts.namespace)?.subscriber_builder().create()?;
    let references = service::<Reference>(&node, &opts.namespace)?.publisher_builder().create()?;
    let commands = service::<Command>(&node, &opts.namespace)?.publisher_builder().create()?;
    eprintln!("msd_controller_iox: joined {}: answering states", opts.namespace);
    let (mut answered, mut last) = (0u64, None::<u64>);
    loop {
        while let Some(s) = status.receive()? {
            if s.payload().flags & STATUS_FLAGS_FINAL != 0 {
                // States sent just before the final status: answer them too.
                while let Some(state) = states.receive()? {
                    answer(state.payload(), &references, &commands)?;
                    answered += 1;
                }
                eprintln!(
                    "msd_controller_iox: the run ended at tick {}; {answered} states answered",
                    s.payload().seq
                );
                return Ok(());
            }
        }
        match states.receive()? {
            // Each state once, in order (the rig keeps its newest state for a joiner).
            Some(state) if last.is_none_or(|l| state.payload().seq > l) => {
                answer(state.payload(), &references, &commands)?;
                last = Some(state.payload().seq);
                answered += 1;
            }
            Some(_) => {}
            None => std::thread::sleep(Duration::from_micros(20)),
        }
    }
}
