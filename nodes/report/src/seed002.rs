//! Seed 002: the fractional Van der Pol oscillator — γ_min for μ = 0.5…3 (Matignon against
//! bisection in simulation), phase portraits of every paper case with GL, the CFE + Al-Alaoui
//! equations (both coefficient sets of erratum 2), the default solver and an accurate solver
//! over each other, and the DAC output with a scaling that does not clip at μ = 3.

use fracsim_dynamics::analysis::stability::vdp_gamma_min;
use fracsim_dynamics::analysis::vdp_threshold::vdp_gamma_min_by_bisection;
use fracsim_dynamics::fractional::OperatorParams;
use fracsim_dynamics::integrators::{CommensurateSolver, ImplicitProductTrapezoid};
use fracsim_dynamics::models::vdp::{vdp_rhs, PAPER_CFE_STEP_S, PAPER_GL_STEP_S};
use fracsim_msgs::{DacOutput, VdpState};

use crate::chart::{write_charts, Chart, Series, Style};
use crate::graph::GraphCase;
use crate::signals::{points, states};
use crate::table::{number, Comparison};
use crate::{Context, ReportError, Section};

/// The paper's cases (μ, γ); γ = 0.85 for μ = 2, 3 is its GL figure.
pub const PAPER_CASES: [(f64, f64); 7] =
    [(0.5, 0.95), (1.0, 0.85), (1.0, 0.98), (2.0, 0.95), (3.0, 0.95), (2.0, 0.85), (3.0, 0.85)];
/// The solvers run through the graph: (label, `--set` overrides).
const SOLVERS: [(&str, &[&str]); 4] = [
    ("fast L1 (default)", &[]),
    ("GL (eqs. 4–5)", &["sim.vdp.solver=grunwald_letnikov"]),
    ("CFE, consistent m3, m6", &["sim.vdp.solver={cfe=\"consistent\"}", "sim.rate_hz=100"]),
    ("CFE, printed m3, m6", &["sim.vdp.solver={cfe=\"printed\"}", "sim.rate_hz=100"]),
];
/// Graph runs this section makes: every case with every solver, and the DAC scaling run.
pub const GRAPH_RUNS: usize = PAPER_CASES.len() * SOLVERS.len() + 1;
/// μ of the γ_min table.
const GAMMA_MIN_MUS: [f64; 6] = [0.5, 1.0, 1.5, 1.9, 2.0, 3.0];
/// The paper's printed γ_min (μ = 0.5).
const PAPER_GAMMA_MIN: (f64, f64) = (0.5, 0.8391);
/// A DAC scaling that fits μ = 3's cycle (A_y ≈ 5.0) into 0–3.3 V: y shifted +6 V and divided by 4
/// (0.25–2.75 V); x keeps the paper's +2 V, ÷4 (A_x ≈ 1.9: 0.03–0.97 V).
const WIDE_DAC: [&str; 2] = ["sim.dac.y.offset_v=6.0", "sim.dac.y.divisor=4.0"];
/// The printed CFE coefficients run the oscillator 4× slow: its runs are 4× longer.
const PRINTED_SLOWDOWN: f64 = 4.0;

/// Amplitudes and period of a limit cycle, and its points for the portrait.
#[derive(Debug, Clone)]
struct Cycle {
    amp_x: f64,
    amp_y: f64,
    period: f64,
    portrait: Vec<(f64, f64)>,
}

/// Measures x, y sampled every `h` over the last `window_s` (amplitudes, portrait) and the
/// second half (period from upward zero crossings of x).
fn cycle(x: &[f64], y: &[f64], h: f64, window_s: f64) -> Cycle {
    let n = x.len();
    let from = n.saturating_sub((window_s / h).round() as usize);
    let half = |v: &[f64]| {
        let (lo, hi) =
            v[from..].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), &s| (l.min(s), u.max(s)));
        0.5 * (hi - lo)
    };
    let crossings: Vec<f64> = (n / 2..n - 1)
        .filter(|&i| x[i] < 0.0 && x[i + 1] >= 0.0)
        .map(|i| (i as f64 + x[i] / (x[i] - x[i + 1])) * h)
        .collect();
    let period = if crossings.len() >= 2 {
        (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
    } else {
        f64::NAN
    };
    let stride = ((n - from) / 1500).max(1);
    let portrait = (from..n).step_by(stride).map(|i| (x[i], y[i])).collect();
    Cycle { amp_x: half(x), amp_y: half(y), period, portrait }
}

/// The accurate solver (implicit product trapezoid at h/4) from the scenario's (0.1, 0.1).
fn reference(mu: f64, gamma: f64, duration_s: f64, window_s: f64) -> Result<Cycle, ReportError> {
    let h = PAPER_GL_STEP_S / 4.0;
    let mut solver =
        ImplicitProductTrapezoid::<2>::new(OperatorParams::new("reference", gamma, h)?, [0.1, 0.1]);
    let steps = (duration_s / h).round() as usize;
    let (mut x, mut y) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    for _ in 0..=steps {
        let [a, b] = solver.state();
        x.push(a);
        y.push(b);
        solver.step(&mut |_, s| vdp_rhs(mu, s));
    }
    Ok(cycle(&x, &y, h, window_s))
}

fn tag(mu: f64, gamma: f64) -> String {
    format!("mu{}-g{}", mu, gamma).replace('.', "")
}

/// Builds the section.
pub fn section(ctx: &mut Context<'_>) -> Result<Section, ReportError> {
    let duration = ctx.pick(100.0, 40.0);
    let window = ctx.pick(20.0, 10.0);
    let mut rows = Vec::new();
    let mut md = String::new();

    // γ_min.
    md.push_str(
        "**Oscillation threshold γ_min** (the origin is unstable, the oscillator reaches a limit cycle, only for \
         γ > γ_min = 2·max|arg λ|/π). \"ours\" is found in simulation: the default solver from a kick of 1e-6, \
         bisection on γ to a bracket of 0.0025.\n\n| μ | Matignon γ_min | simulation (bisection) | paper |\n|---:|---:|---:|---:|\n",
    );
    for mu in GAMMA_MIN_MUS {
        let bound = vdp_gamma_min(mu)?;
        let found = vdp_gamma_min_by_bisection(mu, (0.05, 0.999), 0.0025)?.map(|(lo, hi)| 0.5 * (lo + hi));
        let paper = (mu == PAPER_GAMMA_MIN.0).then_some(PAPER_GAMMA_MIN.1);
        md.push_str(&format!(
            "| {mu} | {} | {} | {} |\n",
            number(bound),
            found.map(number).unwrap_or_else(|| "oscillates at every γ ≥ 0.05".into()),
            paper.map(number).unwrap_or_else(|| "—".into())
        ));
        if let Some(f) = found {
            let mut row = Comparison::new(format!("γ_min at μ = {mu}, simulation"), f).exact(bound);
            if let Some(p) = paper {
                row = row.paper(p);
            }
            rows.push(row);
        }
    }

    md.push_str(
        "\nFor μ ≥ 2 both eigenvalues are real and positive (an unstable node), so Matignon's bound is 0. At μ = 3 \
         the kick nevertheless does not grow within 300 s below γ ≈ 0.2: not explained yet (the growth rate \
         λ^(1/γ) of the slow eigenvalue 0.38 is below 1e-4 /s there, but the fast one, 2.62, should dominate).\n",
    );

    // Limit cycles through the graph.
    md.push_str(&format!(
        "\n**Limit cycles** of the paper's cases through the graph, from (0.1, 0.1) for {duration} s (GL and the \
         default solver at the paper's h = 5 ms, 200 Hz; CFE at T = 10 ms, 100 Hz), against the accurate solver \
         (implicit product trapezoid with Newton at h/4, its convergence in `nodes/dynamics/tests/it/vdp_reference_solver.rs`). \
         Amplitudes over the last {window} s, period from the second half (the printed CFE set runs 4× as long). \
         Each cell: ΔA_x, ΔA_y, ΔT relative to the accurate solver (for the printed set, T as a multiple of the \
         consistent set's). The consistent CFE is a first-order filter, accurate near 1 rad/s only: its period \
         errors grow with μ and memory (γ = 0.85).\n\n| μ, γ | accurate A_x, A_y, T |"
    ));
    for (label, _) in SOLVERS {
        md.push_str(&format!(" {label} |"));
    }
    md.push_str("\n|---|---|---|---|---|---|\n");
    let mut charts = Vec::new();
    let mut printed_ratios = Vec::new();
    let mut dac_clipped_default = 0u32;
    for (mu, gamma) in PAPER_CASES {
        let r = reference(mu, gamma, duration, window)?;
        md.push_str(&format!(
            "| μ = {mu}, γ = {gamma} | {}, {}, {} |",
            number(r.amp_x),
            number(r.amp_y),
            number(r.period)
        ));
        let mut series = vec![Series::new("accurate (h/4)", r.portrait.clone(), Style::Solid, 6)];
        let mut consistent_period = f64::NAN;
        for (i, (label, sets)) in SOLVERS.iter().enumerate() {
            let stretch = if i == 3 { PRINTED_SLOWDOWN } else { 1.0 };
            let mut case = GraphCase::new(
                &format!("seed002-{}-{i}", tag(mu, gamma)),
                &format!("seed 002: μ = {mu}, γ = {gamma}, {label}"),
                "vdp",
                duration * stretch,
            )
            .set(format!("sim.vdp.mu={mu}"))
            .set(format!("sim.vdp.gamma={gamma}"));
            for s in *sets {
                case = case.set(*s);
            }
            let path = ctx.runner.run(&case, ctx.progress)?;
            let s = states::<VdpState>(&path)?;
            let h = if sets.iter().any(|s| s.contains("rate_hz=100")) {
                PAPER_CFE_STEP_S
            } else {
                PAPER_GL_STEP_S
            };
            let x: Vec<f64> = s.iter().map(|m| m.x).collect();
            let y: Vec<f64> = s.iter().map(|m| m.y).collect();
            let c = cycle(&x, &y, h, window * stretch);
            let d = |ours: f64, exact: f64| 100.0 * (ours / exact - 1.0);
            if i == 2 {
                consistent_period = c.period;
            }
            if i == 3 {
                let ratio = c.period / consistent_period;
                md.push_str(&format!(
                    " {:+.2} %, {:+.2} %, T × {ratio:.3} |",
                    d(c.amp_x, r.amp_x),
                    d(c.amp_y, r.amp_y)
                ));
                printed_ratios.push(ratio);
            } else {
                md.push_str(&format!(
                    " {:+.2} %, {:+.2} %, {:+.2} % |",
                    d(c.amp_x, r.amp_x),
                    d(c.amp_y, r.amp_y),
                    d(c.period, r.period)
                ));
            }
            let name = format!("μ = {mu}, γ = {gamma}, {label}");
            rows.push(Comparison::new(format!("{name}: A_x"), c.amp_x).exact(r.amp_x));
            rows.push(Comparison::new(format!("{name}: A_y"), c.amp_y).exact(r.amp_y));
            let exact_period = r.period * stretch;
            rows.push(Comparison::new(format!("{name}: period (s)"), c.period).exact(exact_period));
            if i == 0 && mu == 3.0 && gamma == 0.95 {
                dac_clipped_default = states::<DacOutput>(&path)?.last().map(|m| m.clipped).unwrap_or(0);
            }
            series.push(Series::new(
                *label,
                c.portrait,
                if i == 0 { Style::Solid } else { Style::Dashed },
                i,
            ));
        }
        md.push('\n');
        charts.push(Chart {
            title: format!("seed 002: μ = {mu}, γ = {gamma}"),
            x_label: "x".into(),
            y_label: "y".into(),
            series,
            ..Chart::default()
        });
    }
    let portraits = "seed002-phase-portraits.png".to_string();
    write_charts(&charts, 3, &ctx.figure_path(&portraits))?;
    let ratio_range =
        printed_ratios.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
    md.push_str(&format!(
        "\nThe printed m3, m6 (erratum 2) run the oscillator {:.3}–{:.3}× slow (period against the consistent set's): \
         they are a Tustin transform at T/4, read with t = nT. GL and the default solver are first order: at 5 ms \
         their differences are a few 0.1 %, and halve at 2.5 ms.\n\n![phase portraits]({portraits})\n",
        ratio_range.0, ratio_range.1
    ));
    rows.push(Comparison::new("CFE printed m3, m6: slowest period ratio", ratio_range.1).exact(4.0));
    rows.push(Comparison::new("CFE printed m3, m6: fastest period ratio", ratio_range.0).exact(4.0));

    // DAC.
    let dac_case =
        GraphCase::new("seed002-dac-wide", "seed 002: μ = 3, γ = 0.95, DAC scaled to fit", "vdp", duration)
            .set("sim.vdp.mu=3.0")
            .set("sim.vdp.gamma=0.95");
    let dac_case = WIDE_DAC.iter().fold(dac_case, |c, s| c.set(*s));
    let path = ctx.runner.run(&dac_case, ctx.progress)?;
    let dac = states::<DacOutput>(&path)?;
    let wide_clipped = dac.last().map(|m| m.clipped).unwrap_or(0);
    let t = |m: &DacOutput| m.stamp.as_secs_f64();
    let dac_chart = [
        Chart {
            title: "seed 002: DAC volts, μ = 3, γ = 0.95 (x: +2 V ÷4, y: +6 V ÷4)".into(),
            x_label: "t (s)".into(),
            y_label: "V".into(),
            series: vec![
                Series::new("x channel", points(&dac, 4, t, |m| m.volts_x), Style::Solid, 0),
                Series::new("y channel", points(&dac, 4, t, |m| m.volts_y), Style::Solid, 1),
            ],
            ..Chart::default()
        },
        Chart {
            title: "seed 002: DAC codes (12 bit)".into(),
            x_label: "t (s)".into(),
            y_label: "code".into(),
            series: vec![
                Series::new("x code", points(&dac, 4, t, |m| f64::from(m.code_x)), Style::Solid, 0),
                Series::new("y code", points(&dac, 4, t, |m| f64::from(m.code_y)), Style::Solid, 1),
            ],
            ..Chart::default()
        },
    ];
    let dac_png = "seed002-dac.png".to_string();
    write_charts(&dac_chart, 2, &ctx.figure_path(&dac_png))?;
    md.push_str(&format!(
        "\n**DAC output** (the paper's Arduino DUE: 12 bit, 0–3.3 V). At μ = 3, γ = 0.95 the paper's scaling \
         (x: +2 V, ÷4; y: +3 V, ÷6) clipped **{dac_clipped_default}** samples of {n}; with y divided by \
         4 after a +6 V shift it clipped **{wide_clipped}**.\n\n![DAC]({dac_png})\n",
        n = dac.len()
    ));
    rows.push(Comparison::new("DAC clipped samples, paper scaling, μ = 3", f64::from(dac_clipped_default)));
    rows.push(
        Comparison::new("DAC clipped samples, wide scaling, μ = 3", f64::from(wide_clipped)).exact(0.0),
    );
    Ok(Section {
        title: "Seed 002: fractional Van der Pol oscillator".into(),
        markdown: md,
        rows,
        figures: vec![portraits, dac_png],
    })
}
