//! Two "hosts" on one machine for tests of what crosses a network: network namespaces A and B,
//! each with its own loopback and one Ethernet interface, joined through a third namespace, the
//! link, where `tests/python/link_emulator.py` forwards every frame between two veth pairs,
//! dropping or delaying it as asked (what `tc qdisc … netem` would do; this VM's kernel has no
//! sch_netem). A and B share nothing but that link — their DDS discovery (multicast) and data
//! (unicast) go through it — while the filesystem, /dev/shm and the processes are the test's.
//! Needs root (`ip netns`); where that is not permitted the test is skipped with the reason.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

use crate::graph::repo_root;

static PAIR_COUNTER: AtomicU32 = AtomicU32::new(0);

/// Address of host A on the link (host B is `.2`).
pub const HOST_A_ADDR: &str = "10.233.0.1/24";
/// Address of host B on the link.
pub const HOST_B_ADDR: &str = "10.233.0.2/24";
/// Longest wait for the link emulator to say it is forwarding.
const EMULATOR_READY_S: u64 = 10;

/// What the link did, per direction (`a->b`, `b->a`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkCounts {
    /// Frames from A delivered to B and frames dropped on the way.
    pub a_to_b: (u64, u64),
    /// Frames from B delivered to A and frames dropped on the way.
    pub b_to_a: (u64, u64),
}

/// Hosts A and B and the link between them; everything is removed when dropped.
#[derive(Debug)]
pub struct TwoHosts {
    /// Namespace of host A.
    pub a: String,
    /// Namespace of host B.
    pub b: String,
    link: String,
    /// The link's two interfaces, towards A and towards B.
    link_ifs: [String; 2],
    emulator: Option<(Child, PathBuf)>,
    dir: PathBuf,
}

fn ip(args: &[&str]) -> Result<()> {
    let out = Command::new("ip").args(args).output().with_context(|| format!("ip {}", args.join(" ")))?;
    if !out.status.success() {
        bail!("ip {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(())
}

impl TwoHosts {
    /// Creates the two hosts and their link (frames pass unharmed until [`Self::start_link`]
    /// says otherwise: no frame passes before it). `None`, with the reason on stderr, where
    /// this process may not create network namespaces.
    pub fn create() -> Option<Self> {
        let n = PAIR_COUNTER.fetch_add(1, Ordering::Relaxed);
        // Interface names have at most 15 bytes: "fx" + pid (≤ 7) + n + 2.
        let tag = format!("fx{}{n}", std::process::id());
        let hosts = Self {
            a: format!("{tag}A"),
            b: format!("{tag}B"),
            link: format!("{tag}L"),
            link_ifs: [format!("{tag}la"), format!("{tag}lb")],
            emulator: None,
            dir: std::env::temp_dir().join(format!("fracsim-{tag}-link")),
        };
        match hosts.build(&tag) {
            Ok(()) => Some(hosts),
            Err(e) => {
                eprintln!("skipped: cannot make two network namespaces joined by veth (needs root and iproute2): {e:#}");
                None
            }
        }
    }

    fn build(&self, tag: &str) -> Result<()> {
        std::fs::create_dir_all(&self.dir)?;
        for ns in [&self.a, &self.b, &self.link] {
            ip(&["netns", "add", ns])?;
            ip(&["-n", ns, "link", "set", "lo", "up"])?;
        }
        for (host, host_if, link_if, addr) in [
            (&self.a, format!("{tag}a0"), &self.link_ifs[0], HOST_A_ADDR),
            (&self.b, format!("{tag}b0"), &self.link_ifs[1], HOST_B_ADDR),
        ] {
            ip(&["link", "add", &host_if, "type", "veth", "peer", "name", link_if])?;
            ip(&["link", "set", &host_if, "netns", host])?;
            ip(&["link", "set", link_if, "netns", &self.link])?;
            ip(&["-n", host, "addr", "add", addr, "dev", &host_if])?;
            ip(&["-n", host, "link", "set", &host_if, "up"])?;
            ip(&["-n", &self.link, "link", "set", link_if, "up"])?;
            // DDS discovery is multicast (239.255.0.1): its route is the link.
            ip(&["-n", host, "route", "add", "224.0.0.0/4", "dev", &host_if])?;
        }
        Ok(())
    }

    /// `command` run on host `ns` (`self.a` or `self.b`): `ip netns exec NS ...`, with its
    /// environment and working directory.
    pub fn on(&self, ns: &str, command: &Command) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", ns]).arg(command.get_program()).args(command.get_args());
        for (k, v) in command.get_envs() {
            match v {
                Some(v) => c.env(k, v),
                None => c.env_remove(k),
            };
        }
        if let Some(dir) = command.get_current_dir() {
            c.current_dir(dir);
        }
        c
    }

    /// Starts forwarding frames between A and B: each dropped with probability `loss`, the rest
    /// delivered `delay_ms` after they arrived (seeded by `seed`). Replaces a link started before.
    pub fn start_link(&mut self, loss: f64, delay_ms: f64, seed: u64) -> Result<()> {
        self.stop_link()?;
        let ready = self.dir.join("ready");
        let stats = self.dir.join("stats.json");
        let _ = std::fs::remove_file(&ready);
        let _ = std::fs::remove_file(&stats);
        let mut emulator = Command::new(crate::graph::python("the link emulator"));
        emulator
            .arg(repo_root().join("tests/python/link_emulator.py"))
            .args(&self.link_ifs)
            .args(["--loss", &loss.to_string(), "--delay-ms", &delay_ms.to_string()])
            .args(["--seed", &seed.to_string()])
            .arg("--ready")
            .arg(&ready)
            .arg("--stats")
            .arg(&stats)
            .stdin(Stdio::null());
        let child = self.on(&self.link, &emulator).spawn().context("starting the link emulator")?;
        self.emulator = Some((child, stats));
        let start = Instant::now();
        while !ready.exists() {
            if start.elapsed() > Duration::from_secs(EMULATOR_READY_S) {
                bail!("the link emulator did not start within {EMULATOR_READY_S} s");
            }
            if let Some((child, _)) = &mut self.emulator {
                if let Some(status) = child.try_wait()? {
                    bail!("the link emulator exited at start ({status})");
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    }

    /// Stops the link (nothing passes until the next [`Self::start_link`]) and returns what it
    /// forwarded and dropped; zeros if it was not running.
    pub fn stop_link(&mut self) -> Result<LinkCounts> {
        let Some((mut child, stats)) = self.emulator.take() else { return Ok(LinkCounts::default()) };
        crate::graph::send_signal(child.id(), "TERM")?;
        child.wait()?;
        let text = std::fs::read_to_string(&stats).context("link emulator statistics")?;
        let json: serde_json::Value = serde_json::from_str(&text)?;
        let pair = |from: &str, to: &str| {
            let d = &json[format!("{from}->{to}")];
            (d["forwarded"].as_u64().unwrap_or(0), d["dropped"].as_u64().unwrap_or(0))
        };
        let [la, lb] = &self.link_ifs;
        Ok(LinkCounts { a_to_b: pair(la, lb), b_to_a: pair(lb, la) })
    }
}

impl Drop for TwoHosts {
    fn drop(&mut self) {
        if let Some((mut child, _)) = self.emulator.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        // Deleting a namespace deletes its veth ends, and with them their peers.
        for ns in [&self.a, &self.b, &self.link] {
            let _ = ip(&["netns", "del", ns]);
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
