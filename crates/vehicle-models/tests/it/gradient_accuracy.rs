//! The analytic gradient (eqs. 25-31) against central finite differences across the operating
//! range of the full car (Table 2): speeds 5..40 m/s and Padé orders 1..=8, at the nominal and at
//! a perturbed design, for the passive structure (tied per axle, `θ²` transform) and for the
//! active 4x8 static output feedback.
//!
//! Finite differences: `(J(θ + h e_i) − J(θ − h e_i)) / 2h` with `h_i = 1e-4 · s_i`, `s_i` the
//! typical size of `θ_i` (`|θ_i|`, or the column scale of the gain for a zero entry). The
//! truncation error is `O(h²)` relative (~1e-8) and the round-off `ε J / h` — both far below
//! the asserted bound `1e-5 · ‖∂J/∂θ‖∞` (and `1e-5` relative per component for every component
//! above 1 % of the largest).

use nalgebra::DMatrix;
use structured_h2::{Evaluator, FullStaticOutputFeedback, GainStructure};
use vehicle_models::{
    build_plant, passive_structure_default, preset, PlantSpec, RoadSpec, Symmetry, VehiclePlant,
};

fn plant(speed: f64, pade: usize) -> VehiclePlant {
    let car = preset("full-car-8dof").unwrap();
    let spec = PlantSpec {
        road: RoadSpec {
            speed,
            pade_order: pade,
            ..RoadSpec::paper()
        },
        ..PlantSpec::default()
    };
    build_plant(&car, &spec).unwrap()
}

/// Worst errors `(normwise, componentwise)` of the analytic gradient against central
/// differences with steps `h_i = 1e-4 · scale_i`.
fn check(ev: &mut Evaluator<'_>, theta: &[f64], scale: &[f64], what: &str) -> (f64, f64) {
    let n = theta.len();
    let mut g = vec![0.0; n];
    let j = ev.cost_and_gradient(theta, &mut g).unwrap();
    assert!(j.is_finite() && j > 0.0, "{what}: J = {j}");
    let mut fd = vec![0.0; n];
    for i in 0..n {
        let h = 1e-4 * scale[i];
        let mut t = theta.to_vec();
        t[i] = theta[i] + h;
        let jp = ev.cost(&t).unwrap();
        t[i] = theta[i] - h;
        let jm = ev.cost(&t).unwrap();
        assert!(
            jp.is_finite() && jm.is_finite(),
            "{what}: θ ± h destabilizes"
        );
        fd[i] = (jp - jm) / (2.0 * h);
    }
    let gmax = fd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let norm_err = g
        .iter()
        .zip(&fd)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / gmax;
    let comp_err = g
        .iter()
        .zip(&fd)
        .filter(|(_, b)| b.abs() >= 1e-2 * gmax)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / b.abs()));
    assert!(
        norm_err <= 1e-5 && comp_err <= 1e-5,
        "{what}: gradient error normwise {norm_err:e}, componentwise {comp_err:e}\n analytic {g:?}\n fd {fd:?}"
    );
    (norm_err, comp_err)
}

fn passive_cases(p: &VehiclePlant, what: &str) -> f64 {
    let ps = passive_structure_default(&p.vehicle, Symmetry::LeftRight).unwrap();
    let mut ev = Evaluator::new(&p.plant, &ps.structure).unwrap();
    let nominal = ps.structure.theta_from_values(&ps.nominal_values).unwrap();
    // A perturbed design: stiffnesses and dampings off by −35 %..+60 %.
    let factors = [1.6, 0.65, 0.8, 1.45];
    let perturbed: Vec<f64> = ps
        .nominal_values
        .iter()
        .zip(factors)
        .map(|(v, f)| v * f)
        .collect();
    let perturbed = ps.structure.theta_from_values(&perturbed).unwrap();
    let mut worst = 0.0f64;
    for (name, theta) in [("nominal", nominal), ("perturbed", perturbed)] {
        let scale: Vec<f64> = theta.iter().map(|t| t.abs()).collect();
        let (e1, e2) = check(&mut ev, &theta, &scale, &format!("{what}, {name}"));
        worst = worst.max(e1).max(e2);
    }
    worst
}

#[test]
fn passive_gradient_across_speeds() {
    for v in [5.0, 10.0, 20.0, 30.0, 40.0] {
        let worst = passive_cases(&plant(v, 4), &format!("V = {v} m/s"));
        println!("V = {v:>4} m/s, Padé 4: worst relative gradient error {worst:.2e}");
    }
}

#[test]
fn passive_gradient_across_pade_orders() {
    for n in 1..=8 {
        let p = plant(30.0, n);
        assert_eq!(p.plant.n_states(), 20 + 2 * n);
        let worst = passive_cases(&p, &format!("Padé {n}"));
        println!("Padé {n}, V = 30 m/s: worst relative gradient error {worst:.2e}");
    }
}

#[test]
fn active_sof_gradient_at_30() {
    let p = plant(30.0, 4);
    let s = FullStaticOutputFeedback::new(4, 8);
    assert_eq!(s.shape(), (p.plant.n_controls(), p.plant.n_measurements()));
    let mut ev = Evaluator::new(&p.plant, &s).unwrap();
    let f0 = p.vehicle.nominal_gain();
    let col_scale: Vec<f64> = (0..8).map(|j| f0.column(j).amax()).collect();
    // Nominal (block-diagonal) gain and one with every off-diagonal entry set to ±5 % of its
    // column's scale (deterministic pattern), which keeps the loop stable.
    let mut f1 = f0.clone();
    for i in 0..4 {
        for j in 0..8 {
            let sign = if (3 * i + j) % 2 == 0 { 1.0 } else { -1.0 };
            f1[(i, j)] += sign * 0.05 * col_scale[j] * (1.0 + 0.1 * (i + j) as f64);
        }
    }
    let scale: Vec<f64> = (0..4).flat_map(|_| col_scale.iter().copied()).collect();
    for (name, f) in [("nominal", &f0), ("perturbed", &f1)] {
        let theta = s.theta_from_gain(f).unwrap();
        let (e1, e2) = check(&mut ev, &theta, &scale, &format!("active 4x8, {name}"));
        println!("active 4x8 {name}: errors {e1:.2e} (normwise), {e2:.2e} (componentwise)");
    }
    let _: &DMatrix<f64> = &f0;
}

/// With a weight `ρ` on the channel forces (`D12 ≠ 0`), the passive and the active gradients
/// still match central differences.
#[test]
fn gradient_with_a_force_weight() {
    let car = preset("full-car-8dof").unwrap();
    let spec = PlantSpec {
        weights: vehicle_models::CostWeights {
            actuator_force: 2e-3,
            ..vehicle_models::CostWeights::paper()
        },
        ..PlantSpec::default()
    };
    let p = build_plant(&car, &spec).unwrap();
    assert!(p.plant.d12.amax() > 0.0);
    let worst = passive_cases(&p, "ρ = 2e-3");
    println!("ρ = 2e-3, passive: worst relative gradient error {worst:.2e}");
    let s = FullStaticOutputFeedback::new(4, 8);
    let mut ev = Evaluator::new(&p.plant, &s).unwrap();
    let f0 = p.vehicle.nominal_gain();
    let col_scale: Vec<f64> = (0..8).map(|j| f0.column(j).amax()).collect();
    let mut f1 = f0.clone();
    for i in 0..4 {
        for j in 0..8 {
            let sign = if (i + 2 * j) % 3 == 0 { 1.0 } else { -1.0 };
            f1[(i, j)] += sign * 0.04 * col_scale[j];
        }
    }
    let scale: Vec<f64> = (0..4).flat_map(|_| col_scale.iter().copied()).collect();
    let theta = s.theta_from_gain(&f1).unwrap();
    let (e1, e2) = check(&mut ev, &theta, &scale, "ρ = 2e-3, active 4x8");
    println!("ρ = 2e-3, active 4x8: errors {e1:.2e} (normwise), {e2:.2e} (componentwise)");
}

/// The evaluator factors `Ac` without balancing; `lti_core::h2_norm_squared` balances. On the
/// full car (entries spanning ~1e-3..1e5) both must agree to ~1e-10 across the operating range,
/// i.e. the unbalanced factorization loses nothing measurable on this plant.
#[test]
fn evaluator_agrees_with_balanced_h2_across_the_range() {
    let mut worst = 0.0f64;
    for (v, n) in [
        (5.0, 4),
        (10.0, 4),
        (20.0, 4),
        (30.0, 1),
        (30.0, 4),
        (30.0, 8),
        (40.0, 4),
    ] {
        let p = plant(v, n);
        let ps = passive_structure_default(&p.vehicle, Symmetry::LeftRight).unwrap();
        let theta = ps.structure.theta_from_values(&ps.nominal_values).unwrap();
        let mut ev = Evaluator::new(&p.plant, &ps.structure).unwrap();
        let j = ev.cost(&theta).unwrap();
        let cl = p
            .plant
            .close_static(&ps.structure.gain(&theta).unwrap())
            .unwrap();
        let jb = lti_core::h2_norm_squared(&cl).unwrap();
        let rel = (j - jb).abs() / jb;
        worst = worst.max(rel);
        assert!(
            rel < 1e-10,
            "V = {v}, Padé {n}: evaluator {j} vs balanced {jb} ({rel:e})"
        );
    }
    println!("evaluator (unbalanced) vs balanced H2²: worst relative difference {worst:.2e}");
}
