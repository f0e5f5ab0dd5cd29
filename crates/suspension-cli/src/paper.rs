//! The main job: the paper's section 4 example (Table 2 car, 30 m/s, class B road) with the
//! optimal passive and the optimal static-output-feedback active suspension, printed beside
//! Table 3 and eq. (39).

use crate::config::{self, StructureKind};
use crate::problem::{Design, Problem};
use anyhow::Result;
use serde_json::{json, Map, Value};
use std::fmt::Write;

/// Table 3 of the paper: `(key, label, unit, active, passive, nominal)`.
pub const TABLE3: [(&str, &str, &str, f64, f64, f64); 9] = [
    ("h2_norm", "Total H2 norm", "-", 5.853, 6.652, 7.142),
    (
        "seat_acceleration",
        "RMS acceleration (ISO-weighted)",
        "m/s^2",
        0.1976,
        0.2275,
        0.2296,
    ),
    (
        "travel_front",
        "RMS suspension travel, front ave.",
        "mm",
        4.781,
        5.083,
        6.542,
    ),
    (
        "travel_rear",
        "RMS suspension travel, rear ave.",
        "mm",
        3.308,
        3.837,
        5.186,
    ),
    (
        "contact_force_front",
        "RMS norm. contact force, front ave.",
        "%",
        8.764,
        8.827,
        9.565,
    ),
    (
        "contact_force_rear",
        "RMS norm. contact force, rear ave.",
        "%",
        8.708,
        11.342,
        12.075,
    ),
    ("heave", "RMS heave velocity", "cm/s", 2.282, 3.078, 3.693),
    ("pitch", "RMS pitch rate", "1e-2 rad/s", 0.450, 1.002, 0.789),
    ("roll", "RMS roll rate", "1e-2 rad/s", 3.683, 4.468, 5.195),
];

/// Eq. (39): the optimal passive parameters at 30 m/s, `(name, value, unit)`.
pub const EQ39: [(&str, f64, &str); 4] = [
    ("kf", 17358.0, "N/m"),
    ("cf", 2380.0, "N s/m"),
    ("kr", 19181.0, "N/m"),
    ("cr", 2429.0, "N s/m"),
];

/// The three designs of Table 3.
pub struct PaperRun {
    /// The passive problem.
    pub passive_problem: Problem,
    /// The active problem.
    pub active_problem: Problem,
    /// Nominal passive (Table 2).
    pub nominal: Design,
    /// Optimal passive.
    pub passive: Design,
    /// Optimal active (full 4x8 static output feedback).
    pub active: Design,
}

/// Runs the paper's example.
pub fn run() -> Result<PaperRun> {
    run_with_observer(&mut |_| {})
}

/// [`run`], calling `observer` at every accepted iterate of both optimizations (progress).
pub fn run_with_observer(
    observer: &mut dyn FnMut(&structured_h2::IterationInfo),
) -> Result<PaperRun> {
    let loaded = config::parse("", "<built-in paper problem>")?;
    let passive_problem = Problem::from_config(&loaded)?;
    let nominal = passive_problem.evaluate("nominal passive", &passive_problem.theta0)?;
    let passive = passive_problem.optimize("optimal passive", &passive_problem.theta0, observer)?;
    let mut active_cfg = loaded.clone();
    active_cfg.config.structure.kind = StructureKind::ActiveSof;
    let rows: Vec<Vec<f64>> = (0..passive.gain.nrows())
        .map(|i| passive.gain.row(i).iter().copied().collect())
        .collect();
    active_cfg.config.start.gain = Some(rows);
    let active_problem = Problem::from_config(&active_cfg)?;
    let active = active_problem.optimize("optimal active", &active_problem.theta0, observer)?;
    Ok(PaperRun {
        passive_problem,
        active_problem,
        nominal,
        passive,
        active,
    })
}

fn rel(ours: f64, paper: f64) -> f64 {
    100.0 * (ours - paper) / paper
}

/// The report printed by `suspension` / `suspension paper`.
pub fn render(run: &PaperRun) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Zuo & Nayfeh (2003), section 4: 8-DOF full car of Table 2 at V = 30 m/s on a class B road"
    );
    let _ = writeln!(s, "(Gr = 16e-7 m^2/(cycle/m), cutoff 0.005 cycle/m, [4/4] Pade wheelbase delay, ISO filter of eq. 13,");
    let _ = writeln!(
        s,
        " paper weights; 28 states, y = 8 deflections and rates, z = 12 weighted outputs)"
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "Table 3. Performance: this implementation (ours) beside the paper, relative difference in %");
    let _ = writeln!(
        s,
        "{:<37} {:<11}| {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7}",
        "", "", "active", "", "", "passive", "", "", "nominal", "", ""
    );
    let _ = writeln!(
        s,
        "{:<37} {:<11}| {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7}",
        "row", "unit", "ours", "paper", "diff%", "ours", "paper", "diff%", "ours", "paper", "diff%"
    );
    let _ = writeln!(s, "{}", "-".repeat(37 + 1 + 11 + 3 * 28));
    for (key, label, unit, pa, pp, pn) in TABLE3 {
        let a = run.active.reports[0].row(key).unwrap_or(f64::NAN);
        let p = run.passive.reports[0].row(key).unwrap_or(f64::NAN);
        let n = run.nominal.reports[0].row(key).unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "{:<37} {:<11}| {:>8.4} {:>8.4} {:>+7.2} | {:>8.4} {:>8.4} {:>+7.2} | {:>8.4} {:>8.4} {:>+7.2}",
            label, unit, a, pa, rel(a, pa), p, pp, rel(p, pp), n, pn, rel(n, pn)
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Eq. (39). Optimal passive parameters at 30 m/s (per wheel, left = right)"
    );
    let _ = writeln!(
        s,
        "{:<6} {:>12} {:>12} {:>8}  unit",
        "", "ours", "paper", "diff%"
    );
    for (name, paper, unit) in EQ39 {
        let i = run.passive.names.iter().position(|n| n == name);
        let ours = i.map_or(f64::NAN, |i| run.passive.values[i]);
        let _ = writeln!(
            s,
            "{:<6} {:>12.1} {:>12.1} {:>+8.3}  {}",
            name,
            ours,
            paper,
            rel(ours, paper),
            unit
        );
    }
    let _ = writeln!(s);
    for d in [&run.passive, &run.active] {
        if let Some(o) = &d.outcome {
            let _ = writeln!(
                s,
                "{}: {:?}, {} iterations, {} evaluations, max |dJ/dθ| = {:.2e}",
                d.name,
                o.termination,
                o.iterations,
                o.evaluations,
                o.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()))
            );
        }
    }
    let h2p = run.passive.reports[0].h2_norm;
    let h2a = run.active.reports[0].h2_norm;
    let _ = writeln!(
        s,
        "The active static output feedback lowers the H2 norm by {:.1} % against the optimal passive design (paper: 12.0 % by its Table 3, \"approximately 10 %\" in its text).",
        100.0 * (h2p - h2a) / h2p
    );
    s
}

/// The JSON document of `suspension paper --json`.
pub fn to_json(run: &PaperRun) -> Value {
    let mut designs = Map::new();
    for (key, d, p) in [
        ("optimal_active", &run.active, &run.active_problem),
        ("optimal_passive", &run.passive, &run.passive_problem),
        ("nominal_passive", &run.nominal, &run.passive_problem),
    ] {
        designs.insert(key.into(), crate::report::design_json(p, d));
    }
    let mut paper_rows = Map::new();
    for (col, idx) in [
        ("optimal_active", 0),
        ("optimal_passive", 1),
        ("nominal_passive", 2),
    ] {
        let m: Map<String, Value> = TABLE3
            .iter()
            .map(|r| (r.0.to_string(), json!([r.3, r.4, r.5][idx])))
            .collect();
        paper_rows.insert(col.into(), Value::Object(m));
    }
    let eq39: Map<String, Value> = EQ39
        .iter()
        .map(|(n, v, _)| (n.to_string(), json!(v)))
        .collect();
    json!({
        "problem": "Zuo & Nayfeh (2003) section 4: Table 2 full car, 30 m/s, class B",
        "designs": designs,
        "paper": { "table3": paper_rows, "eq39": eq39 },
    })
}
