//! Plants with a measurement feedthrough `D22 ≠ 0` (the loop `u = F y` is algebraic: the
//! inerter as feedback on a relative acceleration): the cost against an independent
//! construction (the inerter in the mass matrix), the gradient and the variance gradients
//! against central finite differences on random plants, and ill-posed loops.

use crate::common::*;
use lti_core::{h2_norm_squared, nalgebra::DMatrix, GeneralizedPlant, StateSpace};
use proptest::prelude::*;
use structured_h2::{optimize, Evaluator, LinearStructure, Settings, Termination, Transform};

/// A random stable plant with `D22 ≠ 0` small enough (`‖F D22‖ ≤ ½` at the structure's start)
/// for a well-posed loop, and `B2` scaled so that `‖B2 Φ C2‖ ≤ ½` with `Φ = (I − F D22)⁻¹ F`.
fn random_case(seed: u64, d21: bool) -> (GeneralizedPlant, LinearStructure, Vec<f64>) {
    let mut r = rng(seed);
    let dims = random_dims(&mut r, 16);
    let mut plant = random_plant(&mut r, dims, d21);
    let (s, theta) = random_structure(&mut r, dims.nu, dims.ny, &[0, 1, 2]);
    let f = gain(&s, &theta);
    let mut d22 = randn(&mut r, dims.ny, dims.nu);
    let e = (&f * &d22).norm();
    if e > 0.5 {
        d22 *= 0.5 / e;
    }
    plant.d22 = d22;
    let phi = plant.effective_gain(&f).unwrap();
    let e = (&plant.b2 * &phi * &plant.c2).norm();
    if e > 0.5 {
        plant.b2 *= 0.5 / e;
    }
    (plant, s, theta)
}

fn check_gradient(seed: u64, d21: bool) {
    let (plant, s, theta) = random_case(seed, d21);
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let mut g = vec![0.0; theta.len()];
    let j = ev.cost_and_gradient(&theta, &mut g).unwrap();
    assert!(j.is_finite() && j > 0.0, "seed {seed}: J = {j}");
    // The cost is the H2 norm of lti-core's closed loop (which solves the loop itself).
    let cl = plant.close_static(&gain(&s, &theta)).unwrap();
    let j_ref = h2_norm_squared(&cl).unwrap();
    assert!(
        (j - j_ref).abs() <= 1e-9 * j_ref,
        "seed {seed}: {j} vs {j_ref}"
    );
    let (fd, hs) = fd_gradient(|t| ev.cost(t).unwrap(), &theta);
    assert_gradient_close(&g, &fd, &hs, j, &format!("seed {seed}, D22 ≠ 0, d21 {d21}"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::common::proptest_cases(32), ..ProptestConfig::default() })]

    /// `∂J/∂F = Pᵀ (∂J/∂Φ) Qᵀ` through the algebraic loop, with the structure's chain rule.
    #[test]
    fn gradient_with_d22_matches_fd(seed in any::<u64>()) {
        check_gradient(seed, false);
    }

    /// The same with measurement noise `D21 ≠ 0` (so `Bc = B1 + B2 Φ D21`).
    #[test]
    fn gradient_with_d22_and_d21_matches_fd(seed in any::<u64>()) {
        check_gradient(seed, true);
    }

    /// The variance gradient of extra outputs (the constrained solver's) through the loop.
    #[test]
    fn variance_gradient_with_d22_matches_fd(seed in any::<u64>()) {
        let (plant, s, theta) = random_case(seed, false);
        let mut r = rng(seed ^ 0x5eed);
        let cp = randn(&mut r, 2, plant.n_states());
        let dp = randn(&mut r, 2, plant.n_controls());
        let w = [0.7, 1.3];
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        let mut g = vec![0.0; theta.len()];
        let v = ev.weighted_output_variance_gradient(&theta, &cp, &dp, &w, &mut g).unwrap();
        let total = w[0] * v[0] + w[1] * v[1];
        let (fd, hs) = fd_gradient(
            |t| {
                let v = ev.output_variances(t, &cp, &dp).unwrap();
                w[0] * v[0] + w[1] * v[1]
            },
            &theta,
        );
        assert_gradient_close(&g, &fd, &hs, total, &format!("seed {seed}: variances"));
    }
}

/// The quarter car with an inerter `b` in parallel with its spring and damper.
/// Independent construction: the inerter in the mass matrix `[[ms + b, −b], [−b, mu + b]]`,
/// states `[zs, zu, vs, vu]`, road displacement `zr` as the white-velocity state; the cost is
/// body acceleration, 30 × deflection and 1e-3 kt × tyre deflection (the crate example's
/// weights).
fn inerter_quarter_car_reference(k: f64, c: f64, b: f64) -> f64 {
    let m = lti_core::nalgebra::dmatrix![MS + b, -b; -b, MU + b];
    let kk = lti_core::nalgebra::dmatrix![k, -k; -k, k + KT];
    let cc = lti_core::nalgebra::dmatrix![c, -c; -c, c];
    let minv = m.try_inverse().unwrap();
    let (mk, mc) = (-&minv * kk, -&minv * cc);
    let mut a = DMatrix::zeros(5, 5);
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    for i in 0..2 {
        for j in 0..2 {
            a[(2 + i, j)] = mk[(i, j)];
            a[(2 + i, 2 + j)] = mc[(i, j)];
        }
        // The tyre force kt zr acts on the unsprung mass.
        a[(2 + i, 4)] = minv[(i, 1)] * KT;
    }
    let mut b1 = DMatrix::zeros(5, 1);
    b1[(4, 0)] = 1.0;
    let mut c1 = DMatrix::zeros(3, 5);
    for j in 0..5 {
        c1[(0, j)] = a[(2, j)];
    }
    c1[(1, 0)] = 30.0;
    c1[(1, 1)] = -30.0;
    c1[(2, 1)] = 1e-3 * KT;
    c1[(2, 4)] = -1e-3 * KT;
    let sys = StateSpace::new(a, b1, c1, DMatrix::zeros(3, 1)).unwrap();
    h2_norm_squared(&sys).unwrap()
}

/// The same car as a feedback plant: the crate example's quarter car with a third measurement
/// `d̈ = v̇u − v̇s = −(kt/mu)(zu − zr) − u (1/ms + 1/mu)` (so `D22 = −(1/ms + 1/mu)`) and
/// `F = [k, c, b]`.
fn inerter_quarter_car() -> (GeneralizedPlant, LinearStructure) {
    let q = quarter_car();
    let mut c2 = DMatrix::zeros(3, 4);
    c2.rows_mut(0, 2).copy_from(&q.c2);
    // d = zu − zs = −x0, ḋ = vu − vs; d̈ = a_u − a_s.
    for j in 0..4 {
        c2[(2, j)] = q.a[(3, j)] - q.a[(1, j)];
    }
    let mut d22 = DMatrix::zeros(3, 1);
    d22[(2, 0)] = q.b2[(3, 0)] - q.b2[(1, 0)];
    let plant = GeneralizedPlant::new(
        q.a.clone(),
        q.b1.clone(),
        q.b2.clone(),
        q.c1.clone(),
        q.d11.clone(),
        q.d12.clone(),
        c2,
        DMatrix::zeros(3, 1),
        d22,
    )
    .unwrap();
    let mut s = LinearStructure::new(1, 3);
    s.add("k", Transform::Square, vec![(0, 0, 1.0)]).unwrap();
    s.add("c", Transform::Square, vec![(0, 1, 1.0)]).unwrap();
    s.add("b", Transform::Square, vec![(0, 2, 1.0)]).unwrap();
    (plant, s)
}

#[test]
fn inerter_as_feedback_equals_the_inerter_in_the_mass_matrix() {
    let (plant, s) = inerter_quarter_car();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    for (k, c, b) in [
        (2.0e4, 1.5e3, 0.0),
        (2.0e4, 1.5e3, 80.0),
        (1.2e4, 900.0, 300.0),
    ] {
        let theta = s.theta_from_values(&[k, c, b]).unwrap();
        let j = ev.cost(&theta).unwrap();
        let j_ref = inerter_quarter_car_reference(k, c, b);
        assert!(
            (j - j_ref).abs() <= 1e-10 * j_ref,
            "k {k}, c {c}, b {b}: {j} vs {j_ref}"
        );
    }
}

/// The best damper (and inerter) at a fixed spring rate `k` (N/m): `(J, [c, b])`.
fn best_at_fixed_spring(k: f64, with_inerter: bool) -> (f64, Vec<f64>) {
    let (plant, _) = inerter_quarter_car();
    let mut f0 = DMatrix::zeros(1, 3);
    f0[(0, 0)] = k;
    let mut s = LinearStructure::new(1, 3).with_offset(f0).unwrap();
    s.add("c", Transform::Square, vec![(0, 1, 1.0)]).unwrap();
    let start = if with_inerter {
        s.add("b", Transform::Square, vec![(0, 2, 1.0)]).unwrap();
        vec![1.5e3, 20.0]
    } else {
        vec![1.5e3]
    };
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let t = s.theta_from_values(&start).unwrap();
    let out = optimize(&mut ev, &t, &Settings::default()).unwrap();
    assert_eq!(out.termination, Termination::GradientTolerance);
    let v = s.values(&out.theta);
    // The optimum is an optimum of the independent (mass-matrix) model too.
    let j_ref = inerter_quarter_car_reference(k, v[0], if with_inerter { v[1] } else { 0.0 });
    assert!(
        (out.cost - j_ref).abs() <= 1e-9 * j_ref,
        "{} vs {j_ref}",
        out.cost
    );
    (out.cost, v)
}

#[test]
fn an_inerter_beats_the_best_damper_at_a_stiff_fixed_spring() {
    // With a spring stiffer than the comfort optimum the inerter lowers the body-mode
    // frequency: the best damper + inerter is strictly below the best damper alone.
    let (j_c, _) = best_at_fixed_spring(6.0e4, false);
    let (j_cb, v) = best_at_fixed_spring(6.0e4, true);
    assert!(v[1] > 1.0, "b = {} kg", v[1]);
    assert!(j_cb < 0.99 * j_c, "{j_cb} vs {j_c}");
}

#[test]
fn an_ill_posed_loop_is_an_infinite_cost_never_nan() {
    // y = x + u, u = f y: ill posed at f = 1 (I − F D22 = 0).
    let plant = GeneralizedPlant::new(
        lti_core::nalgebra::dmatrix![-1.0],
        lti_core::nalgebra::dmatrix![1.0],
        lti_core::nalgebra::dmatrix![1.0],
        lti_core::nalgebra::dmatrix![1.0],
        lti_core::nalgebra::dmatrix![0.0],
        lti_core::nalgebra::dmatrix![0.0],
        lti_core::nalgebra::dmatrix![1.0],
        lti_core::nalgebra::dmatrix![0.0],
        lti_core::nalgebra::dmatrix![1.0],
    )
    .unwrap();
    let mut s = LinearStructure::new(1, 1);
    s.add("f", Transform::Free, vec![(0, 0, 1.0)]).unwrap();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let mut g = vec![7.0];
    assert_eq!(ev.cost_and_gradient(&[1.0], &mut g).unwrap(), f64::INFINITY);
    assert_eq!(g, vec![0.0]);
    assert!(!ev.stability(&[1.0]).unwrap().is_stable());
    assert!(ev.report(&[1.0]).unwrap().output_rms[0].is_infinite());
    // Well posed next to it: Φ = f / (1 − f), Ac = −1 + Φ, J = 1 / (2 (1 − Φ)) for Φ < 1.
    for f in [-2.0, 0.0, 0.3] {
        let phi: f64 = f / (1.0 - f);
        let j = ev.cost(&[f]).unwrap();
        let exact = 1.0 / (2.0 * (1.0 - phi));
        assert!((j - exact).abs() <= 1e-14 * exact, "f {f}: {j} vs {exact}");
    }
    assert!(plant
        .effective_gain(&lti_core::nalgebra::dmatrix![1.0])
        .is_err());
}
