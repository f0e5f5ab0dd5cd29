//! The evaluator and optimizer on the full car (Table 2) at the edges: parameters at
//! zero stiffness or damping (`θ² = 0`, an interval bound reached exactly), the optimum pushed
//! against a bound, and the iteration / evaluation / time limits returning the best point.

use std::time::Duration;
use structured_h2::{
    optimize, Evaluator, GainStructure, LinearStructure, Settings, Termination, Transform,
};
use vehicle_models::{
    build_plant, passive_structure_default, preset, PlantSpec, Symmetry, VehiclePlant,
};

fn plant() -> VehiclePlant {
    build_plant(&preset("full-car-8dof").unwrap(), &PlantSpec::default()).unwrap()
}

fn passive(p: &VehiclePlant) -> (LinearStructure, Vec<f64>) {
    let ps = passive_structure_default(&p.vehicle, Symmetry::LeftRight).unwrap();
    (ps.structure, ps.nominal_values)
}

/// The same structure with interval transforms (eq. 36) `[lo_i, hi_i]` on every parameter.
fn with_bounds(s: &LinearStructure, bounds: &[(f64, f64)]) -> LinearStructure {
    let mut b = LinearStructure::new(s.shape().0, s.shape().1);
    for (p, &(lo, hi)) in s.parameters().iter().zip(bounds) {
        b.add(
            p.name.clone(),
            Transform::Interval { lo, hi, alpha: 1.0 },
            p.entries.clone(),
        )
        .unwrap();
    }
    b
}

fn sane(j: f64) -> bool {
    j == f64::INFINITY || (j.is_finite() && j >= 0.0)
}

/// Zero rear stiffness leaves the body without restoring force about the front axle (an
/// eigenvalue at 0): `J = +∞` (or, if rounding puts it at −1e-16, a finite or infinite value) —
/// never NaN; the gradient is then zero or finite. All four zero: likewise.
#[test]
fn zero_stiffness_and_damping_give_finite_or_infinite_cost() {
    let p = plant();
    let (s, nominal) = passive(&p);
    let mut ev = Evaluator::new(&p.plant, &s).unwrap();
    let theta_nom = s.theta_from_values(&nominal).unwrap();
    let j_nom = ev.cost(&theta_nom).unwrap();
    assert!(j_nom.is_finite() && j_nom > 0.0);
    let mut g = vec![0.0; 4];
    for zero in [
        vec![2],
        vec![0],
        vec![1],
        vec![3],
        vec![1, 3],
        vec![0, 2],
        vec![0, 1, 2, 3],
    ] {
        let mut t = theta_nom.clone();
        for &i in &zero {
            t[i] = 0.0;
        }
        let j = ev.cost_and_gradient(&t, &mut g).unwrap();
        assert!(sane(j), "zeros at {zero:?}: J = {j}");
        assert!(
            g.iter().all(|v| v.is_finite()),
            "zeros at {zero:?}: g = {g:?}"
        );
        // Square transform: ∂J/∂θ_i = 2 θ_i ∂J/∂k_i = 0 at θ_i = 0.
        for &i in &zero {
            assert_eq!(g[i], 0.0);
        }
        if zero.contains(&0) || zero.contains(&2) {
            // No spring on an axle: a rigid-body mode without stiffness.
            let a = ev.spectral_abscissa(&t).unwrap();
            assert!(a > -1e-9, "zeros at {zero:?}: abscissa {a:e}");
        }
        let rep = ev.report(&t).unwrap();
        assert!(rep.output_rms.iter().all(|v| !v.is_nan() && *v >= 0.0));
    }
    // Nearly zero rear stiffness: a huge but finite cost, increasing as kr → 0.
    let mut prev = j_nom;
    for kr in [1e3, 1e1, 1e-1, 1e-3] {
        let mut t = theta_nom.clone();
        t[2] = f64::sqrt(kr);
        let j = ev.cost(&t).unwrap();
        assert!(sane(j), "kr = {kr}: J = {j}");
        if j.is_finite() {
            assert!(j > prev, "kr = {kr}: J = {j} not above {prev}");
            prev = j;
        }
    }
}

/// Interval bounds whose lower end is zero: evaluating exactly at the bound (sin = −1) gives a
/// finite or infinite cost, never NaN, and the optimizer started inside stays inside.
#[test]
fn interval_bound_at_zero_and_optimum_on_a_bound() {
    let p = plant();
    let (s, nominal) = passive(&p);
    // The optimum (eq. 39) has cf ≈ 2380, cr ≈ 2429; cap both dampers at 1800 so the optimum
    // lies on the upper bounds, and let the stiffnesses go down to zero.
    let bounds = [(0.0, 4e4), (0.0, 1800.0), (0.0, 4e4), (0.0, 1800.0)];
    let b = with_bounds(&s, &bounds);
    let mut ev = Evaluator::new(&p.plant, &b).unwrap();
    let mut g = vec![0.0; 4];
    let half_pi = std::f64::consts::FRAC_PI_2;
    for i in 0..4 {
        let mut t = b.theta_from_values(&nominal).unwrap();
        t[i] = -half_pi; // value exactly lo = 0
        assert_eq!(b.values(&t)[i], 0.0);
        let j = ev.cost_and_gradient(&t, &mut g).unwrap();
        assert!(sane(j), "parameter {i} at its zero bound: J = {j}");
        assert!(g.iter().all(|v| v.is_finite()));
    }
    let theta0 = b.theta_from_values(&nominal).unwrap();
    let out = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert!(out.cost.is_finite() && out.cost > 0.0, "{out:?}");
    assert!(out.cost <= ev.cost(&theta0).unwrap());
    let values = out.values(&b);
    for (v, (lo, hi)) in values.iter().zip(bounds) {
        assert!(*v >= lo && *v <= hi, "value {v} outside [{lo}, {hi}]");
    }
    // Both dampers end on (or within 0.1 % of) their upper bound.
    for i in [1, 3] {
        assert!(
            values[i] >= 0.999 * 1800.0,
            "damper {i} = {} not at the bound 1800 ({:?})",
            values[i],
            out.termination
        );
    }
    // The unbounded optimum is better (the bound is active).
    let mut ev_free = Evaluator::new(&p.plant, &s).unwrap();
    let free = optimize(
        &mut ev_free,
        &s.theta_from_values(&nominal).unwrap(),
        &Settings::default(),
    )
    .unwrap();
    assert!(free.cost < out.cost);
}

/// Weights that make the optimum want soft rear springs (huge comfort weight, tiny deflection
/// and tyre-force weights): `kr` is driven towards zero with the `θ²` transform, the optimizer
/// stops with a finite, nonnegative cost and a stable loop — never NaN.
#[test]
fn optimum_pushed_towards_zero_stiffness_stays_finite() {
    let car = preset("full-car-8dof").unwrap();
    let mut spec = PlantSpec::default();
    spec.weights.deflection = 1e-3;
    spec.weights.tyre_force = 1e-6;
    spec.weights.heave_velocity = 0.0;
    spec.weights.pitch_rate = 0.0;
    spec.weights.roll_rate = 0.0;
    let p = build_plant(&car, &spec).unwrap();
    let (s, nominal) = passive(&p);
    let mut ev = Evaluator::new(&p.plant, &s).unwrap();
    let theta0 = s.theta_from_values(&nominal).unwrap();
    let j0 = ev.cost(&theta0).unwrap();
    let mut st = Settings::default();
    st.max_iterations = 200;
    let out = optimize(&mut ev, &theta0, &st).unwrap();
    let values = out.values(&s);
    println!(
        "soft-spring optimum: {:?} after {} iterations ({:?})",
        values, out.iterations, out.termination
    );
    assert!(out.cost.is_finite() && out.cost >= 0.0 && out.cost <= j0);
    assert!(values.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert!(ev.spectral_abscissa(&out.theta).unwrap() < 0.0);
    assert!(
        values[0] < nominal[0] && values[2] < nominal[2],
        "springs softened"
    );
    assert!(out
        .history
        .iter()
        .all(|h| h.cost.is_finite() && h.cost >= 0.0));
}

/// Iteration, evaluation and time limits end the run with the best point found: its cost is the
/// smallest in the history, it is what the evaluator gives at `θ`, and it is below the start.
#[test]
fn limits_return_the_best_point() {
    let p = plant();
    let (s, nominal) = passive(&p);
    let mut ev = Evaluator::new(&p.plant, &s).unwrap();
    let theta0 = s.theta_from_values(&nominal).unwrap();
    let j0 = ev.cost(&theta0).unwrap();
    let mut by_iterations = Settings::default();
    by_iterations.max_iterations = 3;
    let mut by_evaluations = Settings::default();
    by_evaluations.max_evaluations = 12;
    // A time limit of zero: spent before the first iteration, on any machine.
    let mut by_time = Settings::default();
    by_time.time_limit = Some(Duration::ZERO);
    let cases = [
        (by_iterations, Termination::MaxIterations),
        (by_evaluations, Termination::MaxEvaluations),
        (by_time, Termination::TimeLimit),
    ];
    for (st, want) in cases {
        let out = optimize(&mut ev, &theta0, &st).unwrap();
        assert_eq!(out.termination, want, "{out:?}");
        assert!(!out.termination.is_converged());
        let best = out
            .history
            .iter()
            .map(|h| h.cost)
            .fold(f64::INFINITY, f64::min);
        assert!(
            out.cost <= best * (1.0 + 1e-12),
            "{want:?}: {} vs best {best}",
            out.cost
        );
        assert!(out.cost < j0 || out.iterations == 0, "{want:?}");
        let again = ev.cost(&out.theta).unwrap();
        assert!((again - out.cost).abs() <= 1e-12 * again, "{want:?}");
        match want {
            Termination::MaxIterations => assert_eq!(out.iterations, 3),
            Termination::MaxEvaluations => assert!(out.evaluations <= 12),
            // No time for an iteration: the run returns its start, at the start's cost.
            Termination::TimeLimit => {
                assert_eq!(out.iterations, 0);
                assert_eq!(out.theta, theta0);
                assert_eq!(out.cost, j0);
            }
            _ => {}
        }
    }
}

/// Runs `f` on a worker thread and fails (instead of hanging the suite) if it takes longer than
/// `secs`.
fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(secs))
        .unwrap_or_else(|_| panic!("did not return within {secs} s"))
}

/// Padé orders beyond `shaping_filters::MAX_PADE_ORDER` (20) are meaningless (the `[N/N]`
/// coefficients span hundreds of decades); `build_plant` must reject them, quickly, or at least
/// return a finite plant — never hang in an eigenvalue iteration or panic.
#[test]
fn absurd_pade_orders_return_quickly() {
    for n in [20usize, 21, 40, 100] {
        let r = within(60, move || {
            let mut spec = PlantSpec::default();
            spec.road.pade_order = n;
            build_plant(&preset("full-car-8dof").unwrap(), &spec)
        });
        match r {
            Ok(p) => {
                println!("Padé {n}: accepted, {} states", p.plant.n_states());
                assert!(p.plant.a.iter().all(|v| v.is_finite()), "Padé {n}");
            }
            Err(e) => {
                println!("Padé {n}: rejected: {e}");
                assert!(n > 20, "Padé {n} rejected: {e}");
            }
        }
    }
}

/// One stability rule: near the stability boundary (the quarter car's spring driven to nearly
/// zero, where the body mode's eigenvalue `α ∝ k` crosses the numerical margin of
/// `structured_h2::stability`), the optimizer's cost is `+∞` exactly where the report refuses
/// the design as unstable, and both agree with `Evaluator::stability`.
#[test]
fn a_design_at_the_boundary_is_treated_the_same_by_optimizer_and_report() {
    let car = preset("quarter-car").unwrap();
    let p = build_plant(&car, &PlantSpec::default()).unwrap();
    let (s, nominal) = passive(&p);
    let mut ev = Evaluator::new(&p.plant, &s).unwrap();
    let (mut stable, mut unstable) = (0, 0);
    // k from 1e-12 to 1e-2 N/m with the nominal damper: the slow mode's abscissa is about
    // −k/c, the margin about 1e3 · n · ε · ‖Ac‖_F.
    for e in 0..=40 {
        let k = 10f64.powf(-12.0 + 0.25 * e as f64);
        let mut values = nominal.clone();
        values[0] = k;
        let theta = s.theta_from_values(&values).unwrap();
        let rule = ev.stability(&theta).unwrap();
        let cost = ev.cost(&theta).unwrap();
        let f = s.gain(&theta).unwrap();
        let rep = vehicle_models::report(&p, &f);
        let h2 = vehicle_models::closed_loop_h2(&p, &f).unwrap();
        assert_eq!(
            cost.is_finite(),
            rule.is_stable(),
            "k = {k:e}: {rule:?}, J = {cost}"
        );
        assert_eq!(
            rep.is_ok(),
            rule.is_stable(),
            "k = {k:e}: {rule:?}, {rep:?}"
        );
        assert_eq!(
            h2.is_finite(),
            rule.is_stable(),
            "k = {k:e}: {rule:?}, ‖H‖ = {h2}"
        );
        assert_eq!(
            vehicle_models::closed_loop_stability(&p, &f)
                .unwrap()
                .is_stable(),
            rule.is_stable()
        );
        if let Ok(r) = rep {
            assert!(
                (r.cost - cost).abs() <= 1e-10 * cost,
                "k = {k:e}: {} vs {cost}",
                r.cost
            );
            stable += 1;
        } else {
            unstable += 1;
        }
    }
    // The sweep crosses the boundary: both sides are reached.
    assert!(
        stable >= 5 && unstable >= 5,
        "{stable} stable, {unstable} unstable"
    );
}
