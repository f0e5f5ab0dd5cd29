//! The libraries used as a user's program would: the paper's plant built from a preset, a
//! passive structure optimized with `structured-h2`, and a user-defined gain structure plugged
//! into the same optimizer.

use lti_core::nalgebra::DMatrix;
use structured_h2::{Evaluator, GainStructure, Settings};
use test_support::paper::{self, Column, EQ39, TABLE2_NOMINAL};
use vehicle_models::{build_plant, passive_structure_default, preset, report, PlantSpec, Symmetry};

#[test]
fn library_path_reproduces_eq39() {
    let car = preset("full-car-8dof").unwrap();
    let plant = build_plant(&car, &PlantSpec::default()).unwrap();
    let ps = passive_structure_default(&plant.vehicle, Symmetry::LeftRight).unwrap();
    let mut ev = Evaluator::new(&plant.plant, &ps.structure).unwrap();
    let theta0 = ps.nominal_theta().unwrap();
    let out = structured_h2::optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert!(out.termination.is_converged());
    for (v, p) in out.values(&ps.structure).iter().zip(paper::values(&EQ39)) {
        assert!(((v - p) / p).abs() < 2e-3, "{v} vs {p}");
    }
    let r = report(&plant, &out.gain(&ps.structure).unwrap()).unwrap();
    let h2 = paper::table3("h2_norm").value(Column::Passive);
    assert!((r.h2_norm - h2).abs() / h2 < 1e-3);
}

/// A user's own structure: front and rear share one damping ratio-like coupling, `c = a·k`
/// for each axle (2 parameters: k_f, k_r, and one shared `a`) — not expressible as a sum of
/// fixed patterns, so it implements the trait directly.
struct ProportionalDamping;

impl GainStructure for ProportionalDamping {
    fn n_params(&self) -> usize {
        3
    }
    fn shape(&self) -> (usize, usize) {
        (4, 8)
    }
    fn param_name(&self, i: usize) -> String {
        ["kf", "kr", "a"][i].into()
    }
    fn gain_into(&self, t: &[f64], f: &mut DMatrix<f64>) {
        f.fill(0.0);
        for (i, k) in [t[0], t[0], t[1], t[1]].into_iter().enumerate() {
            f[(i, 2 * i)] = k;
            f[(i, 2 * i + 1)] = t[2] * k;
        }
    }
    fn pullback(&self, t: &[f64], g: &DMatrix<f64>, grad: &mut [f64]) {
        grad.fill(0.0);
        for i in 0..4 {
            let k = if i < 2 { 0 } else { 1 };
            grad[k] += g[(i, 2 * i)] + t[2] * g[(i, 2 * i + 1)];
            grad[2] += t[k] * g[(i, 2 * i + 1)];
        }
    }
}

#[test]
fn user_defined_structure_plugs_into_the_optimizer() {
    let car = preset("full-car-8dof").unwrap();
    let plant = build_plant(&car, &PlantSpec::default()).unwrap();
    let s = ProportionalDamping;
    let mut ev = Evaluator::new(&plant.plant, &s).unwrap();
    // Table 2's nominal springs (kf, kr) and a = 0.07 s.
    let theta0 = [TABLE2_NOMINAL[0].value, TABLE2_NOMINAL[2].value, 0.07];
    // Gradient against central differences.
    let mut g = [0.0; 3];
    ev.cost_and_gradient(&theta0, &mut g).unwrap();
    for i in 0..3 {
        let h = 1e-6 * theta0[i].abs();
        let (mut tp, mut tm) = (theta0, theta0);
        tp[i] += h;
        tm[i] -= h;
        let fd = (ev.cost(&tp).unwrap() - ev.cost(&tm).unwrap()) / (2.0 * h);
        assert!(
            (fd - g[i]).abs()
                <= 1e-5
                    * g[i]
                        .abs()
                        .max(1e-3 * g.iter().fold(0.0f64, |m, v| m.max(v.abs()))),
            "{i}: {fd} vs {}",
            g[i]
        );
    }
    let out = structured_h2::optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    // A restricted family: better than its start, not better than the free passive optimum.
    let j0 = ev.cost(&theta0).unwrap();
    assert!(out.cost < j0);
    let passive = paper::table3("h2_norm").value(Column::Passive);
    assert!(out.h2_norm >= passive * (1.0 - 1e-3));
}

/// One cost route: vehicle-models, the study crate and the CLI compute no Gramian, H2 norm or Schur form of
/// their own; every cost, RMS value and covariance comes from `structured_h2::Evaluator`
/// (frequency responses and time runs may still close the loop with `close_static`).
#[test]
fn no_cost_route_outside_the_evaluator() {
    fn sources(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                sources(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let root = crate::root();
    let mut files = Vec::new();
    for dir in [
        "crates/vehicle-models/src",
        "crates/suspension-study/src",
        "crates/suspension-cli/src",
    ] {
        sources(&root.join(dir), &mut files);
    }
    assert!(files.len() > 10, "{files:?}");
    let forbidden = [
        "solve_lyapunov",
        "h2_norm(",
        "h2_norm_squared",
        "RealSchur",
        "lti_core::controllability_gramian",
        "lti_core::observability_gramian",
        "output_covariance",
    ];
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in forbidden {
                assert!(
                    !code.contains(word),
                    "{}:{}: `{word}` outside the evaluator: {line}",
                    f.display(),
                    i + 1
                );
            }
        }
    }
}
