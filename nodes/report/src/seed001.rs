//! Seed 001: the mass–spring–damper with full-state feedback (Ackermann, K = [99, 18], N̄ = 100)
//! against PID (Kp = 10, Ki = 5, Kd = 2) and the open loop — Tables 1 and 2 and Figs. 5–10,
//! every run through the graph (sim, controller, recorder).

use fracsim_dynamics::analysis::step_metrics::{step_metrics, StepMetrics};
use fracsim_msgs::MsdState;

use crate::chart::{write_charts, Chart, Series, Style};
use crate::graph::GraphCase;
use crate::signals::{points, states};
use crate::table::{markdown, Comparison};
use crate::{Context, ReportError, Section};

/// Graph runs this section makes.
pub const GRAPH_RUNS: usize = 7;
/// Table 1 (open loop): rise and settling time (s).
const PAPER_OPEN_LOOP: (f64, f64) = (3.36, 6.83);
/// Table 2, state feedback: rise (s), settling (s), overshoot (%).
const PAPER_STATE_FEEDBACK: (f64, f64, f64) = (0.344, 0.59, 0.0);
/// Table 2, PID: rise (s), settling (s), overshoot (%).
const PAPER_PID: (f64, f64, f64) = (0.442, 2.46, 13.5);
/// Fig. 6: the steady-state error without N̄.
const PAPER_ERROR_WITHOUT_N_BAR: f64 = 0.99;
/// Our step metrics use the paper's definitions: 10–90 % rise, 2 % settling band.
const SETTLING_BAND: f64 = 0.02;

/// When the step response of a double pole at −p, y = 1 − (1 + pt)e^{−pt} (monotonic, no
/// overshoot), crosses `level`: by bisection.
fn double_pole_crossing_s(p: f64, level: f64) -> f64 {
    let y = |t: f64| 1.0 - (1.0 + p * t) * (-p * t).exp();
    let (mut lo, mut hi) = (0.0, 100.0 / p);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if y(mid) < level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// (rise 10–90 %, settling into the 2 % band) of a double pole at −p.
fn double_pole_metrics(p: f64) -> (f64, f64) {
    (
        double_pole_crossing_s(p, 0.9) - double_pole_crossing_s(p, 0.1),
        double_pole_crossing_s(p, 1.0 - SETTLING_BAND),
    )
}

struct Run {
    label: &'static str,
    states: Vec<MsdState>,
}

impl Run {
    fn t(&self) -> Vec<f64> {
        self.states.iter().map(|m| m.stamp.as_secs_f64()).collect()
    }

    fn metrics(&self, final_value: f64) -> Result<StepMetrics, ReportError> {
        let y: Vec<f64> = self.states.iter().map(|m| m.y).collect();
        step_metrics(&self.t(), &y, final_value).map_err(|e| ReportError::Recording {
            path: format!("the {} run", self.label).into(),
            message: e.to_string(),
        })
    }
}

fn run(
    ctx: &mut Context<'_>,
    id: &str,
    label: &'static str,
    scenario: &str,
    duration_s: f64,
    sets: &[&str],
) -> Result<Run, ReportError> {
    let mut case = GraphCase::new(id, &format!("seed 001: {label}"), scenario, duration_s);
    for s in sets {
        case = case.set(*s);
    }
    let path = ctx.runner.run(&case, ctx.progress)?;
    Ok(Run { label, states: states::<MsdState>(&path)? })
}

/// Builds the section.
pub fn section(ctx: &mut Context<'_>) -> Result<Section, ReportError> {
    let open =
        run(ctx, "seed001-open-loop", "open loop, unit step", "msd-open-loop", ctx.pick(15.0, 10.0), &[])?;
    let sf = run(ctx, "seed001-state-feedback", "state feedback, unit step", "msd-state-feedback", 5.0, &[])?;
    let pid = run(ctx, "seed001-pid", "PID, unit step", "msd-pid", ctx.pick(10.0, 6.0), &[])?;
    let free = run(
        ctx,
        "seed001-fig5",
        "state feedback from x(0) = [1, 0], r = 0",
        "msd-state-feedback",
        2.0,
        &["sim.msd.y0=1.0", "controller.reference.kind=zero"],
    )?;
    let unity = run(
        ctx,
        "seed001-fig6",
        "state feedback without N̄, unit step",
        "msd-state-feedback",
        3.0,
        &["controller.reference_gain=unity"],
    )?;
    let square_duration = ctx.pick(12.0, 8.0);
    let sf_square = run(
        ctx,
        "seed001-square-sf",
        "state feedback, square wave",
        "msd-square-wave",
        square_duration,
        &[],
    )?;
    let pid_square = run(
        ctx,
        "seed001-square-pid",
        "PID, square wave",
        "msd-pid",
        square_duration,
        &[
            "controller.reference.kind=square",
            "controller.reference.amplitude=0.5",
            "controller.reference.offset=0.5",
            "controller.reference.period_s=4.0",
        ],
    )?;

    let (ol_rise, ol_settle) = double_pole_metrics(1.0);
    let (sf_rise, sf_settle) = double_pole_metrics(10.0);
    let (m_open, m_sf, m_pid) = (open.metrics(1.0)?, sf.metrics(1.0)?, pid.metrics(1.0)?);
    let some = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let mut table1 = vec![
        Comparison::new("open loop: rise time 10–90 % (s)", some(m_open.rise_time_s)).exact(ol_rise).paper(PAPER_OPEN_LOOP.0),
        Comparison::new("open loop: settling time 2 % (s)", some(m_open.settling_time_s))
            .exact(ol_settle)
            .paper(PAPER_OPEN_LOOP.1)
            .reason(format!(
                "no band gives 6.83 s for y = 1 − (1+t)e^(−t): 2 % gives {ol_settle:.3} s, 1 % {:.3} s; the paper's figure is not reproducible from its model",
                double_pole_crossing_s(1.0, 0.99)
            )),
    ];
    let table2 = vec![
        Comparison::new("state feedback: rise time (s)", some(m_sf.rise_time_s)).exact(sf_rise).paper(PAPER_STATE_FEEDBACK.0).reason(
            "the closed form for the double pole at −10 is 0.3358 s; the paper's Simulink settings are not given",
        ),
        Comparison::new("state feedback: settling time (s)", some(m_sf.settling_time_s)).exact(sf_settle).paper(PAPER_STATE_FEEDBACK.1),
        Comparison::new("state feedback: overshoot (%)", m_sf.overshoot_pct).exact(0.0).paper(PAPER_STATE_FEEDBACK.2),
        Comparison::new("PID: rise time (s)", some(m_pid.rise_time_s)).paper(PAPER_PID.0),
        Comparison::new("PID: settling time (s)", some(m_pid.settling_time_s)).paper(PAPER_PID.1),
        Comparison::new("PID: overshoot (%)", m_pid.overshoot_pct).paper(PAPER_PID.2),
    ];
    let last_unity = unity.states.last().map(|m| m.r - m.y).unwrap_or(f64::NAN);
    table1.push(
        Comparison::new("state feedback without N̄: steady-state error r − y (Fig. 6)", last_unity)
            .exact(1.0 - 1.0 / 100.0)
            .paper(PAPER_ERROR_WITHOUT_N_BAR)
            .reason("the paper rounds 1 − 1/100 = 0.99"),
    );

    let figures = vec![
        figure_free_and_unity(ctx, &free, &unity)?,
        figure_step_overlay(ctx, &[&sf, &pid, &open])?,
        figure_square(ctx, &[&sf_square, &pid_square])?,
    ];
    let mut md = String::from(
        "m = 1 kg, k = 1 N/m, d = 2 N·s/m; Ackermann at poles −10, −10 gives K = [99, 18] and N̄ = 100; \
         PID Kp = 10, Ki = 5, Kd = 2. Rise 10→90 %, settling into ±2 %. \"exact\" for the open loop and \
         the state feedback is the closed form of a double pole (y = 1 − (1 + pt)e^(−pt), p = 1 and 10).\n\n\
         **Table 1 and Fig. 6**\n\n",
    );
    md.push_str(&markdown(&table1));
    md.push_str("\n**Table 2**\n\n");
    md.push_str(&markdown(&table2));
    md.push_str(&format!(
        "\n![Fig. 5: states from x(0) = [1, 0] under state feedback; Fig. 6: step without N̄]({})\n\n\
         ![Figs. 7, 8: step responses and errors, state feedback vs PID vs open loop]({})\n\n\
         ![Figs. 9, 10: square wave and errors, state feedback vs PID]({})\n",
        figures[0], figures[1], figures[2]
    ));
    let mut rows = table1;
    rows.extend(table2);
    Ok(Section {
        title: "Seed 001: mass–spring–damper, state feedback against PID".into(),
        markdown: md,
        rows,
        figures,
    })
}

fn t_of(m: &MsdState) -> f64 {
    m.stamp.as_secs_f64()
}

fn figure_free_and_unity(ctx: &Context<'_>, free: &Run, unity: &Run) -> Result<String, ReportError> {
    let charts = [
        Chart {
            title: "seed 001 Fig. 5: x(0) = [1, 0], u = −K·x".into(),
            x_label: "t (s)".into(),
            y_label: "state".into(),
            series: vec![
                Series::new("x₁ = y (m)", points(&free.states, 2, t_of, |m| m.y), Style::Solid, 0),
                Series::new("x₂ = ẏ (m/s)", points(&free.states, 2, t_of, |m| m.dy), Style::Solid, 1),
            ],
            ..Chart::default()
        },
        Chart {
            title: "seed 001 Fig. 6: unit step, u = −K·x + r (no N̄)".into(),
            x_label: "t (s)".into(),
            y_label: "y (m)".into(),
            series: vec![Series::new("y", points(&unity.states, 2, t_of, |m| m.y), Style::Solid, 0)],
            ..Chart::default()
        },
    ];
    let name = "seed001-fig5-fig6.png".to_string();
    write_charts(&charts, 2, &ctx.figure_path(&name))?;
    Ok(name)
}

fn overlay(title: &str, y_label: &str, runs: &[&Run], reference: bool, error: bool) -> Chart {
    let mut series: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let pts = if error {
                points(&r.states, 5, t_of, |m| m.r - m.y)
            } else {
                points(&r.states, 5, t_of, |m| m.y)
            };
            Series::new(r.label, pts, Style::Solid, i)
        })
        .collect();
    if reference {
        series.push(Series::new("reference r", points(&runs[0].states, 5, t_of, |m| m.r), Style::Dashed, 6));
    }
    Chart {
        title: title.into(),
        x_label: "t (s)".into(),
        y_label: y_label.into(),
        series,
        ..Chart::default()
    }
}

fn figure_step_overlay(ctx: &Context<'_>, runs: &[&Run]) -> Result<String, ReportError> {
    let charts = [
        overlay("seed 001 Fig. 7: unit step", "y (m)", runs, true, false),
        overlay("seed 001 Fig. 8: error r − y", "e (m)", &runs[..2], false, true),
    ];
    let name = "seed001-fig7-fig8.png".to_string();
    write_charts(&charts, 2, &ctx.figure_path(&name))?;
    Ok(name)
}

fn figure_square(ctx: &Context<'_>, runs: &[&Run]) -> Result<String, ReportError> {
    let charts = [
        overlay("seed 001 Fig. 9: square wave", "y (m)", runs, true, false),
        overlay("seed 001 Fig. 10: error r − y", "e (m)", runs, false, true),
    ];
    let name = "seed001-fig9-fig10.png".to_string();
    write_charts(&charts, 2, &ctx.figure_path(&name))?;
    Ok(name)
}
