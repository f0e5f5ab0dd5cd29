//! The bounds run as data for front ends: the JSON document and the ladder and front tables.

use super::{mean_force, BoundsRun, FrontPoint, Ladder, RungKind};
use nalgebra::DMatrix;
use serde_json::{json, Value};

fn matrix_json(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!(m.row(i).iter().copied().collect::<Vec<f64>>()))
            .collect(),
    )
}

fn num_json(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The JSON document of a bounds run (`suspension bounds --json`, Python's `bounds`).
pub fn to_json(run: &BoundsRun) -> Value {
    let l = &run.ladder;
    let rungs: Vec<Value> = l
        .rungs
        .iter()
        .map(|r| {
            let rows: serde_json::Map<String, Value> = r
                .report
                .rows
                .iter()
                .map(|row| (row.key.clone(), num_json(row.value)))
                .collect();
            let forces: serde_json::Map<String, Value> = l
                .channels
                .iter()
                .zip(&r.force_rms)
                .map(|(c, f)| (c.clone(), num_json(*f)))
                .collect();
            let mut v = json!({
                "key": r.kind.key(),
                "label": r.kind.label(),
                "cost": num_json(r.report.cost),
                "h2_norm": num_json(r.report.h2_norm),
                "performance_h2": num_json(r.performance_h2),
                "effort_cost": num_json(r.effort_cost),
                "force_rms": forces,
                "rows": rows,
                "converged": r.converged,
                "termination": r.termination,
            });
            if let Some(d) = &r.design {
                let params: serde_json::Map<String, Value> = d
                    .names
                    .iter()
                    .zip(&d.values)
                    .map(|(n, v)| (n.clone(), num_json(*v)))
                    .collect();
                v["parameters"] = Value::Object(params);
                v["gain"] = matrix_json(&d.gain);
            } else if r.kind == RungKind::FullState {
                v["gain"] = matrix_json(&r.gain);
            }
            if let Some(k) = &r.controller {
                v["controller"] = json!({
                    "order": k.n_states(),
                    "a": matrix_json(k.a()),
                    "b": matrix_json(k.b()),
                    "c": matrix_json(k.c()),
                    "d": matrix_json(k.d()),
                });
            }
            if let Some(c) = r.synthesis_cost {
                v["synthesis_cost"] = num_json(c);
            }
            if !r.riccati_residuals.is_empty() {
                v["riccati_residuals"] = json!(r.riccati_residuals);
            }
            v
        })
        .collect();
    json!({
        "speed": l.speed,
        "effort_weight": l.spec.effort_weight,
        "effort_weight_source": l.spec.effort_weight_source,
        "noise": l.spec.noise,
        "channels": l.channels,
        "rungs": rungs,
        "orderings": l.orderings,
        "gap_closed": num_json(l.gap_closed),
        "front": run.front,
    })
}

/// The ladder as a table: header and one row per rung (`rung`, `J`, `h2_norm`,
/// `performance_h2`, `force_rms` over the channels, then the Table 3 rows by key).
pub fn ladder_table(l: &Ladder) -> (Vec<String>, Vec<(String, Vec<f64>)>) {
    let mut header: Vec<String> = ["rung", "cost", "h2_norm", "performance_h2", "force_rms"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let keys: Vec<String> = l
        .rungs
        .first()
        .map(|r| r.report.rows.iter().map(|row| row.key.clone()).collect())
        .unwrap_or_default();
    header.extend(keys.iter().filter(|k| *k != "h2_norm").cloned());
    let rows = l
        .rungs
        .iter()
        .map(|r| {
            let mut v = vec![
                r.report.cost,
                r.report.h2_norm,
                r.performance_h2,
                mean_force(&r.force_rms),
            ];
            v.extend(
                keys.iter()
                    .filter(|k| *k != "h2_norm")
                    .map(|k| r.report.row(k).unwrap_or(f64::NAN)),
            );
            (r.kind.key().to_string(), v)
        })
        .collect();
    (header, rows)
}

/// The effort front as a table: header and rows (`effort_weight`, then the structured and
/// full-state cost, performance and RMS force).
pub fn front_table(front: &[FrontPoint]) -> (Vec<String>, Vec<Vec<f64>>) {
    let header = [
        "effort_weight",
        "structured_cost",
        "structured_h2",
        "structured_force_rms",
        "structured_converged",
        "full_state_cost",
        "full_state_h2",
        "full_state_force_rms",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let rows = front
        .iter()
        .map(|p| {
            vec![
                p.effort_weight,
                p.structured_cost,
                p.structured_h2,
                p.structured_force_rms,
                if p.structured_converged { 1.0 } else { 0.0 },
                p.full_state_cost,
                p.full_state_h2,
                p.full_state_force_rms,
            ]
        })
        .collect();
    (header, rows)
}
