//! CARE / LQR: closed forms, residuals, closed-loop stability and optimality.

use crate::common;

use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::{
    care, care_with_cross, care_with_options, lqr, solve_lyapunov, CareOptions, LtiError,
    StateSpace,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// ‖Aᵀ P + P A − (P B + N) R⁻¹ (Bᵀ P + Nᵀ) + Q‖_F relative to the terms' sizes.
fn residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let pbn = p * b + n;
    let rinv = r.clone().try_inverse().unwrap();
    let res = a.transpose() * p + p * a - &pbn * &rinv * pbn.transpose() + q;
    res.norm() / (2.0 * a.norm() * p.norm() + (&pbn * &rinv * pbn.transpose()).norm() + q.norm())
}

fn abscissa(m: &DMatrix<f64>) -> f64 {
    StateSpace::strictly_proper(
        m.clone(),
        DMatrix::zeros(m.nrows(), 0),
        DMatrix::zeros(0, m.nrows()),
    )
    .unwrap()
    .spectral_abscissa()
    .unwrap()
}

#[test]
fn scalar_care_matches_closed_form() {
    // ẋ = a x + b u: p = (a r + √(a² r² + b² q r)) / b², k = b p / r.
    for (a, b, q, r) in [
        (-1.0, 1.0, 1.0, 1.0),
        (2.0, 1.0, 1.0, 1.0),
        (0.0, 3.0, 2.0, 0.5),
        (5.0, 0.2, 10.0, 3.0),
        (-4.0, 2.0, 0.0, 1.0),
        (1.0, 1.0, 0.0, 1.0),
        (1e-3, 1e2, 1e-2, 1e-4),
    ] {
        let sol = care(&dmatrix![a], &dmatrix![b], &dmatrix![q], &dmatrix![r]).unwrap();
        let p = (a * r + (a * a * r * r + b * b * q * r).sqrt()) / (b * b);
        let k = b * p / r;
        let tol = 1e-10 * p.abs().max(1.0);
        assert!(
            (sol.p[(0, 0)] - p).abs() < tol,
            "a={a}: p {} vs {p}",
            sol.p[(0, 0)]
        );
        assert!(
            (sol.k[(0, 0)] - k).abs() < 1e-10 * k.abs().max(1.0),
            "a={a}: k"
        );
        let acl = a - b * k;
        assert!((sol.closed_loop_abscissa - acl).abs() < 1e-9 * acl.abs().max(1.0));
        assert!(sol.closed_loop_abscissa < 0.0);
        assert!(sol.residual < 1e-12, "residual {}", sol.residual);
    }
}

#[test]
fn double_integrator_lqr_closed_form() {
    let a = dmatrix![0.0, 1.0; 0.0, 0.0];
    let b = dmatrix![0.0; 1.0];
    let (k, p) = lqr(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]).unwrap();
    let s3 = 3f64.sqrt();
    let pe = dmatrix![s3, 1.0; 1.0, s3];
    assert!((&p - &pe).norm() < 1e-11, "P = {p}");
    assert!((&k - dmatrix![1.0, s3]).norm() < 1e-11, "K = {k}");
    // Closed loop s² + √3 s + 1: abscissa −√3/2.
    assert!((abscissa(&(&a - &b * &k)) + s3 / 2.0).abs() < 1e-10);
}

/// Random stabilizable problems (B full, so any A is stabilizable), some unstable A.
fn random_problem(
    rng: &mut ChaCha8Rng,
    n: usize,
    m: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let b = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
    let cq = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let q = cq.transpose() * &cq + DMatrix::identity(n, n) * 0.1;
    let cr = DMatrix::from_fn(m, m, |_, _| rng.random_range(-1.0..1.0));
    let r = cr.transpose() * &cr + DMatrix::identity(m, m);
    (a, b, q, r)
}

#[test]
fn random_care_residual_stability_and_optimality() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..12 {
        let n = 2 + case % 7;
        let m = 1 + case % 3;
        let (a, b, q, r) = random_problem(&mut rng, n, m);
        let sol = care(&a, &b, &q, &r).unwrap();
        let zero = DMatrix::zeros(n, m);
        let res = residual(&a, &b, &q, &r, &zero, &sol.p);
        assert!(res < 1e-12, "case {case}: residual {res}");
        assert!((&sol.p - sol.p.transpose()).norm() == 0.0, "P symmetric");
        let acl = &a - &b * &sol.k;
        let ab = abscissa(&acl);
        assert!(ab < 0.0 && (ab - sol.closed_loop_abscissa).abs() < 1e-9);
        // P ≥ 0 for Q ≥ 0: every eigenvalue nonnegative.
        let pe = sol.p.clone().symmetric_eigenvalues();
        assert!(pe.min() > -1e-10, "P not PSD: {pe}");
        // Optimality: the cost trace(X(K)) with (A−BK)ᵀX + X(A−BK) + Q + KᵀRK = 0 is minimal
        // at the LQR gain; perturbed stabilizing gains cost more.
        let cost = |k: &DMatrix<f64>| {
            let acl = &a - &b * k;
            let x = solve_lyapunov(&acl.transpose(), &(&q + k.transpose() * &r * k)).unwrap();
            x.trace()
        };
        let j0 = cost(&sol.k);
        assert!((j0 - sol.p.trace()).abs() < 1e-9 * j0.max(1.0));
        for _ in 0..3 {
            let dk = DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0)) * 1e-3;
            let k1 = &sol.k + dk;
            if abscissa(&(&a - &b * &k1)) < 0.0 {
                assert!(cost(&k1) >= j0 * (1.0 - 1e-12), "case {case}: not optimal");
            }
        }
    }
}

/// A stricter residual bound than the solver reaches ends in `NoConvergence`, carrying the very
/// residual (and iteration count) that the default solve reports; the reached bound itself is
/// accepted.
#[test]
fn residual_bound_below_what_is_reached_is_no_convergence() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut checked = 0;
    for case in 0..8 {
        let (n, m) = (3 + case % 5, 1 + case % 2);
        let (a, b, q, r) = random_problem(&mut rng, n, m);
        let sol = care(&a, &b, &q, &r).unwrap();
        if sol.residual == 0.0 {
            continue; // exact in floating point: no smaller bound to violate
        }
        checked += 1;
        let strict = CareOptions::default().max_residual(0.5 * sol.residual);
        match care_with_options(&a, &b, &q, &r, None, &strict) {
            Err(LtiError::NoConvergence {
                what,
                iterations,
                residual,
            }) => {
                assert!(what.contains("CARE"), "{what}");
                assert_eq!(residual, sol.residual, "case {case}");
                assert_eq!(iterations, sol.sign_iterations + sol.newton_steps);
                let msg = care_with_options(&a, &b, &q, &r, None, &strict)
                    .unwrap_err()
                    .to_string();
                assert!(msg.contains("did not converge"), "{msg}");
            }
            other => panic!("case {case}: expected NoConvergence, got {other:?}"),
        }
        let exact = CareOptions::default().max_residual(sol.residual);
        let again = care_with_options(&a, &b, &q, &r, None, &exact).unwrap();
        assert_eq!(again.p, sol.p);
    }
    assert!(
        checked >= 4,
        "only {checked} problems had a nonzero residual"
    );
}

/// Newton–Kleinman steps only ever lower the residual: without them the sign-function solution
/// comes back as it is (still stabilizing, residual no better than refined).
#[test]
fn refinement_steps_are_capped_and_only_lower_the_residual() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for case in 0..6 {
        let (n, m) = (2 + case, 1 + case % 3);
        let (a, b, q, r) = random_problem(&mut rng, n, m);
        let refined = care(&a, &b, &q, &r).unwrap();
        let raw = care_with_options(
            &a,
            &b,
            &q,
            &r,
            None,
            &CareOptions::default().max_newton_steps(0),
        )
        .unwrap();
        assert_eq!(raw.newton_steps, 0);
        assert!(refined.newton_steps <= CareOptions::default().max_newton_steps);
        assert!(raw.residual >= refined.residual, "case {case}");
        assert!(raw.closed_loop_abscissa < 0.0);
        assert!((&raw.p - &refined.p).norm() <= 1e-8 * refined.p.norm());
    }
}

#[test]
fn invalid_care_options_are_rejected_by_name() {
    let (a, b, q, r) = (dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![1.0]);
    for tol in [f64::NAN, -1e-9] {
        let opts = CareOptions::default().max_residual(tol);
        match care_with_options(&a, &b, &q, &r, None, &opts) {
            Err(LtiError::InvalidArgument { what, .. }) => {
                assert_eq!(what, "CareOptions::max_residual")
            }
            other => panic!("tol {tol}: expected InvalidArgument, got {other:?}"),
        }
    }
    // Infinity accepts any stabilizing solution (the scalar one here is exact anyway).
    let opts = CareOptions::default().max_residual(f64::INFINITY);
    let sol = care_with_options(&a, &b, &q, &r, None, &opts).unwrap();
    assert!((sol.p[(0, 0)] - (2f64.sqrt() - 1.0)).abs() < 1e-14);
}

#[test]
fn cross_term_matches_scalar_closed_form() {
    // Cost q x² + 2 s x u + r u² with ẋ = a x + b u: complete the square,
    // ã = a − b s / r, q̃ = q − s²/r, then the scalar formula.
    for (a, b, q, r, s) in [(1.0, 1.0, 2.0, 1.0, 0.5), (-2.0, 0.5, 1.0, 2.0, -0.3)] {
        let sol = care_with_cross(
            &dmatrix![a],
            &dmatrix![b],
            &dmatrix![q],
            &dmatrix![r],
            &dmatrix![s],
        )
        .unwrap();
        let at = a - b * s / r;
        let qt = q - s * s / r;
        let p = (at * r + (at * at * r * r + b * b * qt * r).sqrt()) / (b * b);
        assert!((sol.p[(0, 0)] - p).abs() < 1e-12 * p.max(1.0));
        assert!((sol.k[(0, 0)] - (b * p + s) / r).abs() < 1e-12 * p.max(1.0));
        let res = residual(
            &dmatrix![a],
            &dmatrix![b],
            &dmatrix![q],
            &dmatrix![r],
            &dmatrix![s],
            &sol.p,
        );
        assert!(res < 1e-13);
    }
    // Matrix case: residual of the full equation with N and a stable closed loop.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (a, b, q, r) = random_problem(&mut rng, 5, 2);
    let nn = DMatrix::from_fn(5, 2, |_, _| rng.random_range(-0.2..0.2));
    let sol = care_with_cross(&a, &b, &q, &r, &nn).unwrap();
    assert!(residual(&a, &b, &q, &r, &nn, &sol.p) < 1e-12);
    assert!(abscissa(&(&a - &b * &sol.k)) < 0.0);
}

#[test]
fn unstable_plant_is_stabilized_and_mirror_poles_appear() {
    // Q = 0 with unstable A: the optimal closed loop mirrors the unstable poles.
    let a = dmatrix![1.0, 0.0; 0.0, 2.0];
    let b = dmatrix![1.0; 1.0];
    let sol = care(&a, &b, &DMatrix::zeros(2, 2), &dmatrix![1.0]).unwrap();
    let acl = &a - &b * &sol.k;
    let mut eig: Vec<f64> = acl.complex_eigenvalues().iter().map(|z| z.re).collect();
    eig.sort_by(f64::total_cmp);
    assert!(
        (eig[0] + 2.0).abs() < 1e-9 && (eig[1] + 1.0).abs() < 1e-9,
        "{eig:?}"
    );
}

#[test]
fn unstabilizable_pair_has_no_stabilizing_solution() {
    // Second state unstable and not reached by B.
    let a = dmatrix![-1.0, 0.0; 0.0, 1.0];
    let b = dmatrix![1.0; 0.0];
    let err = care(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]).unwrap_err();
    assert!(
        matches!(err, LtiError::NoStabilizingSolution { .. }),
        "{err}"
    );
}

#[test]
fn imaginary_axis_hamiltonian_eigenvalues_are_reported() {
    // Undamped oscillator not reached by B and not seen by Q: eigenvalues ±j of H.
    let a = dmatrix![0.0, 1.0; -1.0, 0.0];
    let b = dmatrix![0.0; 0.0];
    let err = care(&a, &b, &DMatrix::zeros(2, 2), &dmatrix![1.0]).unwrap_err();
    assert!(
        matches!(err, LtiError::NoStabilizingSolution { .. }),
        "{err}"
    );
    // Integrator with Q = 0: H has a double eigenvalue at 0.
    let err = care(
        &dmatrix![0.0],
        &dmatrix![1.0],
        &dmatrix![0.0],
        &dmatrix![1.0],
    )
    .unwrap_err();
    assert!(
        matches!(err, LtiError::NoStabilizingSolution { .. }),
        "{err}"
    );
}

#[test]
fn rank_deficient_q_and_badly_scaled_weights() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // Q = cᵀc of rank one, A with unstable modes; (A, c) generic so detectable.
    for n in [3, 6, 10] {
        let (mut a, b, _, r) = random_problem(&mut rng, n, 1);
        a += DMatrix::identity(n, n) * 0.5;
        let c = DMatrix::from_fn(1, n, |_, _| rng.random_range(-1.0..1.0));
        let q = c.transpose() * &c;
        let sol = care(&a, &b, &q, &r).unwrap();
        let res = residual(&a, &b, &q, &r, &DMatrix::zeros(n, 1), &sol.p);
        assert!(res < 1e-11, "n {n}: residual {res}");
        assert!(abscissa(&(&a - &b * &sol.k)) < 0.0);
    }
    // Oscillator at 10 Hz with cheap control and a heavy position weight.
    let w = 2.0 * std::f64::consts::PI * 10.0;
    let a = dmatrix![0.0, 1.0; -w * w, -0.1 * w];
    let b = dmatrix![0.0; 1.0];
    for (qw, r) in [(1e6, 1e-6), (1e-6, 1e6), (1.0, 1e-10)] {
        let q = dmatrix![qw, 0.0; 0.0, 0.0];
        let rr = dmatrix![r];
        let sol = care(&a, &b, &q, &rr).unwrap();
        let res = residual(&a, &b, &q, &rr, &DMatrix::zeros(2, 1), &sol.p);
        assert!(res < 1e-11, "q {qw} r {r}: residual {res}");
        // Scalar-input closed form for the position gain of an oscillator with Q = diag(q, 0):
        // k₁ = √(ω⁴ + q/r) − ω².
        let k1 = (w.powi(4) + qw / r).sqrt() - w * w;
        assert!(
            (sol.k[(0, 0)] - k1).abs() < 1e-8 * k1.abs().max(1.0),
            "k1 {} vs {k1}",
            sol.k[(0, 0)]
        );
    }
}

mod prop {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(24)))]
        /// Random problems with Q > 0 and R > 0: small residual, stable closed loop, P symmetric
        /// positive definite, and the LQR cost identity trace(X(K)) = trace(P) from an
        /// independent Lyapunov solve.
        ///
        /// A random single-input B sometimes leaves an unstable mode of A nearly uncontrollable,
        /// and then P is huge and ill-conditioned (measured over 20 000 seeds: 89 cases with
        /// ‖P‖ > 1e5 ‖Q‖, up to 3e10, where scipy's `solve_continuous_are` has relative
        /// residuals up to 2.5e-6). Those cases are held to the solver's documented acceptance
        /// residual (1e-8) only, and an error is allowed only when the pair is nearly
        /// unstabilizable (PBH distance < 1e-3; the two errors in the 20 000 had 1.3e-4 and
        /// 2.7e-5). Well-conditioned cases (‖P‖ ≤ 1e5 ‖Q‖) had residuals ≤ 4.1e-12 and
        /// ‖X − P‖ ≤ 1.5e-9 ‖P‖ there, checked here against 1e-11 and 1e-8.
        #[test]
        fn care_random_problems(seed in any::<u64>(), n in 1usize..=6, m in 1usize..=3) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (a, b, q, r) = random_problem(&mut rng, n, m);
            let sol = match care(&a, &b, &q, &r) {
                Ok(sol) => sol,
                Err(e) => {
                    let d = pbh_distance(&a, &b);
                    prop_assert!(d < 1e-3, "error on a stabilizable pair (PBH {d:e}): {e}");
                    return Ok(());
                }
            };
            let well = sol.p.norm() <= 1e5 * q.norm();
            let res = residual(&a, &b, &q, &r, &DMatrix::zeros(n, m), &sol.p);
            prop_assert!(res < if well { 1e-11 } else { 1e-8 }, "residual {res}");
            let acl = &a - &b * &sol.k;
            prop_assert!(abscissa(&acl) < 0.0);
            prop_assert!(sol.p.clone().symmetric_eigenvalues().min() > 0.0);
            if well {
                let x = solve_lyapunov(&acl.transpose(), &(&q + sol.k.transpose() * &r * &sol.k))
                    .unwrap();
                prop_assert!((&x - &sol.p).norm() < 1e-8 * sol.p.norm().max(1.0));
            }
        }
    }

    /// Smallest singular value of `[A − λI, B]` over the eigenvalues `λ` of `A` with
    /// `Re λ ≥ 0` (the PBH distance to an unstabilizable pair; `∞` when `A` is stable).
    fn pbh_distance(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        use lti_core::nalgebra::Complex;
        let (n, m) = (a.nrows(), b.ncols());
        let mut best = f64::INFINITY;
        for lam in a.complex_eigenvalues().iter().filter(|l| l.re >= 0.0) {
            let pbh = DMatrix::<Complex<f64>>::from_fn(n, n + m, |i, j| {
                if j < n {
                    Complex::new(a[(i, j)], 0.0)
                        - if i == j { *lam } else { Complex::new(0.0, 0.0) }
                } else {
                    Complex::new(b[(i, j - n)], 0.0)
                }
            });
            best = best.min(pbh.singular_values().min());
        }
        best
    }
}
