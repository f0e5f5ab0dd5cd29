//! Tables for the terminal and JSON documents for scripts.
//!
//! Tables size their columns from their content ([`Table`]), so long row labels never push
//! values out of their columns; numbers are shown with a bounded number of significant digits
//! ([`fmt_num`], [`vehicle_models::format_sig`]), so a spring of 0.0003 N/m is never `0.0`.
//! JSON documents write a non-finite number as `null` with a `*_reason` field beside it
//! ([`num_or_null`], [`h2_reason`]); the schema is in docs/user-guide.md ("JSON documents").

use std::fmt::Write;
pub use suspension_study::document::{
    conditioning_json, design_json, h2_reason, named, not_converged_note, num_or_null,
    optimality_json, termination_name,
};
use suspension_study::{Design, Study};
use vehicle_models::format_sig;

/// A number for a table cell: 6 significant digits at most for magnitudes in `[1e-3, 1e6)`
/// (one decimal from 1000 on, four from 1, five below 1: the digits the paper prints),
/// scientific notation with 5 significant digits outside, `inf`/`-inf` as such.
pub fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:.4e}")
    } else {
        let digits = if a >= 1000.0 {
            1
        } else if a >= 1.0 {
            4
        } else {
            5
        };
        format!("{v:.digits$}")
    }
}

/// How a column of a [`Table`] is aligned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Left-aligned (labels, units).
    Left,
    /// Right-aligned (numbers).
    Right,
}

/// A text table whose column widths come from its content (header and cells), one space
/// between columns; the last column is not padded.
#[derive(Debug, Clone, Default)]
pub struct Table {
    header: Vec<String>,
    align: Vec<Align>,
    min: Vec<usize>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these columns `(header, alignment, minimum width)`.
    pub fn new(columns: &[(&str, Align, usize)]) -> Table {
        Table {
            header: columns.iter().map(|c| c.0.to_string()).collect(),
            align: columns.iter().map(|c| c.1).collect(),
            min: columns.iter().map(|c| c.2).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row (missing cells are empty, extra cells are dropped).
    pub fn row(&mut self, cells: Vec<String>) -> &mut Table {
        let mut cells = cells;
        cells.resize(self.header.len(), String::new());
        self.rows.push(cells);
        self
    }

    /// The rendered table, one line per row after the header, each ending in a newline.
    pub fn render(&self) -> String {
        let n = self.header.len();
        let width = |c: &str| c.chars().count();
        let widths: Vec<usize> = (0..n)
            .map(|j| {
                std::iter::once(&self.header[j])
                    .chain(self.rows.iter().map(|r| &r[j]))
                    .map(|c| width(c))
                    .max()
                    .unwrap_or(0)
                    .max(self.min[j])
            })
            .collect();
        let mut s = String::new();
        for cells in std::iter::once(&self.header).chain(&self.rows) {
            let mut line = String::new();
            for (j, c) in cells.iter().enumerate() {
                if j > 0 {
                    line.push(' ');
                }
                let pad = widths[j].saturating_sub(width(c));
                match self.align[j] {
                    Align::Left if j + 1 == n => line.push_str(c),
                    Align::Left => {
                        line.push_str(c);
                        line.extend(std::iter::repeat_n(' ', pad));
                    }
                    Align::Right => {
                        line.extend(std::iter::repeat_n(' ', pad));
                        line.push_str(c);
                    }
                }
            }
            s.push_str(line.trim_end());
            s.push('\n');
        }
        s
    }
}

/// The line of the first-order optimality test in the physical parameters
/// ([`structured_h2::kkt`]: the projected gradient with the bounds' multipliers).
pub fn optimality_line(st: &structured_h2::Stationarity) -> String {
    format!(
        "Optimality (physical parameters, bounds' multipliers): projected gradient {:.3e} {} {:.3e}{}",
        st.measure,
        if st.holds() { "<=" } else { ">" },
        st.tolerance,
        if st.holds() { "" } else { " (not a first-order optimum)" }
    )
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, g| m.max(g.abs()))
}

/// A value cell, `inf` shown as `inf` (the reason is printed beside the table).
fn cell(v: f64) -> String {
    fmt_num(v)
}

/// The readable table of one design: parameters, H2 norm, Table-3 rows and per-output RMS.
pub fn design_table(problem: &Study, d: &Design, start: Option<&[f64]>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Design: {}", d.name);
    if let Some(o) = &d.outcome {
        let _ = writeln!(
            s,
            "Optimizer: {} after {} iterations, {} evaluations ({} gradients), max |dJ/dθ| = {:.3e}",
            termination_name(&o.termination),
            o.iterations,
            o.evaluations,
            o.gradient_evaluations,
            max_abs(&o.gradient)
        );
        if let Some(note) = not_converged_note(&o.termination) {
            let _ = writeln!(s, "{note}");
        }
        if let Some(st) = &o.stationarity {
            let _ = writeln!(s, "{}", optimality_line(st));
        }
    }
    // Never silently: a point whose numbers the conditioning estimate does not vouch for.
    for (k, r) in d.reports.iter().enumerate() {
        if let Some(c) = r.conditioning.as_ref().filter(|c| !c.is_reliable()) {
            let _ = writeln!(
                s,
                "warning: accuracy not guaranteed at operating point {k}: estimated relative \
                 error of J {:.1e} (closed-loop imbalance {:.1e}, Lyapunov condition {:.1e})",
                c.relative_error_estimate, c.closed_loop_imbalance, c.lyapunov_condition
            );
        }
    }
    let _ = writeln!(s);
    if d.names.len() <= 24 {
        let mut t = Table::new(&[
            ("parameter", Align::Left, 12),
            ("start", Align::Right, 14),
            ("value", Align::Right, 14),
            ("dJ/dp", Align::Right, 11),
            ("unit", Align::Left, 0),
        ]);
        for (i, n) in d.names.iter().enumerate() {
            let st = start.map_or("-".to_string(), |t| fmt_num(t[i]));
            let g = d
                .gradient
                .as_ref()
                .map_or("-".to_string(), |g| format!("{:.3e}", g[i]));
            t.row(vec![
                n.clone(),
                st,
                fmt_num(d.values[i]),
                g,
                d.units[i].clone(),
            ]);
        }
        s.push_str(&t.render());
        let _ = writeln!(
            s,
            "(dJ/dp: gradient of the objective per unit of the parameter, physical units)"
        );
        if let suspension_study::study::Structure::Linear(ls) = &problem.structure {
            for line in suspension_study::hardware::roll_stiffness_lines(
                &problem.points[0].plant.vehicle,
                ls,
                &d.values,
            ) {
                let _ = writeln!(s, "{line}");
            }
        }
    } else {
        let _ = writeln!(s, "Gain F ({}x{}):", d.gain.nrows(), d.gain.ncols());
        let cells: Vec<String> = d.gain.iter().map(|v| format_sig(*v, 6)).collect();
        let w = cells.iter().map(String::len).max().unwrap_or(0).max(10);
        for i in 0..d.gain.nrows() {
            let row: Vec<String> = (0..d.gain.ncols())
                .map(|j| format!("{:>w$}", format_sig(d.gain[(i, j)], 6)))
                .collect();
            let _ = writeln!(s, "  {}", row.join(" "));
        }
        if let Some(g) = &d.gradient {
            let _ = writeln!(s, "max |dJ/dF| = {:.3e}", max_abs(g));
        }
    }
    constraints_table(&mut s, problem, d);
    for (k, (p, r)) in problem.points.iter().zip(&d.reports).enumerate() {
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "At {}V = {} m/s, Gr = {:.3e} m^2/(cycle/m){}:",
            p.name
                .as_ref()
                .map_or(String::new(), |n| format!("`{n}`, ")),
            fmt_num(p.speed()),
            p.gr(),
            if problem.points.len() > 1 {
                format!(", weight {}", format_sig(p.weight, 6))
            } else {
                String::new()
            }
        );
        if let Some(why) = d.stability.get(k).and_then(|st| h2_reason(st, r.h2_norm)) {
            let _ = writeln!(s, "H2 norm not finite: {why}");
        }
        let mut t = Table::new(&[
            ("row", Align::Left, 34),
            ("value", Align::Right, 12),
            ("unit", Align::Left, 0),
        ]);
        for row in &r.rows {
            t.row(vec![
                row.label.clone(),
                cell(row.value),
                row.unit.to_string(),
            ]);
        }
        t.row(vec![
            "output RMS".into(),
            "value".into(),
            "unit (SI)".into(),
        ]);
        for o in &r.outputs {
            t.row(vec![o.name.clone(), cell(o.rms), o.unit.to_string()]);
        }
        s.push_str(&t.render());
    }
    if problem.points.len() > 1 {
        let _ = writeln!(
            s,
            "\nObjective (weighted sum over the operating points) Σ w_k J_k = {}",
            fmt_num(d.cost)
        );
    }
    s
}

/// The constraints (values, limits, multipliers) and the parameters on a bound.
fn constraints_table(s: &mut String, problem: &Study, d: &Design) {
    if let Some(c) = &d.constrained {
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "Constraints: {:?} after {} outer iterations (augmented Lagrangian), max violation \
             {:.3e}, max |θ ∂L/∂θ| = {:.3e}",
            c.termination, c.outer_iterations, c.max_violation, c.lagrangian_gradient_inf
        );
    }
    if !d.constraints.is_empty() {
        if d.constrained.is_none() {
            let _ = writeln!(s);
        }
        let multi = problem.points.len() > 1;
        let _ = writeln!(
            s,
            "{:<28} {:>8} {:>12} {:>12}  {:<6} {:>6} {:>12}",
            "constraint (RMS)", "at", "value", "limit", "unit", "active", "multiplier"
        );
        for c in &d.constraints {
            let at = if multi {
                let p = &problem.points[c.point];
                p.name.clone().unwrap_or_else(|| fmt_num(p.speed()))
            } else {
                "-".into()
            };
            let _ = writeln!(
                s,
                "{:<28} {:>8} {:>12} {:>12}  {:<6} {:>6} {:>12}",
                c.output,
                at,
                fmt_num(c.value),
                fmt_num(c.limit),
                c.unit,
                if c.active { "yes" } else { "no" },
                if c.multiplier.is_nan() {
                    "-".to_string()
                } else {
                    fmt_num(c.multiplier)
                }
            );
        }
        if d.constrained.is_some() {
            let _ = writeln!(
                s,
                "(multiplier: dJ/d(limit) = -multiplier, cost per unit of the output)"
            );
        }
    }
    if !d.active_bounds.is_empty() {
        let _ = writeln!(s);
        let _ = writeln!(s, "Parameters on a bound:");
        for b in &d.active_bounds {
            let unit = d
                .names
                .iter()
                .position(|n| *n == b.parameter)
                .map_or("", |i| d.units[i].as_str());
            let _ = writeln!(
                s,
                "  {} = {} {unit}: at its {} bound {} ({})",
                b.parameter,
                fmt_num(
                    d.names
                        .iter()
                        .position(|n| *n == b.parameter)
                        .map_or(b.bound, |i| d.values[i])
                ),
                b.side,
                fmt_num(b.bound),
                b.source
            );
        }
    }
}
