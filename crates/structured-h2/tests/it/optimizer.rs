//! The BFGS optimizer: convergence on known problems, termination reasons, the `+∞`
//! line-search path, observer and history, and the stabilizing-start search.

use crate::closed_forms::{scalar_optimum, scalar_plant, scalar_structure};
use crate::common::*;
use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::GeneralizedPlant;
use std::time::Duration;
use structured_h2::{
    bfgs, find_stabilizing_start, optimize, optimize_with_observer, ClosedLoopStability, Evaluator,
    FullStaticOutputFeedback, GainStructure, LinearStructure, Objective, Problem, Scaling,
    Settings, Stability, StartSearch, Termination, Transform,
};

/// Wraps an objective and counts the trial points where the cost was infinite.
struct CountInfinite<'a, 'b> {
    inner: &'b mut Evaluator<'a>,
    infinite: usize,
    costs: usize,
    gradients: usize,
}

impl Objective for CountInfinite<'_, '_> {
    fn n_params(&self) -> usize {
        self.inner.gain_structure().n_params()
    }
    fn cost(&mut self, theta: &[f64]) -> structured_h2::Result<f64> {
        self.costs += 1;
        let j = self.inner.cost(theta)?;
        if j.is_infinite() {
            self.infinite += 1;
        }
        Ok(j)
    }
    fn cost_and_gradient(&mut self, theta: &[f64], g: &mut [f64]) -> structured_h2::Result<f64> {
        self.gradients += 1;
        self.inner.cost_and_gradient(theta, g)
    }
}

impl ClosedLoopStability for CountInfinite<'_, '_> {
    fn stability(&mut self, theta: &[f64]) -> structured_h2::Result<Stability> {
        self.inner.stability(theta)
    }
}

impl Problem for CountInfinite<'_, '_> {
    fn structure(&self) -> &dyn GainStructure {
        self.inner.gain_structure()
    }
}

/// A passive-like problem: quarter car with spring k and damper c as feedback on the deflection,
/// parameters of size 1e3-1e4 (exercises the scaling).
///
/// States `x = [zs − zu, vs, zu − zr, vu]`, road velocity `żr = w` (white noise),
/// `d = zu − zs = −x1`, `u = k d + c ḋ` pushes the body up and the wheel down.
/// `z = [body acceleration u/ms; 30 (zs − zu); 1e-3 kt (zu − zr)]`.
fn quarter_car() -> (GeneralizedPlant, LinearStructure, Vec<f64>) {
    let (ms, mu, kt) = (250.0, 40.0, 1.6e5);
    let a = dmatrix![
        0.0, 1.0, 0.0, -1.0;
        0.0, 0.0, 0.0, 0.0;
        0.0, 0.0, 0.0, 1.0;
        0.0, 0.0, -kt / mu, 0.0
    ];
    let b1 = dmatrix![0.0; 0.0; -1.0; 0.0];
    let b2 = dmatrix![0.0; 1.0 / ms; 0.0; -1.0 / mu];
    let c1 = dmatrix![
        0.0, 0.0, 0.0, 0.0;
        30.0, 0.0, 0.0, 0.0;
        0.0, 0.0, 1e-3 * kt, 0.0
    ];
    let d12 = dmatrix![1.0 / ms; 0.0; 0.0];
    // y = [d; ḋ] = [−x1; −(x2 − x4)].
    let c2 = dmatrix![-1.0, 0.0, 0.0, 0.0; 0.0, -1.0, 0.0, 1.0];
    let plant = GeneralizedPlant::from_eq14(a, b1, b2, c1, d12, c2).unwrap();
    let mut s = LinearStructure::new(1, 2);
    s.add("k", Transform::Free, vec![(0, 0, 1.0)]).unwrap();
    s.add("c", Transform::Free, vec![(0, 1, 1.0)]).unwrap();
    (plant, s, vec![2.0e4, 1.5e3])
}

#[test]
fn quarter_car_converges_with_large_parameters() {
    let (plant, s, theta0) = quarter_car();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let j0 = ev.cost(&theta0).unwrap();
    assert!(j0.is_finite());
    let mut calls = 0usize;
    let out = optimize_with_observer(&mut ev, &theta0, &Settings::default(), &mut |_| calls += 1)
        .unwrap();
    assert_eq!(out.termination, Termination::GradientTolerance, "{out:#?}");
    assert!(out.cost < j0);
    let values = s.values(&out.theta);
    assert!(values.iter().all(|&v| v > 10.0), "{values:?}");
    assert_eq!(calls, out.history.len());
    assert_eq!(out.history.len(), out.iterations + 1);
    for w in out.history.windows(2) {
        // Monotone up to the round-off allowance of approximate-Wolfe steps (1e-12 |J|).
        assert!(
            w[1].cost <= w[0].cost * (1.0 + 1e-12),
            "history not monotone"
        );
        assert_eq!(w[1].iteration, w[0].iteration + 1);
    }
    // Stationary: scaled gradient tiny; nearby points are not better.
    let g_scaled: f64 = out
        .gradient
        .iter()
        .zip(&out.scales)
        .fold(0.0, |m, (g, s)| m.max((g * s).abs()));
    assert!(g_scaled <= 1e-8 * out.cost.max(1.0));
    for d in [[1.001, 1.0], [0.999, 1.0], [1.0, 1.001], [1.0, 0.999]] {
        let t = [out.theta[0] * d[0], out.theta[1] * d[1]];
        assert!(ev.cost(&t).unwrap() >= out.cost);
    }
    // The paper's rule (|∂J/∂θ_i| < tol in N/m, N s/m) fires earlier with a loose tolerance.
    let mut st = Settings::paper();
    st.gradient_tolerance = 0.0;
    st.paper_gradient_tolerance = Some(1e-2 * out.history[0].gradient_inf);
    let out2 = optimize(&mut ev, &theta0, &st).unwrap();
    assert_eq!(out2.termination, Termination::PaperGradientTolerance);
    assert!(out2
        .gradient
        .iter()
        .all(|g| g.abs() < st.paper_gradient_tolerance.unwrap()));
    assert!(out2.iterations <= out.iterations);
}

#[test]
fn limits_are_reported_as_termination_reasons() {
    let (plant, s, theta0) = quarter_car();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let mut st = Settings::default();
    st.max_iterations = 1;
    let out = optimize(&mut ev, &theta0, &st).unwrap();
    assert_eq!(out.termination, Termination::MaxIterations);
    assert_eq!(out.iterations, 1);
    let j0 = ev.cost(&theta0).unwrap();
    assert!(out.cost < j0);

    let mut st = Settings::default();
    st.max_evaluations = 3;
    let out = optimize(&mut ev, &theta0, &st).unwrap();
    assert_eq!(out.termination, Termination::MaxEvaluations);
    assert!(out.evaluations <= 3);
    assert!(out.cost <= j0);

    let mut st = Settings::default();
    st.time_limit = Some(Duration::ZERO);
    let out = optimize(&mut ev, &theta0, &st).unwrap();
    assert_eq!(out.termination, Termination::TimeLimit);
    assert_eq!(out.theta, theta0);

    let mut st = Settings::default();
    st.gradient_tolerance = 0.0;
    st.relative_decrease_tolerance = 1e-6;
    let out = optimize(&mut ev, &theta0, &st).unwrap();
    assert_eq!(out.termination, Termination::RelativeDecrease);

    let mut st = Settings::default();
    st.gradient_tolerance = 0.0;
    st.relative_decrease_tolerance = 0.0;
    st.step_tolerance = 1e-3;
    let out = optimize(&mut ev, &theta0, &st).unwrap();
    assert_eq!(out.termination, Termination::StepTolerance);
}

/// Wraps an evaluator and triggers an interrupt at its `at`-th cost-only evaluation, that is in
/// the middle of a line search.
struct TriggerAt<'a, 'b> {
    inner: &'b mut Evaluator<'a>,
    interrupt: structured_h2::Interrupt,
    costs: usize,
    at: usize,
}

impl Objective for TriggerAt<'_, '_> {
    fn n_params(&self) -> usize {
        self.inner.gain_structure().n_params()
    }
    fn cost(&mut self, theta: &[f64]) -> structured_h2::Result<f64> {
        self.costs += 1;
        if self.costs == self.at {
            self.interrupt.trigger();
        }
        self.inner.cost(theta)
    }
    fn cost_and_gradient(&mut self, theta: &[f64], g: &mut [f64]) -> structured_h2::Result<f64> {
        self.inner.cost_and_gradient(theta, g)
    }
}

impl ClosedLoopStability for TriggerAt<'_, '_> {
    fn stability(&mut self, theta: &[f64]) -> structured_h2::Result<Stability> {
        self.inner.stability(theta)
    }
}

impl Problem for TriggerAt<'_, '_> {
    fn structure(&self) -> &dyn GainStructure {
        self.inner.gain_structure()
    }
}

/// An interrupt stops the run at the best accepted point, whether it comes between iterations
/// (from the observer) or inside a line search (from the objective); a reset flag runs again.
#[test]
fn an_interrupt_ends_the_run_at_the_best_point_so_far() {
    let (plant, s, theta0) = quarter_car();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let full = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert!(full.iterations > 3, "{full:#?}");
    let j0 = ev.cost(&theta0).unwrap();

    let interrupt = structured_h2::Interrupt::new();
    let mut st = Settings::default();
    st.interrupt = Some(interrupt.clone());
    let flag = interrupt.clone();
    let out = optimize_with_observer(&mut ev, &theta0, &st, &mut |info| {
        if info.iteration == 2 {
            flag.trigger();
        }
    })
    .unwrap();
    assert_eq!(out.termination, Termination::Interrupted);
    assert_eq!(out.iterations, 2);
    assert_eq!(out.restarts, 0);
    assert!(out.cost < j0 && out.cost > full.cost);
    assert_eq!(out.cost, ev.cost(&out.theta).unwrap());

    // Inside a line search: the run stops within that line search, at a point no worse than the
    // last accepted one.
    interrupt.reset();
    let mut trig = TriggerAt {
        inner: &mut ev,
        interrupt: interrupt.clone(),
        costs: 0,
        at: 3,
    };
    let out = optimize(&mut trig, &theta0, &st).unwrap();
    assert_eq!(out.termination, Termination::Interrupted);
    assert!(out.iterations < full.iterations);
    assert!(out.cost <= j0);
    assert_eq!(trig.costs, 3, "no evaluation after the trigger");

    // An untriggered (reset) flag does not change the run.
    interrupt.reset();
    let again = optimize(&mut ev, &theta0, &st).unwrap();
    assert_eq!(again.termination, full.termination);
    assert_eq!(again.theta, full.theta);
}

/// Start left of the scalar optimum with a huge first step: the first trial point crosses the
/// stability boundary `f = −a`, the cost there is `+∞`, the line search backtracks, and the
/// optimizer still converges.
#[test]
fn infinite_cost_trial_points_are_backtracked() {
    let (a, rho) = (-1.0, 1.0);
    let plant = scalar_plant(a, rho);
    let s = scalar_structure();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let (fstar, _) = scalar_optimum(a, rho);
    let mut counter = CountInfinite {
        inner: &mut ev,
        infinite: 0,
        costs: 0,
        gradients: 0,
    };
    let mut st = Settings::default();
    st.initial_step = 50.0;
    let f0 = fstar - 2.0;
    let out = optimize(&mut counter, &[f0], &st).unwrap();
    assert!(counter.infinite >= 1, "no infinite trial point was hit");
    assert_eq!(out.termination, Termination::GradientTolerance);
    assert!((out.theta[0] - fstar).abs() < 1e-7 * fstar.abs());
    assert!(out.history.iter().all(|h| h.cost.is_finite()));
    // Cost-only trial points: fewer gradients than cost evaluations.
    assert!(
        counter.gradients < counter.costs,
        "{} vs {}",
        counter.gradients,
        counter.costs
    );
}

/// A start close to the stability boundary (abscissa −1e-3) of a random 2-parameter problem.
#[test]
fn start_near_stability_boundary_converges() {
    // ẋ = A x + B1 w + B2 u with A having eigenvalues ±i: u = F y must add damping.
    let plant = GeneralizedPlant::from_eq14(
        dmatrix![0.0, 1.0; -1.0, 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0; 0.0, 0.0],
        dmatrix![0.0; 0.5],
        DMatrix::identity(2, 2),
    )
    .unwrap();
    let s = FullStaticOutputFeedback::new(1, 2);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let theta0 = [0.0, -2e-3]; // Ac = [0 1; −1 −0.002]: abscissa −1e-3
    assert!((ev.spectral_abscissa(&theta0).unwrap() + 1e-3).abs() < 1e-9);
    let out = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    assert!(out.cost < 0.01 * ev.cost(&theta0).unwrap());
}

#[test]
fn stabilizing_start_search() {
    // Scalar a = 1: f = 0 is unstable; any f < −1 stabilizes.
    let plant = scalar_plant(1.0, 1.0);
    let s = scalar_structure();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let st = find_stabilizing_start(&mut ev, &[0.0], &StartSearch::default()).unwrap();
    assert!(st.abscissa <= -1e-3 && st.theta[0] < -1.0, "{st:?}");
    assert!((st.abscissa - (1.0 + st.theta[0])).abs() < 1e-12);
    let out = optimize(&mut ev, &st.theta, &Settings::default()).unwrap();
    assert!((out.theta[0] - scalar_optimum(1.0, 1.0).0).abs() < 1e-6);

    // Random unstable plants with full state feedback (C2 = I): stabilizable, 4-9 gains.
    for seed in 0..4u64 {
        let mut r = rng(seed);
        let n = 3;
        let m = 1 + (seed as usize % 3);
        let a = randn(&mut r, n, n) + DMatrix::identity(n, n) * 0.5;
        let plant = GeneralizedPlant::from_eq14(
            a,
            randn(&mut r, n, 1),
            randn(&mut r, n, m),
            DMatrix::identity(n, n),
            DMatrix::zeros(n, m),
            DMatrix::identity(n, n),
        )
        .unwrap();
        let s = FullStaticOutputFeedback::state_feedback(n, m);
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        let theta0 = vec![0.0; n * m];
        assert!(ev.spectral_abscissa(&theta0).unwrap() > 0.0);
        let st = find_stabilizing_start(&mut ev, &theta0, &StartSearch::default()).unwrap();
        assert!(
            ev.spectral_abscissa(&st.theta).unwrap() <= -1e-3,
            "seed {seed}"
        );
    }

    // An unstabilizable plant: B2 = 0 and A unstable. The search gives up with its best value.
    let plant = GeneralizedPlant::from_eq14(
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![0.0],
        dmatrix![1.0],
        dmatrix![0.0],
        dmatrix![1.0],
    )
    .unwrap();
    let s1 = s_scalar();
    let mut ev = Evaluator::new(&plant, &s1).unwrap();
    let mut opts = StartSearch::default();
    opts.max_evaluations = 50;
    match find_stabilizing_start(&mut ev, &[0.0], &opts) {
        Err(structured_h2::H2Error::NoStabilizingStart {
            best_abscissa,
            evaluations,
        }) => {
            assert!((best_abscissa - 1.0).abs() < 1e-12);
            assert!(evaluations <= 51);
        }
        other => panic!("unexpected {other:?}"),
    }
}

fn s_scalar() -> LinearStructure {
    scalar_structure()
}

/// Random problems with `D12ᵀ D12 > 0` converge to a stationary point from small gains.
#[test]
fn random_problems_converge() {
    for seed in 0..6u64 {
        let mut r = rng(100 + seed);
        let dims = Dims {
            n: 6,
            nw: 2,
            nu: 2,
            nz: 5,
            ny: 3,
        };
        let mut plant = random_plant(&mut r, dims, false);
        let (s, theta) = random_structure(&mut r, dims.nu, dims.ny, &[0, 1, 2]);
        make_stabilizing(&mut plant, &gain(&s, &theta));
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        let j0 = ev.cost(&theta).unwrap();
        let out = optimize(&mut ev, &theta, &Settings::default()).unwrap();
        assert!(out.cost <= j0, "seed {seed}");
        assert!(
            out.termination.is_converged()
                || (matches!(
                    out.termination,
                    Termination::RelativeDecrease | Termination::StepTolerance
                ) && out.history.last().unwrap().scaled_gradient_inf <= 1e-6 * out.cost),
            "seed {seed}: {:?} with |g| {}",
            out.termination,
            out.history.last().unwrap().scaled_gradient_inf
        );
    }
}

#[test]
fn start_scales_fill_zeros_with_the_median() {
    use structured_h2::optimizer::start_scales;
    assert_eq!(
        start_scales(&[2e4, 0.0, -1.5e3, 0.0, 3e4]),
        vec![2e4, 2e4, 1.5e3, 2e4, 3e4]
    );
    assert_eq!(start_scales(&[0.0, 0.0]), vec![1.0, 1.0]);
}

/// Warm start along a "sweep" of slowly changing plants (the deflection weight grows by 10 %
/// per step): starting each problem from the previous optimum *and* its inverse Hessian needs
/// fewer iterations in total than starting from the previous optimum alone, and both reach
/// the same optima.
#[test]
fn warm_started_inverse_hessian_saves_iterations() {
    let (plant, s, theta0) = quarter_car();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let first = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert!(first.termination.is_converged());
    let (mut theta_cold, mut theta_warm) = (first.theta.clone(), first.theta.clone());
    let mut hess = first.inverse_hessian.clone();
    let (mut it_cold, mut it_warm) = (0, 0);
    let mut plant2 = plant.clone();
    for _ in 0..8 {
        plant2.c1[(1, 0)] *= 1.1;
        let mut ev2 = Evaluator::new(&plant2, &s).unwrap();
        let cold = optimize(&mut ev2, &theta_cold, &Settings::default()).unwrap();
        let mut st = Settings::default();
        st.initial_inverse_hessian = Some(hess.clone());
        let warm = optimize(&mut ev2, &theta_warm, &st).unwrap();
        assert!(cold.termination.is_converged() && warm.termination.is_converged());
        assert!((warm.cost - cold.cost).abs() <= 1e-12 * cold.cost);
        it_cold += cold.iterations;
        it_warm += warm.iterations;
        theta_cold = cold.theta;
        theta_warm = warm.theta;
        hess = warm.inverse_hessian;
    }
    assert!(it_warm < it_cold, "warm {it_warm} vs cold {it_cold}");
    let mut ev2 = Evaluator::new(&plant2, &s).unwrap();
    let mut st = Settings::default();
    st.initial_inverse_hessian = Some(DMatrix::identity(3, 3));
    assert!(optimize(&mut ev2, &theta_warm, &st).is_err());
}

/// Per-column scales of a full gain: each entry gets its column's largest start magnitude
/// (zero entries included), 1 for an all-zero column, row-major like `θ`; wrong shape errs.
#[test]
fn full_sof_column_scales() {
    let s = FullStaticOutputFeedback::new(2, 4);
    let f0 = dmatrix![2e4, 0.0, -1.5e3, 0.0; 0.0, 3e4, 0.0, 0.0];
    assert_eq!(
        s.column_scales(&f0).unwrap(),
        vec![2e4, 3e4, 1.5e3, 1.0, 2e4, 3e4, 1.5e3, 1.0]
    );
    assert!(s.column_scales(&DMatrix::zeros(4, 2)).is_err());
}

/// Start entries of ≈ 1e-11 (nonzero) do not freeze: with scales of 1e-11 they would
/// (`∂J/∂ξ_i = s_i ∂J/∂θ_i ≈ 0`), and the run would report `GradientTolerance` far above the
/// optimum. Scales are floored at 1e-3 of the largest start magnitude and the driver
/// confirms a gradient stop with the scales of the end point (restarting when it fails), so the
/// tiny start reaches the optimum found from a zero start for those entries.
#[test]
fn tiny_nonzero_start_entries_do_not_freeze() {
    let mut r = rng(1414);
    let dims = Dims {
        n: 5,
        nw: 2,
        nu: 2,
        nz: 4,
        ny: 2,
    };
    let mut plant = random_plant(&mut r, dims, false);
    let s = FullStaticOutputFeedback::new(2, 2);
    let big = dmatrix![0.0, 0.0; 0.0, 0.5];
    make_stabilizing(&mut plant, &dmatrix![1.0, 1.0; 1.0, 1.0]);
    let zero_start = s.theta_from_gain(&big).unwrap();
    let mut tiny = big.clone();
    tiny[(0, 0)] = 1e-11;
    tiny[(0, 1)] = -2e-11;
    tiny[(1, 0)] = 1.5e-11;
    let tiny_start = s.theta_from_gain(&tiny).unwrap();
    let settings = Settings::default();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let reference = optimize(&mut ev, &zero_start, &settings).unwrap();
    assert!(reference.termination.is_converged());
    let f_ref = s.gain(&reference.theta).unwrap();
    assert!(
        f_ref[(0, 0)].abs().min(f_ref[(0, 1)].abs()) > 1e-2,
        "the optimum must move the tiny entries: {f_ref}"
    );
    let out = optimize(&mut ev, &tiny_start, &settings).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    assert!(
        (out.cost - reference.cost).abs() <= 1e-9 * reference.cost,
        "tiny start: J = {} vs {} from the zero start ({:?}, {} restarts)",
        out.cost,
        reference.cost,
        out.termination,
        out.restarts
    );
    // The bare loop with the start's own scales (the old default) freezes them.
    let mut old = Settings::default();
    old.scaling = Scaling::Custom(tiny_start.iter().map(|v| v.abs()).collect());
    let frozen = bfgs(&mut ev, &tiny_start, &old, &mut |_| {}).unwrap();
    println!(
        "old scaling: {:?} at J = {} (optimum {})",
        frozen.termination, frozen.cost, reference.cost
    );
    assert!(
        frozen.cost > reference.cost * (1.0 + 1e-6),
        "the old scaling did not freeze: {} vs {}",
        frozen.cost,
        reference.cost
    );
}
