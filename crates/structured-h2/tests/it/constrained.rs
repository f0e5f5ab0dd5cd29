//! Hard RMS constraints (`structured_h2::constrained`): variance gradients against finite
//! differences, a quarter car whose travel limit binds (the constrained optimum on the limit,
//! KKT conditions, and a brute-force `(k, c)` grid with every RMS value computed independently
//! by `lti_core::h2_norm`), and an infeasible pair of limits.

use crate::common::*;
use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::{GeneralizedPlant, StateSpace};
use proptest::prelude::*;
use structured_h2::{
    active_bounds, optimize, optimize_constrained, BoundSide, ConstrainedProblem,
    ConstrainedSettings, ConstrainedTermination, Evaluator, GainStructure, LinearStructure,
    MultiModel, RmsConstraint, Settings, Transform,
};

fn check_output_gradients(seed: u64, d21: bool) {
    let mut r = rng(seed);
    let dims = random_dims(&mut r, 16);
    let mut plant = random_plant(&mut r, dims, d21);
    let (s, theta) = random_structure(&mut r, dims.nu, dims.ny, &[0, 1, 2, 4]);
    make_stabilizing(&mut plant, &gain(&s, &theta));
    let q = 1 + (seed % 3) as usize;
    let cp = randn(&mut r, q, dims.n);
    // With D21 ≠ 0 a Dp row would feed white noise through (infinite variance).
    let dp = if d21 {
        DMatrix::zeros(q, dims.nu)
    } else {
        randn(&mut r, q, dims.nu)
    };
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let (v, grads) = ev
        .output_variances_and_gradients(&theta, &cp, &dp)
        .unwrap()
        .expect("stable");
    // The variances are the squares of the existing dense route's RMS values.
    let rms = ev.output_rms(&theta, &cp, &dp).unwrap();
    for i in 0..q {
        assert!(
            (v[i] - rms[i] * rms[i]).abs() <= 1e-10 * v[i].max(1e-300),
            "seed {seed}: variance {i}: {} vs RMS² {}",
            v[i],
            rms[i] * rms[i]
        );
        let (fd, hs) = fd_gradient(|t| ev.output_variances(t, &cp, &dp).unwrap()[i], &theta);
        let gi: Vec<f64> = grads.row(i).iter().copied().collect();
        assert_gradient_close(&gi, &fd, &hs, v[i], &format!("seed {seed}, output {i}"));
    }
    // A nonnegative combination from one adjoint solve equals the combination of the rows.
    let w: Vec<f64> = (0..q).map(|i| 0.5 + i as f64).collect();
    let mut gw = vec![0.0; theta.len()];
    let vw = ev
        .weighted_output_variance_gradient(&theta, &cp, &dp, &w, &mut gw)
        .unwrap();
    assert_eq!(vw, v);
    let gmax = grads.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for k in 0..theta.len() {
        let expect: f64 = (0..q).map(|i| w[i] * grads[(i, k)]).sum();
        assert!(
            (gw[k] - expect).abs() <= 1e-9 * gmax * q as f64 * 3.0 + 1e-300,
            "seed {seed}: weighted gradient {k}: {} vs {expect}",
            gw[k]
        );
    }
    // The output as an objective: the H2 cost of `output_cost_plant` is Σ v_i, its gradient
    // (eqs. 22-31 on its own factorization) the unit-weight combination above.
    let op = structured_h2::output_cost_plant(&plant, &cp, &dp).unwrap();
    let mut evo = Evaluator::new(&op, &s).unwrap();
    let mut go = vec![0.0; theta.len()];
    let jo = evo.cost_and_gradient(&theta, &mut go).unwrap();
    let vsum: f64 = v.iter().sum();
    assert!(
        (jo - vsum).abs() <= 1e-10 * vsum,
        "seed {seed}: output cost {jo} vs Σ v {vsum}"
    );
    let mut g1 = vec![0.0; theta.len()];
    ev.weighted_output_variance_gradient(&theta, &cp, &dp, &vec![1.0; q], &mut g1)
        .unwrap();
    for k in 0..theta.len() {
        assert!(
            (go[k] - g1[k]).abs() <= 1e-8 * gmax * q as f64 + 1e-300,
            "seed {seed}: output-cost gradient {k}: {} vs {}",
            go[k],
            g1[k]
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases(32), ..ProptestConfig::default() })]

    /// `∂v_i/∂θ` of every constrained output (eqs. 22-27 with `C1 → Cp_i`, `D12 → Dp_i`) and
    /// the weighted one-solve form, against central differences; random plants, structures
    /// (free, square, interval, lower-bound transforms) and output rows.
    #[test]
    fn output_variance_gradients_match_fd(seed in any::<u64>()) {
        check_output_gradients(seed, false);
    }

    /// The same with measurement noise `D21 ≠ 0` (the `2 B2ᵀ K_i Bc D21ᵀ` term).
    #[test]
    fn output_variance_gradients_match_fd_with_d21(seed in any::<u64>()) {
        check_output_gradients(seed, true);
    }
}

fn kc_structure() -> LinearStructure {
    let mut s = LinearStructure::new(1, 2);
    s.add("k", Transform::Square, vec![(0, 0, 1.0)]).unwrap();
    s.add("c", Transform::Square, vec![(0, 1, 1.0)]).unwrap();
    s
}

/// Travel `zs − zu` (m).
fn travel() -> (DMatrix<f64>, DMatrix<f64>) {
    (dmatrix![1.0, 0.0, 0.0, 0.0], dmatrix![0.0])
}

/// Body acceleration `u / ms` (m/s²).
fn acceleration() -> (DMatrix<f64>, DMatrix<f64>) {
    (dmatrix![0.0, 0.0, 0.0, 0.0], dmatrix![1.0 / MS])
}

/// Independent route: `J` and the RMS of `(cp, dp)` at `(k, c)` from `lti_core::h2_norm` of the
/// closed loop (no `Evaluator`); `None` when unstable.
fn exact(
    plant: &GeneralizedPlant,
    k: f64,
    c: f64,
    out: &(DMatrix<f64>, DMatrix<f64>),
) -> Option<(f64, f64)> {
    let f = dmatrix![k, c];
    let cl = plant.close_static(&f).ok()?;
    let j = lti_core::h2_norm(&cl).ok()?.powi(2);
    let c_out = &out.0 + &out.1 * &f * &plant.c2;
    let sys = StateSpace::new(cl.a().clone(), cl.b().clone(), c_out, DMatrix::zeros(1, 1)).ok()?;
    let s = lti_core::h2_norm(&sys).ok()?;
    (j.is_finite() && s.is_finite()).then_some((j, s))
}

fn settings() -> ConstrainedSettings {
    ConstrainedSettings::with_inner(Settings::default())
}

fn unconstrained(plant: &GeneralizedPlant, s: &LinearStructure) -> Vec<f64> {
    let theta0 = s.theta_from_values(&[2.0e4, 1.5e3]).unwrap();
    let mut ev = Evaluator::new(plant, s).unwrap();
    let out = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    out.theta
}

/// The unconstrained optimum's travel exceeds the limit `0.7 σ*`; the constrained optimum sits
/// exactly on it, is a KKT point (stationarity of the Lagrangian with the reported multiplier,
/// `μ > 0`, complementarity, feasibility), costs more than the unconstrained one, and matches a
/// brute-force `(k, c)` grid whose `J` and travel come from `lti_core::h2_norm`.
#[test]
fn quarter_car_travel_limit_binds_and_matches_grid() {
    let plant = quarter_car();
    let s = kc_structure();
    let t_unc = unconstrained(&plant, &s);
    let v_unc = s.values(&t_unc);
    let (j_unc, sig_unc) = exact(&plant, v_unc[0], v_unc[1], &travel()).unwrap();
    let limit = 0.7 * sig_unc;
    let mm = MultiModel::new(&[(&plant, 1.0)], &s).unwrap();
    let (cp, dp) = travel();
    let mut cpb = ConstrainedProblem::new(
        mm,
        vec![RmsConstraint {
            name: "travel".into(),
            model: 0,
            cp,
            dp,
            max_rms: limit,
        }],
    )
    .unwrap();
    let theta0 = s.theta_from_values(&[2.0e4, 1.5e3]).unwrap();
    let out = optimize_constrained(&mut cpb, &theta0, &settings()).unwrap();
    assert_eq!(
        out.termination,
        ConstrainedTermination::Converged,
        "{out:?}"
    );
    let c = &out.constraints[0];
    assert!(c.active && c.multiplier > 0.0, "{c:?}");
    assert!(
        (c.value / limit - 1.0).abs() <= 1e-6,
        "travel {} vs limit {limit}",
        c.value
    );
    assert!(out.max_violation <= 1e-6);
    let v = s.values(&out.theta);
    let (j_con, sig_con) = exact(&plant, v[0], v[1], &travel()).unwrap();
    assert!(
        (j_con / out.cost - 1.0).abs() <= 1e-9,
        "{j_con} vs {}",
        out.cost
    );
    assert!((sig_con / c.value - 1.0).abs() <= 1e-9);
    assert!(j_con > j_unc * (1.0 + 1e-6));
    // KKT: ∇J + μ ∇σ = 0 relative to |∇J| (in relative parameter units θ_k ∂/∂θ_k).
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let mut gj = vec![0.0; 2];
    ev.cost_and_gradient(&out.theta, &mut gj).unwrap();
    let gscale = gj
        .iter()
        .zip(&out.theta)
        .fold(0.0f64, |m, (g, t)| m.max((g * t).abs()));
    assert!(
        gscale > 1e-3 * j_con,
        "the cost's own gradient is not small: {gscale}"
    );
    for (k, (r, t)) in out.lagrangian_gradient.iter().zip(&out.theta).enumerate() {
        assert!(
            (r * t).abs() <= 1e-5 * gscale,
            "stationarity {k}: {} vs {gscale}",
            r * t
        );
    }
    // The multiplier is the sensitivity of the optimal cost to the limit: dJ*/db = −μ (checked
    // by re-solving with the limit moved by ±0.1 %).
    let mut jb = Vec::new();
    for f in [1.001, 0.999] {
        let mm = MultiModel::new(&[(&plant, 1.0)], &s).unwrap();
        let (cp, dp) = travel();
        let mut p2 = ConstrainedProblem::new(
            mm,
            vec![RmsConstraint {
                name: "travel".into(),
                model: 0,
                cp,
                dp,
                max_rms: limit * f,
            }],
        )
        .unwrap();
        jb.push(
            optimize_constrained(&mut p2, &out.theta, &settings())
                .unwrap()
                .cost,
        );
    }
    let djdb = (jb[0] - jb[1]) / (0.002 * limit);
    assert!(
        (djdb + c.multiplier).abs() <= 1e-3 * c.multiplier,
        "dJ*/db = {djdb}, μ = {}",
        c.multiplier
    );
    // Brute force: a log grid over (k, c), then a finer one around its best feasible point,
    // with J and the travel evaluated exactly (lti_core) at every node.
    let feasible_best = |ks: &[f64], cs: &[f64]| {
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for &k in ks {
            for &cc in cs {
                if let Some((j, sg)) = exact(&plant, k, cc, &travel()) {
                    if sg <= limit && j < best.0 {
                        best = (j, k, cc);
                    }
                }
            }
        }
        best
    };
    let logspace = |a: f64, b: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| a * (b / a).powf(i as f64 / (n - 1) as f64))
            .collect()
    };
    let coarse = feasible_best(
        &logspace(v_unc[0] / 10.0, v_unc[0] * 100.0, 61),
        &logspace(v_unc[1] / 10.0, v_unc[1] * 100.0, 61),
    );
    let step = 1000f64.powf(1.0 / 60.0);
    let fine = feasible_best(
        &logspace(coarse.1 / step.powi(2), coarse.1 * step.powi(2), 81),
        &logspace(coarse.2 / step.powi(2), coarse.2 * step.powi(2), 81),
    );
    let fine_step = step.powf(4.0 / 80.0);
    // No feasible grid point beats the constrained optimum, and the grid's best is next to it.
    assert!(
        out.cost <= fine.0 * (1.0 + 1e-9),
        "{} vs grid {}",
        out.cost,
        fine.0
    );
    assert!(
        fine.0 <= out.cost * (1.0 + 1e-3),
        "grid {} vs {}",
        fine.0,
        out.cost
    );
    for (a, b, name) in [(v[0], fine.1, "k"), (v[1], fine.2, "c")] {
        let cells = (a / b).ln().abs() / fine_step.ln();
        assert!(cells <= 8.0, "{name}: {a} vs grid {b} ({cells:.1} cells)");
    }
}

/// An inactive limit (above the unconstrained optimum's travel) leaves the unconstrained
/// optimum unchanged, with multiplier 0 and the constraint not active.
#[test]
fn inactive_limit_keeps_unconstrained_optimum() {
    let plant = quarter_car();
    let s = kc_structure();
    let t_unc = unconstrained(&plant, &s);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let j_unc = ev.cost(&t_unc).unwrap();
    let (cp, dp) = travel();
    let sig = ev.output_rms(&t_unc, &cp, &dp).unwrap()[0];
    let mm = MultiModel::new(&[(&plant, 1.0)], &s).unwrap();
    let mut cpb = ConstrainedProblem::new(
        mm,
        vec![RmsConstraint {
            name: "travel".into(),
            model: 0,
            cp,
            dp,
            max_rms: 1.5 * sig,
        }],
    )
    .unwrap();
    let theta0 = s.theta_from_values(&[2.0e4, 1.5e3]).unwrap();
    let out = optimize_constrained(&mut cpb, &theta0, &settings()).unwrap();
    assert_eq!(out.termination, ConstrainedTermination::Converged);
    let c = &out.constraints[0];
    assert!(!c.active && c.multiplier == 0.0, "{c:?}");
    assert!(
        (out.cost / j_unc - 1.0).abs() <= 1e-9,
        "{} vs {j_unc}",
        out.cost
    );
}

/// Travel and body acceleration both at 40 % of their unconstrained values cannot be met
/// together (a soft suspension travels, a stiff one shakes): every node of a wide `(k, c)` grid
/// violates one of them by more than 5 %, checked exactly. The outer loop ends `Infeasible`
/// with the least-violating design, whose violation is no worse than twice the grid's best.
#[test]
fn infeasible_limits_end_with_least_violating_design() {
    let plant = quarter_car();
    let s = kc_structure();
    let t_unc = unconstrained(&plant, &s);
    let v_unc = s.values(&t_unc);
    let (_, sig_t) = exact(&plant, v_unc[0], v_unc[1], &travel()).unwrap();
    let (_, sig_a) = exact(&plant, v_unc[0], v_unc[1], &acceleration()).unwrap();
    let (bt, ba) = (0.4 * sig_t, 0.4 * sig_a);
    let mut grid_best = f64::INFINITY;
    for i in 0..60 {
        for j in 0..60 {
            let k = v_unc[0] * 1e-3 * 1e6f64.powf(i as f64 / 59.0);
            let c = v_unc[1] * 1e-3 * 1e6f64.powf(j as f64 / 59.0);
            if let (Some((_, st)), Some((_, sa))) = (
                exact(&plant, k, c, &travel()),
                exact(&plant, k, c, &acceleration()),
            ) {
                grid_best = grid_best.min((st / bt).max(sa / ba) - 1.0);
            }
        }
    }
    assert!(
        grid_best > 0.05,
        "the grid found a nearly feasible design: {grid_best}"
    );
    let mm = MultiModel::new(&[(&plant, 1.0)], &s).unwrap();
    let (tc, td) = travel();
    let (ac, ad) = acceleration();
    let mut cpb = ConstrainedProblem::new(
        mm,
        vec![
            RmsConstraint {
                name: "travel".into(),
                model: 0,
                cp: tc,
                dp: td,
                max_rms: bt,
            },
            RmsConstraint {
                name: "acceleration".into(),
                model: 0,
                cp: ac,
                dp: ad,
                max_rms: ba,
            },
        ],
    )
    .unwrap();
    let theta0 = s.theta_from_values(&[2.0e4, 1.5e3]).unwrap();
    let out = optimize_constrained(&mut cpb, &theta0, &settings()).unwrap();
    assert_eq!(
        out.termination,
        ConstrainedTermination::Infeasible,
        "{out:?}"
    );
    assert!(out.max_violation > 0.0);
    assert!(
        out.max_violation <= 2.0 * grid_best,
        "least violation {} vs grid {grid_best}",
        out.max_violation
    );
    // The reported values are the design's exact RMS values.
    let v = s.values(&out.theta);
    let (_, st) = exact(&plant, v[0], v[1], &travel()).unwrap();
    assert!((st / out.constraints[0].value - 1.0).abs() <= 1e-9);
}

/// Bad constraints are errors naming the constraint.
#[test]
fn bad_constraints_are_rejected() {
    let plant = quarter_car();
    let s = kc_structure();
    let (cp, dp) = travel();
    for (c, what) in [
        (
            RmsConstraint {
                name: "t".into(),
                model: 0,
                cp: cp.clone(),
                dp: dp.clone(),
                max_rms: 0.0,
            },
            "limit",
        ),
        (
            RmsConstraint {
                name: "t".into(),
                model: 1,
                cp: cp.clone(),
                dp: dp.clone(),
                max_rms: 1.0,
            },
            "model",
        ),
        (
            RmsConstraint {
                name: "t".into(),
                model: 0,
                cp: DMatrix::zeros(1, 3),
                dp: dp.clone(),
                max_rms: 1.0,
            },
            "rows",
        ),
    ] {
        let mm = MultiModel::new(&[(&plant, 1.0)], &s).unwrap();
        let e = ConstrainedProblem::new(mm, vec![c])
            .unwrap_err()
            .to_string();
        assert!(e.contains("constraint 0 `t`") && e.contains(what), "{e}");
    }
}

/// A lower bound `k ≥ lo` above the unconstrained optimum's `k` (`Transform::AtLeast`) ends on
/// the bound with a converged gradient, and `active_bounds` names it; the value equals the
/// optimum of the one-parameter problem in `c` at `k = lo` (checked against a golden-section
/// search on the exact cost).
#[test]
fn lower_bound_is_reported_active() {
    let plant = quarter_car();
    let s0 = kc_structure();
    let v_unc = s0.values(&unconstrained(&plant, &s0));
    let lo = 2.0 * v_unc[0];
    let mut s = LinearStructure::new(1, 2);
    s.add("k", Transform::AtLeast { lo }, vec![(0, 0, 1.0)])
        .unwrap();
    s.add("c", Transform::Square, vec![(0, 1, 1.0)]).unwrap();
    let theta0 = s.theta_from_values(&[3.0 * v_unc[0], 1.5e3]).unwrap();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let out = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    let v = s.values(&out.theta);
    let act = active_bounds(&s, &out.theta, 1e-6);
    assert_eq!(act.len(), 1, "{act:?}");
    assert_eq!((act[0].name.as_str(), act[0].side), ("k", BoundSide::Lower));
    assert_eq!(act[0].bound, lo);
    // Golden section on J(lo, c).
    let j = |c: f64| exact(&plant, lo, c, &travel()).map_or(f64::INFINITY, |x| x.0);
    let (mut a, mut b) = (v_unc[1] * 0.1, v_unc[1] * 10.0);
    let gr = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (x1, x2) = (b - gr * (b - a), a + gr * (b - a));
        if j(x1) < j(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let c_star = 0.5 * (a + b);
    assert!(
        (v[1] / c_star - 1.0).abs() <= 1e-4,
        "c {} vs {c_star}",
        v[1]
    );
    let _ = s.n_params();
}

/// `output_cost_plant` names the block of a wrong shape and refuses non-finite rows; on the
/// quarter car its cost is the travel variance (the independent `h2_norm` route).
#[test]
fn output_cost_plant_checks_rows() {
    let plant = quarter_car();
    let bad = |cp: DMatrix<f64>, dp: DMatrix<f64>| {
        structured_h2::output_cost_plant(&plant, &cp, &dp)
            .unwrap_err()
            .to_string()
    };
    assert!(bad(DMatrix::zeros(1, 3), DMatrix::zeros(1, 1)).contains("Cp"));
    assert!(bad(DMatrix::zeros(0, 4), DMatrix::zeros(0, 1)).contains("Cp"));
    assert!(bad(DMatrix::zeros(1, 4), DMatrix::zeros(2, 1)).contains("Dp"));
    assert!(bad(dmatrix![f64::NAN, 0.0, 0.0, 0.0], dmatrix![0.0]).contains("C1"));
    let (cp, dp) = travel();
    let op = structured_h2::output_cost_plant(&plant, &cp, &dp).unwrap();
    let s = kc_structure();
    let theta = s.theta_from_values(&[2.0e4, 1.5e3]).unwrap();
    let j = Evaluator::new(&op, &s).unwrap().cost(&theta).unwrap();
    let (_, sigma) = exact(&plant, 2.0e4, 1.5e3, &travel()).unwrap();
    assert!(
        (j / (sigma * sigma) - 1.0).abs() < 1e-9,
        "{j} vs {}",
        sigma * sigma
    );
}
