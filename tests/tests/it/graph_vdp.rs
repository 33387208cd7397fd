//! Seed 002's fractional Van der Pol oscillator (μ = 1, γ = 0.98) through sim + recorder
//! processes: from (0.1, 0.1) the oscillation grows to a limit cycle and stays there.

use fracsim_msgs::VdpState;
use fracsim_plot::metrics::oscillation_growth;
use fracsim_plot::recording::Recording;
use fracsim_plot::series::{by_tick, Signal};
use fracsim_tests::graph::GraphRun;

#[test]
fn limit_cycle_neither_grows_nor_decays() {
    let run =
        GraphRun::new("vdp", "vdp").unwrap().set("sim.vdp.mu=1").set("sim.vdp.gamma=0.98").duration(60.0);
    run.run().unwrap();
    let rec = Recording::open(&run.recording).unwrap();
    let s = by_tick::<VdpState>(&rec).unwrap();
    assert_eq!(s.len(), 12_001, "one state per tick at 200 Hz over 60 s");
    let x = Signal {
        name: "x".into(),
        t_s: s.iter().map(|m| m.stamp.as_secs_f64()).collect(),
        values: s.iter().map(|m| m.x).collect(),
    };
    let g = oscillation_growth(&x).unwrap();
    eprintln!("vdp μ=1 γ=0.98: x amplitude {:.4} then {:.4} (ratio {:.5})", g.previous, g.last, g.ratio());
    // Grown: the integer-order VdP cycle at μ = 1 has amplitude ≈ 2; from 0.1 it must be far
    // above the start (an equilibrium-bound or decaying run stays ≤ 0.14).
    assert!(g.last > 1.0, "amplitude {}", g.last);
    // Steady: each window holds ≥ 2 periods (period ≈ 6.7 s, window 15 s), so the window's max
    // and min are the cycle's up to the sampling error (h = 5 ms on a 6.7 s cycle: < 1e-3); 2 %
    // separates a cycle from the e^{±0.1 t}-type drift of a growing or decaying spiral.
    assert!((g.ratio() - 1.0).abs() < 0.02, "ratio {}", g.ratio());
}
