//! The optimizer reaches the tight gradient tolerance from the nominal design of every preset
//! (default settings, default cost weights), including operating points where the cost near the
//! optimum is only known to ~1e-12 relative (the approximate-Wolfe acceptance must cover that
//! round-off).

use structured_h2::{optimize, Evaluator, GainStructure, Settings, Termination};
use vehicle_models::{
    build_plant, passive_structure_default, preset, preset_list, PlantSpec, Symmetry,
};

fn run(name: &str, speed: f64) -> (Termination, usize, f64) {
    let car = preset(name).unwrap();
    let mut spec = PlantSpec::default();
    spec.road.speed = speed;
    let vp = build_plant(&car, &spec).unwrap();
    let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap();
    let theta0 = ps.nominal_theta().unwrap();
    let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
    let out = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    (out.termination, out.evaluations, out.cost)
}

/// Regression: at this speed the full car's cost near its optimum evaluates with ~2e-12
/// relative noise. With the approximate-Wolfe window at 1e-12 |J| the run ended in
/// `LineSearchFailed` at max |∂J/∂ξ| = 1.3e-6 (tolerance 1.3e-7); one of 3600 speeds of a
/// dense sweep hit it.
#[test]
fn full_car_converges_where_the_cost_is_noisy() {
    let (t, evals, _) = run("full-car-8dof", 8.034176160044456);
    assert_eq!(
        t,
        Termination::GradientTolerance,
        "after {evals} evaluations"
    );
    assert!(evals <= 30, "{evals} evaluations");
}

/// Every preset at 10 and 30 m/s converges from its nominal design.
#[test]
fn every_preset_converges_from_nominal() {
    for (name, _) in preset_list() {
        if name == "half-car-pitch" {
            continue; // its optimum at 10 m/s is on the boundary kr = 0: see below
        }
        for speed in [10.0, 30.0] {
            let (t, evals, j) = run(name, speed);
            assert_eq!(
                t,
                Termination::GradientTolerance,
                "{name} at {speed} m/s: J = {j} after {evals} evaluations"
            );
            assert!(evals <= 60, "{name} at {speed} m/s: {evals} evaluations");
        }
    }
}

/// The half car (pitch) at 10 m/s: the optimum drives the rear spring to zero, where the closed
/// loop gets an eigenvalue at 0 (the body pitching about the front axle) whose mode is nearly
/// uncontrollable, so `J` stays finite but its Lyapunov solve is ill-conditioned. BFGS on the
/// resulting noise could return a cost 3e-5 below what the balanced, independently computed
/// H2 norm gives at its own final point. The evaluator's numerical stability margin keeps the
/// iterates where `J` is accurate: the reported cost agrees with `lti_core::h2_norm` of the
/// final closed loop to 1e-7, and the rear spring still ends essentially at zero.
#[test]
fn boundary_optimum_reports_an_accurate_cost() {
    let car = preset("half-car-pitch").unwrap();
    let mut spec = PlantSpec::default();
    spec.road.speed = 10.0;
    let vp = build_plant(&car, &spec).unwrap();
    let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap();
    let theta0 = ps.nominal_theta().unwrap();
    let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
    let out = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    let f = ps.structure.gain(&out.theta).unwrap();
    let j_ref = lti_core::h2_norm(&vp.plant.close_static(&f).unwrap())
        .unwrap()
        .powi(2);
    assert!(
        (out.cost - j_ref).abs() <= 1e-7 * j_ref,
        "reported J = {} vs balanced H2² = {j_ref} ({:?})",
        out.cost,
        out.termination
    );
    let values = out.values(&ps.structure);
    assert!(values[2] < 1.0, "kr = {} N/m", values[2]);
    assert!(out.cost < ev.cost(&theta0).unwrap());
    // The run ends on the boundary and is reported as such, not as a line-search failure.
    assert_eq!(out.termination, Termination::StabilityBoundary);
    let st = structured_h2::ClosedLoopStability::stability(&mut ev, &out.theta).unwrap();
    println!(
        "end: kr = {:.3e} N/m, abscissa {:.3e}, margin {:.3e} 1/s, n = {}",
        values[2],
        st.abscissa,
        st.margin,
        vp.plant.n_states()
    );
    assert!(st.is_stable() && st.abscissa >= -structured_h2::driver::BOUNDARY_BAND * st.margin);
    // Why: with kf, cf, cr at the optimum, J decreases all the way as kr → 0 while the
    // closed loop's abscissa goes to 0 in proportion to kr (the pitch mode about the front
    // axle loses its spring): the infimum is at kr = 0, where the loop is marginal.
    let theta_of = |kr: f64| {
        let mut v = values.clone();
        v[2] = kr;
        ps.structure.theta_from_values(&v).unwrap()
    };
    let mut prev = (f64::INFINITY, f64::NEG_INFINITY);
    for kr in [1000.0, 100.0, 10.0, 1.0, 0.1, 0.01] {
        let t = theta_of(kr);
        let j = ev.cost(&t).unwrap();
        let a = ev.spectral_abscissa(&t).unwrap();
        println!(
            "kr = {kr:7} N/m: J = {j:.12}, abscissa {a:.3e} 1/s, abscissa / kr {:.3e}",
            a / kr
        );
        assert!(j < prev.0, "J must decrease as kr → 0: {j} at kr = {kr}");
        assert!(a < 0.0 && a > prev.1, "abscissa {a} at kr = {kr}");
        prev = (j, a);
    }
}
