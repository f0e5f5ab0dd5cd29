//! The result documents: what a design, an optimization and an optimality test are as JSON
//! (the CLI's `--json` output and the Python package's dictionaries are these). A non-finite
//! number is written as `null` with a `*_reason` field beside it ([`num_or_null`],
//! [`h2_reason`]); the schema is in docs/user-guide.md ("JSON documents").

use crate::study::{Design, Study};
use serde_json::{json, Map, Value};
use structured_h2::{Stability, Termination};
use vehicle_models::format_sig;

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

/// A map `name → value` (non-finite values `null`).
pub fn named(names: &[String], values: &[f64]) -> Value {
    Value::Object(
        names
            .iter()
            .zip(values)
            .map(|(n, v)| (n.clone(), num_or_null(*v)))
            .collect(),
    )
}

/// A map `name → unit` of the parameters.
pub fn units(names: &[String], units: &[String]) -> Value {
    Value::Object(
        names
            .iter()
            .zip(units)
            .map(|(n, u)| (n.clone(), json!(u)))
            .collect(),
    )
}

/// The JSON block of operating point `k` of a design: `speed`, `gr`, `weight`, `cost`,
/// `h2_norm` (and `h2_norm_reason` when it is `null`), `rms`, `outputs`, `stability`.
fn point_json(problem: &Study, d: &Design, k: usize) -> Value {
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
        "speed": p.speed(),
        "gr": p.gr(),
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
        v["conditioning"] = conditioning_json(c);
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
/// `points` (one complete block per operating point), and for a single
/// operating point that point's `h2_norm`, `rms`, `outputs` and `stability` at the top level
/// too; `gradient` (`∂cost/∂p`, physical units) and `gradient_theta` (`∂cost/∂θ`, the
/// optimizer's variables), and when optimized `iterations`, `evaluations`, `termination`,
/// `converged`, `restarts`, `lifts` (parameters moved off a bound by the driver) and
/// `optimality` ([`optimality_json`]). A non-finite number is `null` with a `*_reason` beside
/// it.
pub fn design_json(problem: &Study, d: &Design) -> Value {
    let units = units(&d.names, &d.units);
    let objective_reason = (!d.cost.is_finite()).then(|| {
        (0..d.reports.len())
            .filter(|&k| problem.points[k].weight > 0.0)
            .find_map(|k| {
                let why = h2_reason(d.stability.get(k)?, d.reports[k].h2_norm)?;
                Some(format!(
                    "at {} m/s: {why}",
                    format_sig(problem.points[k].speed(), 6)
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
        // Whether the start was replaced by the stabilizing-start search.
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

/// The `conditioning` block of the JSON documents ([`structured_h2::Conditioning`]):
/// `balanced` and `balancing_span` (the evaluator's state scaling, decided once per plant),
/// `imbalance` (how much balancing reduces the plant's pattern `|A| + |B2| 1 |C2|`),
/// `closed_loop_imbalance`, `lyapunov_condition`, `relative_error_estimate` (at the reported
/// point; `null` when infinite) and `reliable` (estimate ≤ `Conditioning::RELIABLE_ESTIMATE` = 1e-4).
pub fn conditioning_json(c: &structured_h2::Conditioning) -> Value {
    let num = num_or_null;
    json!({
        "balanced": c.scaling.applied,
        "balancing_span": num(c.scaling.span),
        "imbalance": num(c.scaling.imbalance),
        "closed_loop_imbalance": num(c.closed_loop_imbalance),
        "lyapunov_condition": num(c.lyapunov_condition),
        "relative_error_estimate": num(c.relative_error_estimate),
        "reliable": c.is_reliable(),
    })
}
