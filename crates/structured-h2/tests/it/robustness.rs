//! Optimizer and start-search robustness: the BFGS curvature safeguard, the
//! line-search cap, non-stabilizing and marginal starts, the stabilizing-start search on a
//! quarter car without dampers, and steps so long that the closed loop overflows.

use lti_core::nalgebra::dmatrix;
use lti_core::GeneralizedPlant;
use structured_h2::{
    bfgs, find_stabilizing_start, optimize, Evaluator, GainStructure, H2Error, LinearStructure,
    Objective, Scaling, Settings, StartSearch, Termination, Transform,
};

/// Quarter car (states `[zs − zu, vs, zu − zr, vu]`, road velocity `w`), suspension force
/// `u = k d + c ḋ` with `d = zu − zs`; `z = [body acceleration; 30 d; 1e-3 kt (zu − zr)]`.
fn quarter_car() -> GeneralizedPlant {
    let (ms, mu, kt) = (250.0, 40.0, 1.6e5);
    GeneralizedPlant::from_eq14(
        dmatrix![0.0, 1.0, 0.0, -1.0; 0.0, 0.0, 0.0, 0.0; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -kt / mu, 0.0],
        dmatrix![0.0; 0.0; -1.0; 0.0],
        dmatrix![0.0; 1.0 / ms; 0.0; -1.0 / mu],
        dmatrix![0.0, 0.0, 0.0, 0.0; 30.0, 0.0, 0.0, 0.0; 0.0, 0.0, 1e-3 * kt, 0.0],
        dmatrix![1.0 / ms; 0.0; 0.0],
        dmatrix![-1.0, 0.0, 0.0, 0.0; 0.0, -1.0, 0.0, 1.0],
    )
    .unwrap()
}

fn spring_damper(t: Transform) -> LinearStructure {
    let mut s = LinearStructure::new(1, 2);
    s.add("k", t, vec![(0, 0, 1.0)]).unwrap();
    s.add("c", t, vec![(0, 1, 1.0)]).unwrap();
    s
}

/// `J(x) = 1 + x⁴/4 − x²/2` (minima at ±1): concave for |x| < 1/√3, where an Armijo-only step
/// (line search capped at 2 evaluations) has `yᵀs < 0` and the BFGS update must be skipped.
struct DoubleWell {
    s: LinearStructure,
    costs: usize,
}

impl Objective for DoubleWell {
    fn n_params(&self) -> usize {
        self.s.n_params()
    }
    fn cost(&mut self, t: &[f64]) -> structured_h2::Result<f64> {
        self.costs += 1;
        let x = t[0];
        Ok(1.0 + x.powi(4) / 4.0 - x * x / 2.0)
    }
    fn cost_and_gradient(&mut self, t: &[f64], g: &mut [f64]) -> structured_h2::Result<f64> {
        let x = t[0];
        g[0] = x.powi(3) - x;
        Ok(1.0 + x.powi(4) / 4.0 - x * x / 2.0)
    }
}

#[test]
fn curvature_safeguard_skips_updates_in_concave_regions() {
    let mut s = LinearStructure::new(1, 1);
    s.add("x", Transform::Free, vec![(0, 0, 1.0)]).unwrap();
    let mut obj = DoubleWell { s, costs: 0 };
    let mut st = Settings::default();
    st.scaling = Scaling::Unit;
    st.initial_step = 0.01;
    st.max_line_search_evaluations = 2;
    let out = bfgs(&mut obj, &[0.02], &st, &mut |_| {}).unwrap();
    assert!(out.skipped_updates >= 1, "no update skipped: {out:?}");
    // Still ends at the minimum x = 1 (J = 3/4), monotonically.
    assert!(
        (out.theta[0] - 1.0).abs() < 1e-6,
        "{:?} {:?}",
        out.theta,
        out.termination
    );
    assert!((out.cost - 0.75).abs() < 1e-12);
    for w in out.history.windows(2) {
        assert!(w[1].cost <= w[0].cost * (1.0 + 1e-12));
    }
    // The line-search cap: at most two line searches (quasi-Newton, then steepest descent) of
    // at most `cap` trial points per iteration, plus the start.
    let cap = st.max_line_search_evaluations;
    assert!(
        out.evaluations <= 1 + 2 * cap * (out.iterations + 1),
        "{}",
        out.evaluations
    );
    // Cost-only trial points are counted; the start is a cost-and-gradient evaluation.
    assert_eq!(out.evaluations, obj.costs + 1);
}

/// An undamped quarter car (c = 0) is marginally stable (eigenvalues on the imaginary axis):
/// its cost is `+∞` and the bare BFGS loop refuses the start. The driver lifts `θ²` parameters
/// that start at exactly 0 (a stationary point of the parameterization) and then converges to
/// the optimum it reaches from the nominal start; a clearly unstable start (negative damper,
/// free transform) is `NotStabilizing`, naming the start search.
#[test]
fn marginal_and_unstable_starts_are_not_stabilizing() {
    let plant = quarter_car();
    let s = spring_damper(Transform::Square);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let reference = optimize(
        &mut ev,
        &s.theta_from_values(&[2.0e4, 1.5e3]).unwrap(),
        &Settings::default(),
    )
    .unwrap();
    for values in [[2.0e4, 0.0], [0.0, 0.0], [0.0, 1.5e3]] {
        let theta = s.theta_from_values(&values).unwrap();
        let j = ev.cost(&theta).unwrap();
        assert_eq!(j, f64::INFINITY, "{values:?}");
        let stability = ev.stability(&theta).unwrap();
        assert!(!stability.is_stable(), "{values:?}: {stability:?}");
        assert!(stability.abscissa.abs() < 1e-6, "{values:?}: {stability:?}");
        match bfgs(&mut ev, &theta, &Settings::default(), &mut |_| {}) {
            Err(H2Error::InfiniteStartCost) => {}
            other => panic!("{values:?}: expected InfiniteStartCost, got {other:?}"),
        }
    }
    // The driver's lift: a zero damper starts at 1e-3 of its scale, then BFGS turns it on.
    let out = optimize(
        &mut ev,
        &s.theta_from_values(&[2.0e4, 0.0]).unwrap(),
        &Settings::default(),
    )
    .unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    assert!(
        (out.cost - reference.cost).abs() <= 1e-8 * reference.cost,
        "J = {} vs {}",
        out.cost,
        reference.cost
    );
    // A destabilizing (negative) damper with the free transform: clearly unstable.
    let sf = spring_damper(Transform::Free);
    let mut ev = Evaluator::new(&plant, &sf).unwrap();
    match optimize(&mut ev, &[2.0e4, -1.5e3], &Settings::default()) {
        Err(e @ H2Error::NotStabilizing { .. }) => {
            assert!(e.to_string().contains("find_stabilizing_start"), "{e}");
        }
        other => panic!("expected NotStabilizing, got {other:?}"),
    }
}

/// All-zero (and negative) dampers: `find_stabilizing_start` finds a damped start. From a barely
/// stable start (abscissa −1e-3, damper ≈ 1 N s/m) the problem is not convex: BFGS may slide
/// to the stability boundary `k → 0` (a real local feature, the cost stays finite there) and
/// must then stop with a finite cost below the start — never NaN, never an error. With a more
/// demanding target (abscissa ≤ −1) it reaches the reference optimum.
#[test]
fn stabilizing_start_for_a_quarter_car_without_dampers() {
    let plant = quarter_car();
    let s = spring_damper(Transform::Free);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let reference = optimize(&mut ev, &[2.0e4, 1.5e3], &Settings::default()).unwrap();
    assert_eq!(reference.termination, Termination::GradientTolerance);
    let mut demanding = StartSearch::default();
    demanding.target = -1.0;
    for start in [[2.0e4, 0.0], [2.0e4, -500.0], [1.0e4, 0.0]] {
        assert!(ev.spectral_abscissa(&start).unwrap() >= -1e-9, "{start:?}");
        for opts in [StartSearch::default(), demanding.clone()] {
            let found = find_stabilizing_start(&mut ev, &start, &opts).unwrap();
            assert!(found.abscissa <= opts.target, "{found:?}");
            assert!(found.evaluations <= opts.max_evaluations);
            assert!((ev.spectral_abscissa(&found.theta).unwrap() - found.abscissa).abs() < 1e-12);
            let j_found = ev.cost(&found.theta).unwrap();
            assert!(j_found.is_finite());
            let out = optimize(&mut ev, &found.theta, &Settings::default()).unwrap();
            assert!(out.cost.is_finite() && out.cost >= 0.0 && out.cost <= j_found);
            assert!(ev.spectral_abscissa(&out.theta).unwrap() < 0.0);
            println!(
                "{start:?}, target {}: start {:?} -> {:?} after {} iterations, J = {:.6e} (reference {:.6e})",
                opts.target, found.theta, out.termination, out.iterations, out.cost, reference.cost
            );
            if opts.target <= -1.0 {
                assert!(
                    out.termination.is_converged(),
                    "{start:?}: {:?}",
                    out.termination
                );
                let rel = (out.cost - reference.cost).abs() / reference.cost;
                assert!(
                    rel < 1e-9,
                    "{start:?}: J = {} vs {}",
                    out.cost,
                    reference.cost
                );
            }
        }
    }
    // With the θ² transform the search starts at a point where the damper's derivative is zero;
    // Nelder–Mead does not need derivatives.
    let sq = spring_damper(Transform::Square);
    let mut ev = Evaluator::new(&plant, &sq).unwrap();
    let theta = sq.theta_from_values(&[2.0e4, 0.0]).unwrap();
    let found = find_stabilizing_start(&mut ev, &theta, &StartSearch::default()).unwrap();
    assert!(found.abscissa <= -1e-3);
    assert!(ev.cost(&found.theta).unwrap().is_finite());
    // The evaluation cap is honoured when no stabilizing point exists nearby reachable.
    let mut opts = StartSearch::default();
    opts.max_evaluations = 3;
    match find_stabilizing_start(&mut ev, &sq.theta_from_values(&[0.0, 0.0]).unwrap(), &opts) {
        Ok(f) => assert!(f.evaluations <= 3 && f.abscissa <= -1e-3),
        Err(H2Error::NoStabilizingStart {
            evaluations,
            best_abscissa,
        }) => {
            assert!(evaluations <= 3 + 2, "{evaluations}");
            assert!(best_abscissa.is_finite());
        }
        Err(e) => panic!("{e}"),
    }
}

/// First steps so long that the closed loop overflows (`θ ~ 1e200`): the trial points count as
/// `+∞`, the line search backtracks, and the run ends normally.
#[test]
fn overflowing_trial_steps_are_rejected() {
    let plant = quarter_car();
    let s = spring_damper(Transform::Square);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let theta0 = s.theta_from_values(&[2.0e4, 1.5e3]).unwrap();
    for huge in [1e10, 1e100, 1e200] {
        let mut st = Settings::default();
        st.initial_step = huge;
        let out = optimize(&mut ev, &theta0, &st).unwrap();
        assert!(out.cost.is_finite() && out.cost >= 0.0, "{huge:e}: {out:?}");
        assert!(out.history.iter().all(|h| h.cost.is_finite()));
        assert!(out.cost <= ev.cost(&theta0).unwrap());
    }
}

/// A problem whose infimum lies on the stability boundary. `ẋ1 = f x1 + f w1`
/// (the gain `u = f y` with `y = x1 + w1`, `B2 = 1`, `D21 = [1 0]`), `ẋ2 = −x2 + w2`,
/// `z = [x1; x2]`: for `f < 0`, `J(f) = |f|/2 + 1/2` (closed form: `c² b² / (2|a|)` per mode), so
/// `J` decreases all the way to the marginal loop `f = 0` (abscissa `f`), where it is not
/// stable. The run ends with `Termination::StabilityBoundary` (not `LineSearchFailed`), at a
/// stable point within the boundary band, with `J` within that band of the infimum 1/2.
#[test]
fn infimum_on_the_stability_boundary_ends_on_stability_boundary() {
    let plant = GeneralizedPlant::new(
        dmatrix![0.0, 0.0; 0.0, -1.0],
        dmatrix![0.0, 0.0; 0.0, 1.0],
        dmatrix![1.0; 0.0],
        dmatrix![1.0, 0.0; 0.0, 1.0],
        dmatrix![0.0, 0.0; 0.0, 0.0],
        dmatrix![0.0; 0.0],
        dmatrix![1.0, 0.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    )
    .unwrap();
    let mut s = LinearStructure::new(1, 1);
    s.add("f", Transform::Free, vec![(0, 0, 1.0)]).unwrap();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    for f in [-1.0, -0.25] {
        let j = ev.cost(&[f]).unwrap();
        assert!(
            (j - (f.abs() / 2.0 + 0.5)).abs() < 1e-14,
            "closed form at {f}: {j}"
        );
    }
    let out = optimize(&mut ev, &[-1.0], &Settings::default()).unwrap();
    let st = ev.stability(&out.theta).unwrap();
    println!(
        "{:?} after {} iterations, {} evaluations: f = {:e}, J − 1/2 = {:e}, margin {:e}",
        out.termination,
        out.iterations,
        out.evaluations,
        out.theta[0],
        out.cost - 0.5,
        st.margin
    );
    assert_eq!(out.termination, Termination::StabilityBoundary);
    assert!(!out.termination.is_converged());
    assert!(st.is_stable());
    let band = structured_h2::driver::BOUNDARY_BAND * st.margin;
    assert!(
        out.theta[0] < 0.0 && out.theta[0] >= -band,
        "f = {}",
        out.theta[0]
    );
    assert!(out.cost - 0.5 <= band, "J = {}", out.cost);
}
