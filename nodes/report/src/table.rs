//! Comparison tables: each of our numbers beside the paper's, with the relative difference and
//! a one-line reason where they differ.

/// One row: a quantity, our value, the paper's (if it prints one) and why they differ.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// What is compared, with its unit.
    pub quantity: String,
    /// Our number (from the run, or computed exactly).
    pub ours: f64,
    /// An exact value to hold ours against (frequency response, closed form), if there is one.
    pub exact: Option<f64>,
    /// The paper's number, if it prints one.
    pub paper: Option<f64>,
    /// Why ours and the paper's differ (empty where they agree within the paper's rounding).
    pub reason: String,
}

impl Comparison {
    /// A row with our number only.
    pub fn new(quantity: impl Into<String>, ours: f64) -> Self {
        Self { quantity: quantity.into(), ours, exact: None, paper: None, reason: String::new() }
    }

    /// With an exact value beside ours.
    pub fn exact(mut self, exact: f64) -> Self {
        self.exact = Some(exact);
        self
    }

    /// With the paper's number.
    pub fn paper(mut self, paper: f64) -> Self {
        self.paper = Some(paper);
        self
    }

    /// With a reason for a difference.
    pub fn reason(mut self, reason: impl Into<String>) -> Self {
        self.reason = reason.into();
        self
    }

    /// (ours − paper)/paper, if the paper prints the number and it is not zero.
    pub fn relative_to_paper(&self) -> Option<f64> {
        self.paper.filter(|p| *p != 0.0).map(|p| (self.ours - p) / p)
    }

    /// (ours − exact)/exact, if there is an exact value and it is not zero.
    pub fn relative_to_exact(&self) -> Option<f64> {
        self.exact.filter(|e| *e != 0.0).map(|e| (self.ours - e) / e)
    }
}

/// A number in 5 significant digits (plain where that reads well, else scientific).
pub fn number(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&v.abs()) {
        let digits = (4 - v.abs().log10().floor() as i32).clamp(0, 8) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.4e}")
    }
}

fn percent(r: Option<f64>) -> String {
    match r {
        Some(r) if r.abs() < 5e-5 => format!("{:.1e}", r),
        Some(r) => format!("{:+.2} %", 100.0 * r),
        None => "—".into(),
    }
}

/// The rows as a markdown table.
pub fn markdown(rows: &[Comparison]) -> String {
    let mut out = String::from(
        "| quantity | ours | exact | ours vs exact | paper | ours vs paper | why they differ |\n",
    );
    out.push_str("|---|---:|---:|---:|---:|---:|---|\n");
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            r.quantity,
            number(r.ours),
            r.exact.map(number).unwrap_or_else(|| "—".into()),
            percent(r.relative_to_exact()),
            r.paper.map(number).unwrap_or_else(|| "—".into()),
            percent(r.relative_to_paper()),
            r.reason
        ));
    }
    out
}
