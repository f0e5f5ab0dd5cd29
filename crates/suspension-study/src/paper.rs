//! The main job: the paper's section 4 example (Table 2 car, 30 m/s, class B road) with the
//! optimal passive and the optimal static-output-feedback active suspension, printed beside
//! Table 3 and eq. (39).

use crate::config::{self, StructureKind};
use crate::error::Result;
use crate::study::{Design, Study};
use serde_json::{json, Map, Value};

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
    pub passive_problem: Study,
    /// The active problem.
    pub active_problem: Study,
    /// Nominal passive (Table 2).
    pub nominal: Design,
    /// Optimal passive.
    pub passive: Design,
    /// Optimal active (full 4x8 static output feedback).
    pub active: Design,
}

/// Runs the paper's example.
pub fn run() -> Result<PaperRun> {
    run_with_observer(&mut crate::Silent)
}

/// [`run`], reporting both optimizations to `observer`.
pub fn run_with_observer(observer: &mut dyn crate::Observer) -> Result<PaperRun> {
    let loaded = config::parse("", "<built-in paper problem>")?;
    let passive_problem = Study::from_config(&loaded)?;
    let nominal = passive_problem.evaluate("nominal passive", &passive_problem.theta0)?;
    let passive = passive_problem.optimize("optimal passive", &passive_problem.theta0, observer)?;
    let mut active_cfg = loaded.clone();
    active_cfg.config.structure.kind = StructureKind::ActiveSof;
    let rows: Vec<Vec<f64>> = (0..passive.gain.nrows())
        .map(|i| passive.gain.row(i).iter().copied().collect())
        .collect();
    active_cfg.config.start.gain = Some(rows);
    let active_problem = Study::from_config(&active_cfg)?;
    let active = active_problem.optimize("optimal active", &active_problem.theta0, observer)?;
    Ok(PaperRun {
        passive_problem,
        active_problem,
        nominal,
        passive,
        active,
    })
}

/// The JSON document of `suspension paper --json`.
pub fn to_json(run: &PaperRun) -> Value {
    let mut designs = Map::new();
    for (key, d, p) in [
        ("optimal_active", &run.active, &run.active_problem),
        ("optimal_passive", &run.passive, &run.passive_problem),
        ("nominal_passive", &run.nominal, &run.passive_problem),
    ] {
        designs.insert(key.into(), crate::document::design_json(p, d));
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
