//! Optima that are optima. The driver's and the constrained solver's stops are tested
//! by the first-order conditions in the physical parameters (`structured_h2::kkt`): a
//! parameter held on a bound by its stationary map (eq. 36, `lo + θ²`) is lifted off it, tiny
//! starts are scaled by the plant, and a constrained run keeps one total budget. Every
//! reference comes from an independent route: the unbounded optimum, the scalar closed form,
//! `lti_core::h2_norm` of the closed loop and one-sided finite differences of it.

use crate::closed_forms::scalar_plant;
use crate::common::*;
use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::{GeneralizedPlant, StateSpace};
use proptest::prelude::*;
use rand::Rng;
use std::time::Duration;
use structured_h2::kkt::BoundSide;
use structured_h2::{
    bfgs, optimize, optimize_constrained, ConstrainedProblem, ConstrainedSettings,
    ConstrainedTermination, Evaluator, FullStaticOutputFeedback, LinearStructure, MultiModel,
    RmsConstraint, Settings, Termination, Transform,
};

fn kc(tk: Transform, tc: Transform) -> LinearStructure {
    let mut s = LinearStructure::new(1, 2);
    s.add("k", tk, vec![(0, 0, 1.0)]).unwrap();
    s.add("c", tc, vec![(0, 1, 1.0)]).unwrap();
    s
}

/// The unbounded optimum `(k*, c*, J*)` (θ² maps, from the nominal design).
fn unbounded_optimum(plant: &GeneralizedPlant) -> (f64, f64, f64) {
    let s = kc(Transform::Square, Transform::Square);
    let mut ev = Evaluator::new(plant, &s).unwrap();
    let t0 = s.theta_from_values(&[2.0e4, 1.5e3]).unwrap();
    let out = optimize(&mut ev, &t0, &Settings::default()).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    let v = s.values(&out.theta);
    (v[0], v[1], out.cost)
}

/// `J` and the RMS of `(cp, dp)` at gain `f` from `lti_core::h2_norm` of the closed loop (no
/// `Evaluator`); `None` when not stable.
fn exact(
    plant: &GeneralizedPlant,
    f: &DMatrix<f64>,
    out: Option<&(DMatrix<f64>, DMatrix<f64>)>,
) -> Option<(f64, f64)> {
    let cl = plant.close_static(f).ok()?;
    let j = lti_core::h2_norm(&cl).ok()?.powi(2);
    let s = match out {
        Some((cp, dp)) => {
            let c_out = cp + dp * f * &plant.c2;
            let sys = StateSpace::new(cl.a().clone(), cl.b().clone(), c_out, DMatrix::zeros(1, 1))
                .ok()?;
            lti_core::h2_norm(&sys).ok()?
        }
        None => 0.0,
    };
    (j.is_finite() && s.is_finite()).then_some((j, s))
}

/// A start exactly on either end of an interval bound (the sine map of eq. 36 is stationary
/// there) is not returned as the optimum (`GradientTolerance` there is 2.1 % above the
/// interior optimum on the CLI's quarter car): it leaves the bound and reaches the
/// unbounded optimum, which lies inside the interval.
#[test]
fn a_start_on_an_interval_bound_leaves_it() {
    let plant = quarter_car();
    let (k_opt, c_opt, j_opt) = unbounded_optimum(&plant);
    let (lo, hi) = (0.3 * k_opt, 3.0 * k_opt);
    let s = kc(
        Transform::Interval { lo, hi, alpha: 1.0 },
        Transform::Square,
    );
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    for k0 in [lo, hi] {
        let t0 = s.theta_from_values(&[k0, 1.5e3]).unwrap();
        // The bare loop cannot leave the bound: ∂J/∂θ_k = g'(θ_k) ∂J/∂k = 0 there.
        let bare = bfgs(&mut ev, &t0, &Settings::default(), &mut |_| {}).unwrap();
        let kb = s.values(&bare.theta)[0];
        assert!(
            (kb - k0).abs() <= 1e-9 * k0,
            "bare BFGS moved k from {k0} to {kb}"
        );
        assert!(bare.cost > j_opt * 1.001, "{} vs {j_opt}", bare.cost);
        let out = optimize(&mut ev, &t0, &Settings::default()).unwrap();
        let v = s.values(&out.theta);
        assert_eq!(out.termination, Termination::GradientTolerance, "k0 = {k0}");
        assert!(out.lifts >= 1, "k0 = {k0}: no lift");
        assert!(
            (v[0] / k_opt - 1.0).abs() <= 1e-6 && (v[1] / c_opt - 1.0).abs() <= 1e-6,
            "k0 = {k0}: {v:?} vs ({k_opt}, {c_opt})"
        );
        assert!(out.cost <= j_opt * (1.0 + 1e-10), "{} vs {j_opt}", out.cost);
        let st = out.stationarity.as_ref().expect("tested");
        assert!(
            st.holds() && st.bounds.iter().all(Option::is_none),
            "{st:?}"
        );
    }
}

/// An interval whose upper end is below the unbounded optimum: the design stays on that bound,
/// reported there with a nonnegative multiplier, and no feasible neighbour (`lti_core` route)
/// is better.
#[test]
fn an_active_bound_is_kept_with_a_nonnegative_multiplier() {
    let plant = quarter_car();
    let (k_opt, _, j_opt) = unbounded_optimum(&plant);
    let (lo, hi) = (0.1 * k_opt, 0.5 * k_opt);
    let s = kc(
        Transform::Interval { lo, hi, alpha: 1.0 },
        Transform::Square,
    );
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let t0 = s.theta_from_values(&[0.2 * k_opt, 1.5e3]).unwrap();
    let out = optimize(&mut ev, &t0, &Settings::default()).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    let st = out.stationarity.as_ref().expect("tested");
    assert!(st.holds(), "{st:?}");
    assert_eq!(st.bounds[0], Some(BoundSide::Upper));
    assert!(st.multipliers[0] > 0.0, "{st:?}");
    let v = s.values(&out.theta);
    assert!((v[0] - hi).abs() <= 1e-6 * hi, "{v:?}");
    assert!(out.cost > j_opt);
    let (j, _) = exact(&plant, &dmatrix![v[0], v[1]], None).unwrap();
    for (dk, dc) in [(-1e-4, 0.0), (0.0, 1e-4), (0.0, -1e-4), (-1e-4, 1e-4)] {
        let f = dmatrix![v[0] * (1.0 + dk), v[1] * (1.0 + dc)];
        let (jn, _) = exact(&plant, &f, None).unwrap();
        assert!(jn >= j * (1.0 - 1e-12), "({dk}, {dc}): {jn} < {j}");
    }
}

/// The `lo + θ²` map: a parameter that reached its one-sided bound while the cost pulls it
/// back inside (θ ≈ 0, so `∂J/∂θ ≈ 0`) would pass the gradient test at once; it is lifted.
#[test]
fn a_parameter_resting_on_a_one_sided_bound_is_lifted() {
    let plant = quarter_car();
    let (k_opt, c_opt, j_opt) = unbounded_optimum(&plant);
    let lo = 0.2 * k_opt;
    let s = kc(Transform::AtLeast { lo }, Transform::Square);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    // θ_k = 1e-6: not zero (the zero-start lift does not apply), but the map is flat there.
    let t0 = vec![1e-6, c_opt.sqrt()];
    let out = optimize(&mut ev, &t0, &Settings::default()).unwrap();
    let v = s.values(&out.theta);
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    assert!(out.lifts >= 1);
    assert!((v[0] / k_opt - 1.0).abs() <= 1e-6, "{v:?} vs {k_opt}");
    assert!(out.cost <= j_opt * (1.0 + 1e-10));
}

/// A 1-state plant whose start gain is 1e-11 (with that as its scale it would stop with
/// `GradientTolerance` after 0 iterations at `J = 0.5`) reaches the closed-form optimum
/// `f* = 1 − √2`, `J* = √2 − 1`.
#[test]
fn a_tiny_start_reaches_the_scalar_closed_form() {
    let plant = scalar_plant(-1.0, 1.0);
    let s = FullStaticOutputFeedback::new(1, 1);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let out = optimize(&mut ev, &[1e-11], &Settings::default()).unwrap();
    let j_star = 2f64.sqrt() - 1.0;
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    assert!(out.iterations >= 1);
    assert!(
        (out.cost - j_star).abs() <= 1e-12,
        "{} vs {j_star}",
        out.cost
    );
    assert!((out.theta[0] - (1.0 - 2f64.sqrt())).abs() <= 1e-6);
}

/// Every start entry tiny (COMPleib AC18's start has entries of 1e-11 and 1e-5): the
/// run reaches the optimum found from a zero start.
#[test]
fn an_all_tiny_start_reaches_the_zero_start_optimum() {
    let mut r = rng(2222);
    let dims = Dims {
        n: 6,
        nw: 2,
        nu: 2,
        nz: 4,
        ny: 2,
    };
    let mut plant = random_plant(&mut r, dims, false);
    make_stabilizing(&mut plant, &dmatrix![1.0, 1.0; 1.0, 1.0]);
    let s = FullStaticOutputFeedback::new(2, 2);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let reference = optimize(&mut ev, &[0.0; 4], &Settings::default()).unwrap();
    assert!(reference.termination.is_converged());
    assert!(
        reference.theta.iter().all(|t| t.abs() > 1e-3),
        "{reference:?}"
    );
    let tiny = [1.2e-11, -0.9e-11, 2e-11, 1.5e-11];
    let out = optimize(&mut ev, &tiny, &Settings::default()).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    assert!(
        (out.cost - reference.cost).abs() <= 1e-9 * reference.cost,
        "{} vs {}",
        out.cost,
        reference.cost
    );
}

fn travel() -> (DMatrix<f64>, DMatrix<f64>) {
    (dmatrix![1.0, 0.0, 0.0, 0.0], dmatrix![0.0])
}

fn acceleration() -> (DMatrix<f64>, DMatrix<f64>) {
    (dmatrix![0.0, 0.0, 0.0, 0.0], dmatrix![1.0 / MS])
}

fn constraint(name: &str, out: (DMatrix<f64>, DMatrix<f64>), max_rms: f64) -> RmsConstraint {
    RmsConstraint {
        name: name.into(),
        model: 0,
        cp: out.0,
        dp: out.1,
        max_rms,
    }
}

/// The budgets of a constrained run are one total over all inner runs (not one per outer
/// iteration, where `max_iterations = 3` would run 75 iterations), and the
/// termination names the limit that ended it.
#[test]
fn a_constrained_run_keeps_one_total_budget() {
    let plant = quarter_car();
    let s = kc(Transform::Square, Transform::Square);
    let (k_opt, c_opt, _) = unbounded_optimum(&plant);
    let (_, sig) = exact(&plant, &dmatrix![k_opt, c_opt], Some(&travel())).unwrap();
    let t0 = s.theta_from_values(&[2.0e4, 1.5e3]).unwrap();
    let run = |settings: &ConstrainedSettings| {
        let mm = MultiModel::new(&[(&plant, 1.0)], &s).unwrap();
        let mut p =
            ConstrainedProblem::new(mm, vec![constraint("travel", travel(), 0.7 * sig)]).unwrap();
        optimize_constrained(&mut p, &t0, settings).unwrap()
    };
    let full = run(&ConstrainedSettings::default());
    assert_eq!(full.termination, ConstrainedTermination::Converged);
    assert!(
        full.outer_iterations > 2 && full.iterations > 10,
        "{full:?}"
    );
    let mut few = ConstrainedSettings::default();
    few.inner.max_iterations = 3;
    let out = run(&few);
    assert!(out.iterations <= 3, "{} iterations", out.iterations);
    assert_eq!(out.termination, ConstrainedTermination::MaxIterations);
    let mut evals = ConstrainedSettings::default();
    evals.inner.max_evaluations = 12;
    let out = run(&evals);
    assert!(out.evaluations <= 12 + 2, "{} evaluations", out.evaluations);
    assert_eq!(out.termination, ConstrainedTermination::MaxEvaluations);
    let mut time = ConstrainedSettings::default();
    time.inner.time_limit = Some(Duration::from_nanos(1));
    let out = run(&time);
    assert_eq!(out.termination, ConstrainedTermination::TimeLimit);
    assert_eq!(out.outer_iterations, 1);
}

/// One random bounded, constrained quarter-car problem: bounds on `k` and `c` (intervals or
/// one-sided), a start inside them or exactly on one, limits on the travel and the body
/// acceleration around the unconstrained optimum's values.
fn random_case(seed: u64) {
    let plant = quarter_car();
    let (k_opt, c_opt, _) = unbounded_optimum(&plant);
    let mut r = rng(seed);
    let bound = |x: f64, r: &mut rand_chacha::ChaCha8Rng| -> (Transform, f64, f64) {
        let lo = x * r.random_range(0.2..1.2);
        if r.random_bool(0.5) {
            let hi = lo * r.random_range(1.5..6.0);
            (Transform::Interval { lo, hi, alpha: 1.0 }, lo, hi)
        } else {
            (Transform::AtLeast { lo }, lo, f64::INFINITY)
        }
    };
    let (tk, klo, khi) = bound(k_opt, &mut r);
    let (tc, clo, chi) = bound(c_opt, &mut r);
    let s = kc(tk, tc);
    let pick = |lo: f64, hi: f64, r: &mut rand_chacha::ChaCha8Rng| match r.random_range(0..4) {
        0 => lo,
        1 if hi.is_finite() => hi,
        _ => {
            lo * r
                .random_range(1.0..1.5f64)
                .min(if hi.is_finite() { hi / lo } else { 2.0 })
        }
    };
    let start = [pick(klo, khi, &mut r), pick(clo, chi, &mut r)];
    let t0 = s.theta_from_values(&start).unwrap();
    let f_opt = dmatrix![k_opt, c_opt];
    let (_, s_travel) = exact(&plant, &f_opt, Some(&travel())).unwrap();
    let (_, s_acc) = exact(&plant, &f_opt, Some(&acceleration())).unwrap();
    let mut cons = vec![constraint(
        "travel",
        travel(),
        s_travel * r.random_range(0.75..1.3),
    )];
    if r.random_bool(0.5) {
        cons.push(constraint(
            "acceleration",
            acceleration(),
            s_acc * r.random_range(0.9..1.5),
        ));
    }
    let mm = MultiModel::new(&[(&plant, 1.0)], &s).unwrap();
    let mut p = ConstrainedProblem::new(mm, cons.clone()).unwrap();
    let Ok(out) = optimize_constrained(&mut p, &t0, &ConstrainedSettings::default()) else {
        // A start on a bound that does not stabilize is an error, not a design.
        return;
    };
    let what = format!("seed {seed}: start {start:?}, {s:?}, {out:?}");
    if !out.termination.is_converged() {
        // Not claimed to be an optimum: the termination says why.
        assert_ne!(out.termination, ConstrainedTermination::Converged, "{what}");
        return;
    }
    let st = out.stationarity.as_ref().expect("converged means tested");
    assert!(st.holds(), "{what}");
    assert!(out.max_violation <= 1e-8, "{what}");
    for c in &out.constraints {
        assert!(c.multiplier >= 0.0, "{what}");
        assert!(
            c.multiplier * (c.limit - c.value).abs() <= 1e-6 * out.cost.max(1.0),
            "complementarity: {c:?}; {what}"
        );
    }
    // Independent check of the first-order conditions: the Lagrangian L = J + Σ μ_i σ_i from
    // lti_core (no Evaluator) does not decrease along any feasible coordinate direction.
    let v = s.values(&out.theta);
    let lagrangian = |k: f64, c: f64| -> f64 {
        let f = dmatrix![k, c];
        let mut l = exact(&plant, &f, None).unwrap().0;
        for (cv, rc) in out.constraints.iter().zip(&cons) {
            let o = (rc.cp.clone(), rc.dp.clone());
            l += cv.multiplier * exact(&plant, &f, Some(&o)).unwrap().1;
        }
        l
    };
    let l0 = lagrangian(v[0], v[1]);
    let ranges = [(klo, khi), (clo, chi)];
    for i in 0..2 {
        for dir in [1.0, -1.0] {
            let h = 1e-5 * v[i];
            let x = v[i] + dir * h;
            if x < ranges[i].0 || x > ranges[i].1 {
                continue;
            }
            let (k, c) = if i == 0 { (x, v[1]) } else { (v[0], x) };
            let slope = (lagrangian(k, c) - l0) / h;
            // Second-order terms of a 1e-5 relative step, plus the test's tolerance.
            assert!(
                slope * v[i] >= -1e-5 * l0,
                "parameter {i}, direction {dir}: L falls at slope {slope} (v = {}); {what}",
                v[i]
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases(24)))]
    /// For random bounded, constrained problems the returned design
    /// satisfies the first-order KKT conditions in physical parameters (projected gradient,
    /// multipliers ≥ 0, complementarity, feasibility; checked again by finite differences of
    /// an independent evaluation), or the termination says it is not converged.
    #[test]
    fn prop_bounded_constrained_results_are_kkt_points(seed in 0u64..1_000_000) {
        random_case(seed);
    }
}

/// A user's problem that implements only the required methods of `Problem`.
struct Plain<'a>(Evaluator<'a>);

impl structured_h2::Objective for Plain<'_> {
    fn n_params(&self) -> usize {
        structured_h2::Objective::n_params(&self.0)
    }
    fn cost(&mut self, theta: &[f64]) -> structured_h2::Result<f64> {
        self.0.cost(theta)
    }
    fn cost_and_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> structured_h2::Result<f64> {
        self.0.cost_and_gradient(theta, grad)
    }
}

impl structured_h2::ClosedLoopStability for Plain<'_> {
    fn stability(&mut self, theta: &[f64]) -> structured_h2::Result<structured_h2::Stability> {
        self.0.stability(theta)
    }
}

impl structured_h2::Problem for Plain<'_> {
    fn structure(&self) -> &dyn structured_h2::GainStructure {
        self.0.gain_structure()
    }
}

/// The default `Problem::cost_and_physical_gradient` (chain rule where the map's derivative is
/// nonzero, a one-sided difference into the range where it is zero, on a bound) against the
/// evaluator's exact one; and a user problem gets the lifts too.
#[test]
fn the_default_physical_gradient_matches_the_exact_one() {
    use structured_h2::Problem;
    let plant = quarter_car();
    let (k_opt, _, _) = unbounded_optimum(&plant);
    let (lo, hi) = (0.3 * k_opt, 3.0 * k_opt);
    let s = kc(
        Transform::Interval { lo, hi, alpha: 1.0 },
        Transform::Square,
    );
    for k in [lo, 0.5 * k_opt, hi] {
        let theta = s.theta_from_values(&[k, 1.5e3]).unwrap();
        let mut exact_ev = Evaluator::new(&plant, &s).unwrap();
        let mut ge = vec![0.0; 2];
        let je = exact_ev
            .cost_and_physical_gradient(&theta, &mut ge)
            .unwrap();
        let mut plain = Plain(Evaluator::new(&plant, &s).unwrap());
        let mut gd = vec![0.0; 2];
        let jd = plain.cost_and_physical_gradient(&theta, &mut gd).unwrap();
        assert_eq!(je, jd);
        for i in 0..2 {
            assert!(
                (gd[i] - ge[i]).abs() <= 1e-4 * ge[i].abs() + 1e-12,
                "k = {k}, parameter {i}: default {} vs exact {}",
                gd[i],
                ge[i]
            );
        }
    }
    let mut plain = Plain(Evaluator::new(&plant, &s).unwrap());
    let t0 = s.theta_from_values(&[lo, 1.5e3]).unwrap();
    let out = optimize(&mut plain, &t0, &Settings::default()).unwrap();
    assert!(out.termination.is_converged() && out.lifts >= 1, "{out:?}");
    assert!((s.values(&out.theta)[0] / k_opt - 1.0).abs() <= 1e-6);
}
