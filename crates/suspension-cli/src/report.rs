//! Tables for the terminal and JSON documents for scripts.

use crate::problem::{Design, Problem};
use serde_json::{json, Map, Value};
use std::fmt::Write;

fn fmt_num(v: f64) -> String {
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

/// The readable table of one design: parameters, H2 norm, Table-3 rows and per-output RMS.
pub fn design_table(problem: &Problem, d: &Design, start: Option<&[f64]>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Design: {}", d.name);
    if let Some(o) = &d.outcome {
        let _ = writeln!(
            s,
            "Optimizer: {:?} after {} iterations, {} evaluations ({} gradients), max |dJ/dθ| = {:.3e}",
            o.termination,
            o.iterations,
            o.evaluations,
            o.gradient_evaluations,
            o.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()))
        );
    }
    let _ = writeln!(s);
    if d.names.len() <= 24 {
        let _ = writeln!(
            s,
            "{:<12} {:>14} {:>14}  unit",
            "parameter", "start", "value"
        );
        for (i, n) in d.names.iter().enumerate() {
            let st = start.map_or("-".to_string(), |t| fmt_num(t[i]));
            let _ = writeln!(
                s,
                "{:<12} {:>14} {:>14}  {}",
                n,
                st,
                fmt_num(d.values[i]),
                d.units[i]
            );
        }
    } else {
        let _ = writeln!(s, "Gain F ({}x{}):", d.gain.nrows(), d.gain.ncols());
        for i in 0..d.gain.nrows() {
            let row: Vec<String> = (0..d.gain.ncols())
                .map(|j| format!("{:>10.1}", d.gain[(i, j)]))
                .collect();
            let _ = writeln!(s, "  {}", row.join(" "));
        }
    }
    constraints_table(&mut s, problem, d);
    for (p, r) in problem.points.iter().zip(&d.reports) {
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
                format!(", weight {}", p.weight)
            } else {
                String::new()
            }
        );
        let _ = writeln!(s, "{:<34} {:>12}  unit", "row", "value");
        for row in &r.rows {
            let _ = writeln!(
                s,
                "{:<34} {:>12}  {}",
                row.label,
                fmt_num(row.value),
                row.unit
            );
        }
        let _ = writeln!(s, "{:<34} {:>12}  unit (SI)", "output RMS", "value");
        for o in &r.outputs {
            let _ = writeln!(s, "{:<34} {:>12}  {}", o.name, fmt_num(o.rms), o.unit);
        }
    }
    if problem.points.len() > 1 {
        let _ = writeln!(s, "\nWeighted objective sum w_k J_k = {}", fmt_num(d.cost));
    }
    s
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

fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        json!(v.to_string())
    }
}

/// The JSON document of one design (stable keys: `h2_norm`, `parameters`, `rms`,
/// `iterations`, `termination`, `converged`, `restarts`, plus `outputs`, `gradient`,
/// `points`).
pub fn design_json(problem: &Problem, d: &Design) -> Value {
    let params: Map<String, Value> = d
        .names
        .iter()
        .zip(&d.values)
        .map(|(n, v)| (n.clone(), num(*v)))
        .collect();
    let point_json = |i: usize| {
        let r = &d.reports[i];
        let rms: Map<String, Value> = r
            .rows
            .iter()
            .filter(|x| x.key != "h2_norm")
            .map(|x| (x.key.clone(), num(x.value)))
            .collect();
        let outputs: Map<String, Value> = r
            .outputs
            .iter()
            .map(|o| (o.name.clone(), num(o.rms)))
            .collect();
        let mut pj = json!({
            "speed": problem.points[i].speed,
            "gr": problem.points[i].gr,
            "weight": problem.points[i].weight,
            "h2_norm": num(r.h2_norm),
            "rms": rms,
            "outputs": outputs,
        });
        if let Some(n) = &problem.points[i].name {
            pj["name"] = json!(n);
        }
        pj
    };
    let first = point_json(0);
    let mut doc = json!({
        "name": d.name,
        "h2_norm": if problem.points.len() == 1 { num(d.reports[0].h2_norm) } else { num(d.cost.sqrt()) },
        "objective": num(d.cost),
        "parameters": params,
        "rms": first["rms"].clone(),
        "outputs": first["outputs"].clone(),
    });
    if problem.points.len() > 1 {
        doc["points"] = Value::Array((0..d.reports.len()).map(point_json).collect());
    }
    if let Some(o) = &d.outcome {
        doc["iterations"] = json!(o.iterations);
        doc["evaluations"] = json!(o.evaluations);
        doc["termination"] = json!(d.termination());
        doc["converged"] = json!(d.converged());
        doc["restarts"] = json!(o.restarts);
        let g: Map<String, Value> = d
            .names
            .iter()
            .zip(&o.gradient)
            .map(|(n, v)| (n.clone(), num(*v)))
            .collect();
        doc["gradient"] = Value::Object(g);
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
                        "value": num(c.value),
                        "limit": num(c.limit),
                        "active": c.active,
                        "multiplier": if c.multiplier.is_nan() { Value::Null } else { num(c.multiplier) },
                    })
                })
                .collect(),
        );
    }
    if let Some(c) = &d.constrained {
        doc["constrained"] = json!({
            "termination": format!("{:?}", c.termination),
            "outer_iterations": c.outer_iterations,
            "max_violation": num(c.max_violation),
            "lagrangian_gradient_inf": num(c.lagrangian_gradient_inf),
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
                        "bound": num(b.bound),
                        "source": b.source,
                    })
                })
                .collect(),
        );
    }
    doc
}
