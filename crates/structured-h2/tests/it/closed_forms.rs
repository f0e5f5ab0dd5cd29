//! Closed forms: the scalar plant with known optimal static gain, the double-integrator LQR,
//! and the cost against `lti_core::h2_norm` of the closed loop (an independent path).

use crate::common::*;
use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::GeneralizedPlant;
use proptest::prelude::*;
use structured_h2::{
    optimize, Evaluator, FullStaticOutputFeedback, GainStructure, LinearStructure, Settings,
    Termination, Transform,
};

/// `ẋ = a x + w + u, z = [x; ρ u], y = x, u = f x`.
///
/// Closed loop `ẋ = (a + f) x + w`, so `L = −1 / (2(a + f))` and
/// `J(f) = trace(Cc L Ccᵀ) = (1 + ρ² f²) / (−2(a + f))` for `a + f < 0`.
/// `dJ/df = 0 ⇔ 2ρ² f (a + f) = 1 + ρ² f² ⇔ ρ² f² + 2 ρ² a f − 1 = 0`, whose stabilizing root is
/// `f* = −a − √(a² + 1/ρ²)`; this is the LQR gain `−P/ρ²` with `2aP − P²/ρ² + 1 = 0`,
/// `P = ρ²(a + √(a² + 1/ρ²))`, and `J(f*) = P` (`B1 = 1`).
pub fn scalar_plant(a: f64, rho: f64) -> GeneralizedPlant {
    GeneralizedPlant::from_eq14(
        dmatrix![a],
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![1.0; 0.0],
        dmatrix![0.0; rho],
        dmatrix![1.0],
    )
    .unwrap()
}

pub fn scalar_structure() -> LinearStructure {
    let mut s = LinearStructure::new(1, 1);
    s.add("f", Transform::Free, vec![(0, 0, 1.0)]).unwrap();
    s
}

pub fn scalar_cost(a: f64, rho: f64, f: f64) -> f64 {
    (1.0 + rho * rho * f * f) / (-2.0 * (a + f))
}

pub fn scalar_optimum(a: f64, rho: f64) -> (f64, f64) {
    let root = (a * a + 1.0 / (rho * rho)).sqrt();
    (-a - root, rho * rho * (a + root))
}

#[test]
fn scalar_cost_and_gradient_closed_form() {
    for &(a, rho) in &[(-1.0, 1.0), (0.5, 0.3), (2.0, 2.0)] {
        let plant = scalar_plant(a, rho);
        let s = scalar_structure();
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        for &f in &[-a - 0.1, -a - 1.0, -a - 7.0] {
            let mut g = [0.0];
            let j = ev.cost_and_gradient(&[f], &mut g).unwrap();
            let jx = scalar_cost(a, rho, f);
            // dJ/df = [2ρ²f(−2(a+f)) + 2(1+ρ²f²)] / (4(a+f)²)
            let gx = (2.0 * rho * rho * f * (-2.0 * (a + f)) + 2.0 * (1.0 + rho * rho * f * f))
                / (4.0 * (a + f) * (a + f));
            assert!((j - jx).abs() <= 1e-12 * jx, "J {j} vs {jx}");
            assert!(
                (g[0] - gx).abs() <= 1e-10 * (1.0 + gx.abs()),
                "g {} vs {gx}",
                g[0]
            );
            let rep = ev.report(&[f]).unwrap();
            // Output RMS: √L and ρ|f|√L.
            let l = -1.0 / (2.0 * (a + f));
            assert!((rep.output_rms[0] - l.sqrt()).abs() < 1e-12 * l.sqrt());
            assert!((rep.output_rms[1] - rho * f.abs() * l.sqrt()).abs() < 1e-12);
            assert!((rep.h2_norm - jx.sqrt()).abs() < 1e-12 * jx.sqrt());
            assert!((rep.abscissa - (a + f)).abs() < 1e-14);
            // Extra physical outputs: u itself (Cp = 0, Dp = 1) has RMS |f| √L.
            let rms = ev
                .output_rms(&[f], &dmatrix![0.0; 1.0], &dmatrix![1.0; 0.0])
                .unwrap();
            assert!((rms[0] - f.abs() * l.sqrt()).abs() < 1e-12);
            assert!((rms[1] - l.sqrt()).abs() < 1e-12);
        }
        assert_eq!(ev.cost(&[-a + 0.5]).unwrap(), f64::INFINITY);
    }
}

#[test]
fn scalar_optimizer_reaches_optimal_gain() {
    for &(a, rho) in &[(-1.0, 1.0), (0.5, 0.3), (2.0, 2.0), (-3.0, 10.0)] {
        let plant = scalar_plant(a, rho);
        let s = scalar_structure();
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        let (fstar, jstar) = scalar_optimum(a, rho);
        let out = optimize(&mut ev, &[-a - 0.05], &Settings::default()).unwrap();
        assert_eq!(out.termination, Termination::GradientTolerance, "{out:?}");
        assert!(
            (out.theta[0] - fstar).abs() <= 1e-6 * fstar.abs(),
            "{} vs {fstar}",
            out.theta[0]
        );
        assert!((out.cost - jstar).abs() <= 1e-12 * jstar);
    }
}

/// Double integrator `ẋ1 = x2, ẋ2 = u + w`, `z = [√q1 x1; √q2 x2; r u]`, state feedback.
///
/// CARE `AᵀP + PA − P B Bᵀ P / r² + Q = 0` with `A = [0 1; 0 0]`, `B = [0; 1]` gives, entry by
/// entry: (1,1) `p12² = q1 r²`; (1,2) `p11 = p12 p22 / r²`; (2,2) `p22² = r² (q2 + 2 p12)`.
/// LQR gain `F = −[p12, p22] / r²`, optimal `J = B1ᵀ P B1 = p22`.
#[test]
fn state_feedback_converges_to_lqr_double_integrator() {
    for &(q1, q2, r) in &[(1.0, 1.0, 1.0), (4.0, 0.5, 0.3), (100.0, 2.0, 3.0)] {
        let plant = GeneralizedPlant::from_eq14(
            dmatrix![0.0, 1.0; 0.0, 0.0],
            dmatrix![0.0; 1.0],
            dmatrix![0.0; 1.0],
            dmatrix![f64::sqrt(q1), 0.0; 0.0, f64::sqrt(q2); 0.0, 0.0],
            dmatrix![0.0; 0.0; r],
            DMatrix::identity(2, 2),
        )
        .unwrap();
        let r2 = r * r;
        let p12 = (q1 * r2).sqrt();
        let p22 = (r2 * (q2 + 2.0 * p12)).sqrt();
        let f_lqr = [-p12 / r2, -p22 / r2];
        let s = FullStaticOutputFeedback::state_feedback(2, 1);
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        let out = optimize(&mut ev, &[-1.0, -1.0], &Settings::default()).unwrap();
        assert!(out.termination.is_converged(), "{:?}", out.termination);
        for i in 0..2 {
            assert!(
                (out.theta[i] - f_lqr[i]).abs() <= 1e-6 * f_lqr[i].abs(),
                "F {:?} vs LQR {f_lqr:?}",
                out.theta
            );
        }
        assert!(
            (out.cost - p22).abs() <= 1e-10 * p22,
            "J {} vs {p22}",
            out.cost
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::common::proptest_cases(24), ..ProptestConfig::default() })]

    /// J from the evaluator equals ‖H‖₂² of `lti_core`'s closed loop (`close_static`, `h2_norm`)
    /// and the output RMS values add up to J.
    #[test]
    fn cost_matches_lti_core_h2_norm(seed in any::<u64>(), d21 in any::<bool>()) {
        let mut r = rng(seed);
        let dims = random_dims(&mut r, 20);
        let mut plant = random_plant(&mut r, dims, d21);
        let (s, theta) = random_structure(&mut r, dims.nu, dims.ny, &[0, 1, 2]);
        let f = s.gain(&theta).unwrap();
        make_stabilizing(&mut plant, &f);
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        let j = ev.cost(&theta).unwrap();
        let h = lti_core::h2_norm(&plant.close_static(&f).unwrap()).unwrap();
        prop_assert!((j.sqrt() - h).abs() <= 1e-9 * h, "{} vs {}", j.sqrt(), h);
        let rep = ev.report(&theta).unwrap();
        let sum: f64 = rep.output_rms.iter().map(|v| v * v).sum();
        prop_assert!((sum - j).abs() <= 1e-10 * j);
        // cost after cost_and_gradient at the same point is the same number.
        let mut g = vec![0.0; theta.len()];
        prop_assert_eq!(ev.cost_and_gradient(&theta, &mut g).unwrap(), j);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::common::proptest_cases(24), ..ProptestConfig::default() })]

    /// Full-state feedback (`C2 = I`) with `z = [C1q x; R½ u]` (so `D12ᵀ C1 = 0`,
    /// `D12ᵀ D12 = R > 0`): BFGS from `F = 0` converges to the LQR gain `−R⁻¹ B2ᵀ P` from
    /// `lti_core::riccati::lqr`, and `J` to `trace(B1ᵀ P B1)`.
    ///
    /// The gain is checked in the metric the cost gives it: for LQR,
    /// `J(F) − J* = trace((F − F*)ᵀ R (F − F*) X_F)` exactly, with `X_F` the closed-loop
    /// controllability Gramian. A cost converged to `ε J*` therefore pins `F` only to
    /// `|F − F*| ≲ √(ε J* / (λmin(R) λmin(X_F)))`, which for nearly flat directions is looser
    /// than a fixed relative bound: a fixed `1e-5 max|K|` failed for seed 6095252167928086196
    /// (found by a CI run; not a regression: older revisions fail it too). The check below
    /// passed 3000 cases in one local run.
    #[test]
    fn state_feedback_converges_to_lqr_random(seed in any::<u64>()) {
        use rand::Rng;
        let mut r = rng(seed);
        let n = r.random_range(2..=6);
        let m = r.random_range(1..=2);
        // B1 of full rank: L is then well conditioned and J determines F (with a rank-deficient
        // B1 the cost is nearly flat in some directions of F and only J is a sharp oracle).
        let a = stable_a(&mut r, n);
        let b1 = randn(&mut r, n, n) * 0.5 + DMatrix::identity(n, n);
        let b2 = randn(&mut r, n, m);
        let c1q = randn(&mut r, n, n) + DMatrix::identity(n, n);
        let rh = randn(&mut r, m, m) * 0.5 + DMatrix::identity(m, m);
        let mut c1 = DMatrix::zeros(n + m, n);
        c1.view_mut((0, 0), (n, n)).copy_from(&c1q);
        let mut d12 = DMatrix::zeros(n + m, m);
        d12.view_mut((n, 0), (m, m)).copy_from(&rh);
        let q = c1q.transpose() * &c1q;
        let rr = rh.transpose() * &rh;
        let (k, p) = lti_core::riccati::lqr(&a, &b2, &q, &rr).unwrap();
        let jstar = (b1.transpose() * &p * &b1).trace();
        let (a0, b10, b20) = (a.clone(), b1.clone(), b2.clone());
        let plant = GeneralizedPlant::from_eq14(a, b1, b2, c1, d12, DMatrix::identity(n, n))
            .unwrap();
        let s = FullStaticOutputFeedback::state_feedback(n, m);
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        let out = optimize(&mut ev, &vec![0.0; n * m], &Settings::default()).unwrap();
        prop_assert!(
            out.termination.is_converged() || out.termination == Termination::RelativeDecrease,
            "{:?}", out.termination
        );
        prop_assert!((out.cost - jstar).abs() <= 1e-10 * jstar, "J {} vs {} ({:?}, {} it)", out.cost, jstar, out.termination, out.iterations);
        // The exact cost difference of the gain error, from an independent Lyapunov solve.
        let gain = s.gain(&out.theta).unwrap();
        let d = &gain + &k;
        let x_f = lti_core::solve_lyapunov(&(&a0 + &b20 * &gain), &(&b10 * b10.transpose()))
            .unwrap();
        let dj = (d.transpose() * &rr * &d * &x_f).trace();
        prop_assert!(
            dj >= -1e-12 * jstar && dj <= 1e-9 * jstar,
            "J(F) − J* = {dj:e} (J* = {jstar}): F {} vs −K {}", gain, -&k
        );
        // What that bound implies entry by entry.
        let lam = rr.clone().symmetric_eigenvalues().min() * x_f.clone().symmetric_eigenvalues().min();
        let bound = (1e-9 * jstar / lam).sqrt() + 1e-12 * k.amax();
        prop_assert!(d.amax() <= bound, "|F + K| = {:e} > {bound:e}", d.amax());
    }
}
