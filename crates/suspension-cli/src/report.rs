//! Tables for the terminal and JSON documents for scripts.
//!
//! Tables size their columns from their content ([`Table`]), so long row labels never push
//! values out of their columns; numbers are shown with a bounded number of significant digits
//! ([`fmt_num`], [`vehicle_models::format_sig`]), so a spring of 0.0003 N/m is never `0.0`.
//! JSON documents write a non-finite number as `null` with a `*_reason` field beside it
//! ([`num_or_null`], [`h2_reason`]); the schema is in docs/user-guide.md ("JSON documents").

use crate::problem::{Design, Problem};
use serde_json::{json, Map, Value};
use std::fmt::Write;
use structured_h2::{Stability, Termination};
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

/// Why an H2 norm (or cost) is not a finite number, from the closed loop's stability: `None`
/// when `value` is finite.
pub fn h2_reason(stability: &Stability, value: f64) -> Option<String> {
    if value.is_finite() {
        None
    } else if !stability.is_stable() {
        Some(format!(
            "unstable closed loop (spectral abscissa {} is not safely below 0)",
            format_sig(stability.abscissa, 3)
        ))
    } else {
        Some(
            "infinite cost: the closed loop has a direct feedthrough D11 + D12 F D21 != 0 from \
             the disturbances to the costs"
                .into(),
        )
    }
}

/// A JSON number, or `null` when `v` is not finite (JSON has no `inf`; the document says why
/// in a `*_reason` field beside it).
pub fn num_or_null(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The termination's name as printed in tables, JSON and CSV (its `Debug` form: every variant,
/// also ones added later, prints by its own name).
pub fn termination_name(t: &Termination) -> String {
    format!("{t:?}")
}

/// The line a table prints under the optimizer summary when the run did not converge (`None`
/// when it did).
pub fn not_converged_note(t: &Termination) -> Option<String> {
    (!t.is_converged()).then(|| {
        if *t == Termination::NotStationary {
            return "NOT CONVERGED: the gradient test in the optimizer's variables held, but the \
                    design fails the first-order optimality test in the physical parameters \
                    (see Optimality); the values below are the best point found"
                .to_string();
        }
        format!(
            "NOT CONVERGED: the optimizer stopped on {} before meeting the gradient tolerance; \
             the values below are the best point it found",
            termination_name(t)
        )
    })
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

/// The optimality test as JSON: `measure`, `tolerance`, `holds` and per parameter its physical
/// gradient, scale, bound side (`lower`/`upper`/`null`) and bound multiplier.
pub fn optimality_json(names: &[String], st: &structured_h2::Stationarity) -> Value {
    let params: Map<String, Value> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            (
                n.clone(),
                json!({
                    "gradient": num_or_null(st.physical_gradient[i]),
                    "scale": num_or_null(st.scales[i]),
                    "projected_step": num_or_null(st.projected_step[i]),
                    "bound": match st.bounds[i] {
                        Some(structured_h2::BoundSide::Lower) => json!("lower"),
                        Some(structured_h2::BoundSide::Upper) => json!("upper"),
                        None => Value::Null,
                    },
                    "multiplier": num_or_null(st.multipliers[i]),
                }),
            )
        })
        .collect();
    json!({
        "measure": num_or_null(st.measure),
        "tolerance": num_or_null(st.tolerance),
        "holds": st.holds(),
        "parameters": params,
    })
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, g| m.max(g.abs()))
}

/// A value cell, `inf` shown as `inf` (the reason is printed beside the table).
fn cell(v: f64) -> String {
    fmt_num(v)
}

/// The readable table of one design: parameters, H2 norm, Table-3 rows and per-output RMS.
pub fn design_table(problem: &Problem, d: &Design, start: Option<&[f64]>) -> String {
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
        if let crate::problem::Structure::Linear(ls) = &problem.structure {
            for line in crate::hardware::roll_stiffness_lines(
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
            fmt_num(p.speed),
            p.gr,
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

/// A map `name → value` (non-finite values `null`).
fn named(names: &[String], values: &[f64]) -> Value {
    Value::Object(
        names
            .iter()
            .zip(values)
            .map(|(n, v)| (n.clone(), num_or_null(*v)))
            .collect(),
    )
}

/// The constraints (values, limits, multipliers) and the parameters on a bound.
fn constraints_table(s: &mut String, problem: &Problem, d: &Design) {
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
                p.name.clone().unwrap_or_else(|| fmt_num(p.speed))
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

/// The JSON block of operating point `k` of a design: `speed`, `gr`, `weight`, `cost`,
/// `h2_norm` (and `h2_norm_reason` when it is `null`), `rms`, `outputs`, `stability`.
fn point_json(problem: &Problem, d: &Design, k: usize) -> Value {
    let r = &d.reports[k];
    let p = &problem.points[k];
    let rms: Map<String, Value> = r
        .rows
        .iter()
        .filter(|x| x.key != "h2_norm")
        .map(|x| (x.key.clone(), num_or_null(x.value)))
        .collect();
    let outputs: Map<String, Value> = r
        .outputs
        .iter()
        .map(|o| (o.name.clone(), num_or_null(o.rms)))
        .collect();
    let mut v = json!({
        "speed": p.speed,
        "gr": p.gr,
        "weight": p.weight,
        "cost": num_or_null(r.cost),
        "h2_norm": num_or_null(r.h2_norm),
        "rms": rms,
        "outputs": outputs,
    });
    if let Some(n) = &p.name {
        v["name"] = json!(n);
    }
    if let Some(c) = &r.conditioning {
        v["conditioning"] = crate::plantcmd::conditioning_json(c);
    }
    if let Some(st) = d.stability.get(k) {
        if let Some(why) = h2_reason(st, r.h2_norm) {
            v["h2_norm_reason"] = json!(why);
        }
        v["stability"] = json!({
            "abscissa": num_or_null(st.abscissa),
            "margin": num_or_null(st.margin),
            "stable": st.is_stable(),
        });
    }
    v
}

/// The JSON document of one design (schema in docs/user-guide.md, "JSON documents"):
/// `name`, `parameters` and `parameter_units`, `objective` (`cost` = `Σ w_k J_k`, `sqrt_cost`),
/// `points` (one complete block per operating point, [`point_json`]), and for a single
/// operating point that point's `h2_norm`, `rms`, `outputs` and `stability` at the top level
/// too; `gradient` (`∂cost/∂p`, physical units) and `gradient_theta` (`∂cost/∂θ`, the
/// optimizer's variables), and when optimized `iterations`, `evaluations`, `termination`,
/// `converged`, `restarts`, `lifts` (parameters moved off a bound by the driver) and
/// `optimality` ([`optimality_json`]). A non-finite number is `null` with a `*_reason` beside
/// it.
pub fn design_json(problem: &Problem, d: &Design) -> Value {
    let units: Map<String, Value> = d
        .names
        .iter()
        .zip(&d.units)
        .map(|(n, u)| (n.clone(), json!(u)))
        .collect();
    let objective_reason = (!d.cost.is_finite()).then(|| {
        (0..d.reports.len())
            .filter(|&k| problem.points[k].weight > 0.0)
            .find_map(|k| {
                let why = h2_reason(d.stability.get(k)?, d.reports[k].h2_norm)?;
                Some(format!(
                    "at {} m/s: {why}",
                    format_sig(problem.points[k].speed, 6)
                ))
            })
            .unwrap_or_else(|| "the objective is not finite".into())
    });
    let mut objective = json!({
        "definition": if problem.points.len() == 1 {
            "J = ||H_zw||_2^2 (eq. 23)"
        } else {
            "sum over the operating points of weight_k * J_k"
        },
        "cost": num_or_null(d.cost),
        "sqrt_cost": num_or_null(d.cost.sqrt()),
    });
    if let Some(why) = &objective_reason {
        objective["reason"] = json!(why);
    }
    let points: Vec<Value> = (0..d.reports.len())
        .map(|k| point_json(problem, d, k))
        .collect();
    let mut doc = json!({
        "name": d.name,
        "parameters": named(&d.names, &d.values),
        "parameter_units": units,
        "objective": objective,
    });
    if points.len() == 1 {
        for key in [
            "h2_norm",
            "h2_norm_reason",
            "rms",
            "outputs",
            "stability",
            "conditioning",
        ] {
            if let Some(v) = points[0].get(key) {
                doc[key] = v.clone();
            }
        }
    }
    doc["points"] = Value::Array(points);
    match (&d.gradient, &d.gradient_theta) {
        (Some(g), Some(gt)) => {
            doc["gradient"] = named(&d.names, g);
            doc["gradient_theta"] = named(&d.names, gt);
        }
        _ => {
            doc["gradient"] = Value::Null;
            doc["gradient_theta"] = Value::Null;
            doc["gradient_reason"] = json!(objective_reason
                .clone()
                .unwrap_or_else(|| "the objective is not finite".into()));
        }
    }
    if let Some(o) = &d.outcome {
        doc["iterations"] = json!(o.iterations);
        doc["evaluations"] = json!(o.evaluations);
        doc["termination"] = json!(d.termination());
        doc["converged"] = json!(d.converged());
        doc["restarts"] = json!(o.restarts);
        // Whether the start was replaced by the stabilizing-start search (issue 14, item 15).
        doc["start_searched"] = json!(o.start_search.is_some());
        doc["lifts"] = json!(o.lifts);
        if let Some(st) = &o.stationarity {
            doc["optimality"] = optimality_json(&d.names, st);
        }
    }
    if !d.constraints.is_empty() {
        doc["constraints"] = Value::Array(
            d.constraints
                .iter()
                .map(|c| {
                    json!({
                        "output": c.output,
                        "point": c.point,
                        "unit": c.unit,
                        "value": num_or_null(c.value),
                        "limit": num_or_null(c.limit),
                        "active": c.active,
                        "multiplier": if c.multiplier.is_nan() { Value::Null } else { num_or_null(c.multiplier) },
                    })
                })
                .collect(),
        );
    }
    if let Some(c) = &d.constrained {
        doc["constrained"] = json!({
            "termination": format!("{:?}", c.termination),
            "outer_iterations": c.outer_iterations,
            "max_violation": num_or_null(c.max_violation),
            "lagrangian_gradient_inf": num_or_null(c.lagrangian_gradient_inf),
        });
    }
    if !d.active_bounds.is_empty() {
        doc["active_bounds"] = Value::Array(
            d.active_bounds
                .iter()
                .map(|b| {
                    json!({
                        "parameter": b.parameter,
                        "side": b.side,
                        "bound": num_or_null(b.bound),
                        "source": b.source,
                    })
                })
                .collect(),
        );
    }
    doc
}
