//! Numerical robustness of the Schur/Lyapunov/H2 chain on hard matrices.
//!
//! Complements `schur.rs` and `lyapunov.rs` (which cover plain Schur on zero, diagonal,
//! triangular, Jordan, badly scaled and nearly unstable matrices and the plain/balanced
//! Lyapunov residual on a badly scaled one) with:
//! - the same structured matrices through the *balanced* factorization and through the
//!   Lyapunov solvers (closed forms or the Kronecker reference);
//! - the H2 norm of badly scaled systems (a state similarity must not change it) with and
//!   without balancing;
//! - nearly unstable and marginal systems: the H2 norm is the closed form, `+∞`, or a clear
//!   error (`SingularLyapunov`, `NonFinite` for an overflowing Gramian), never NaN or negative.

use crate::common;
use approx::{abs_diff_eq, relative_eq};

use lti_core::nalgebra::{dmatrix, DMatrix, DVector};
use lti_core::{h2_norm_squared, solve_lyapunov, LtiError, RealSchur, SchurOptions, StateSpace};

const EPS: f64 = f64::EPSILON;

/// `‖A − D U T Uᵀ D⁻¹‖ / ‖A‖` and `‖UᵀU − I‖`, the backward error of a (balanced) factorization.
fn backward(a: &DMatrix<f64>, s: &RealSchur) -> (f64, f64) {
    let n = a.nrows();
    let d = DMatrix::from_diagonal(&DVector::from_column_slice(s.scaling()));
    let dinv = DMatrix::from_diagonal(&DVector::from_iterator(
        n,
        s.scaling().iter().map(|v| 1.0 / v),
    ));
    let recon = &d * s.u() * s.t() * s.u().transpose() * &dinv;
    let an = a.norm().max(f64::MIN_POSITIVE);
    let orth = (s.u().transpose() * s.u() - DMatrix::identity(n, n)).norm();
    ((a - recon).norm() / an, orth)
}

fn both(a: &DMatrix<f64>) -> [RealSchur; 2] {
    [
        RealSchur::new(a).unwrap(),
        RealSchur::with_options(a, SchurOptions::balanced(true)).unwrap(),
    ]
}

fn diag(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_column_slice(v))
}

#[test]
fn balanced_schur_on_structured_matrices() {
    let mut rng = common::rng(81);
    let mut cases: Vec<(&str, DMatrix<f64>)> = vec![
        ("zero", DMatrix::zeros(5, 5)),
        ("diagonal", diag(&[-1.0, -1e-8, -1e8, 3.0, 0.0])),
    ];
    let mut tri = common::uniform(&mut rng, 7, 7);
    for j in 0..7 {
        for i in j + 1..7 {
            tri[(i, j)] = 0.0;
        }
    }
    cases.push(("triangular", tri));
    let mut jordan = DMatrix::<f64>::identity(6, 6) * -2.0;
    for i in 0..5 {
        jordan[(i, i + 1)] = 1.0;
    }
    cases.push(("jordan", jordan));
    // Graded: entries 1e-8..1e8 (a_ij = m_ij 10^(i-j) scaled), eigenvalues those of m.
    let m = common::stable(&mut rng, 9, 1);
    let graded = DMatrix::from_fn(9, 9, |i, j| {
        m[(i, j)] * 10f64.powi(2 * (i as i32 - j as i32))
    });
    cases.push(("graded 1e-16..1e16", graded));
    for (name, a) in &cases {
        let n = a.nrows();
        for s in both(a) {
            let (e, o) = backward(a, &s);
            assert!(e <= 100.0 * n as f64 * EPS, "{name}: backward error {e:e}");
            assert!(o <= 50.0 * n as f64 * EPS, "{name}: ‖UᵀU − I‖ = {o:e}");
            assert!(s
                .eigenvalues()
                .iter()
                .all(|z| z.re.is_finite() && z.im.is_finite()));
            let tr: f64 = s.eigenvalues_re().iter().sum();
            assert!(
                (tr - a.trace()).abs() <= 1e-12 * a.norm().max(1.0) * n as f64,
                "{name}: trace {tr} vs {}",
                a.trace()
            );
        }
    }
    // The diagonal case is already balanced: scaling stays exactly one.
    let s = RealSchur::new_balanced(&cases[1].1).unwrap();
    assert!(s.is_balanced());
    let mut e: Vec<f64> = s.eigenvalues_re().to_vec();
    e.sort_by(f64::total_cmp);
    assert_eq!(e, vec![-1e8, -1.0, -1e-8, 0.0, 3.0]);
}

#[test]
fn lyapunov_on_zero_and_marginal_matrices_is_singular() {
    // λ_i + λ_j = 0 for the zero matrix and for a zero eigenvalue anywhere; both solvers, both
    // factorizations.
    for a in [
        DMatrix::<f64>::zeros(4, 4),
        diag(&[-1.0, 0.0, -2.0]),
        dmatrix![0.0, 1.0; 0.0, 0.0], // double integrator (Jordan block at 0)
        dmatrix![0.0, 5.0; -5.0, 0.0], // undamped oscillator ±5i
        dmatrix![-1e-300, 0.0; 0.0, -1.0], // λ ~ −1e-300: below n ε ‖T‖
    ] {
        let n = a.nrows();
        for s in both(&a) {
            for r in [
                s.solve_lyapunov(&DMatrix::identity(n, n)),
                s.solve_lyapunov_adjoint(&DMatrix::identity(n, n)),
            ] {
                assert!(
                    matches!(r, Err(LtiError::SingularLyapunov { .. })),
                    "{a}: {r:?}"
                );
            }
        }
    }
}

#[test]
fn lyapunov_on_diagonal_matches_closed_form() {
    // A = diag(a_i): X_ij = −Q_ij / (a_i + a_j), including a spread 1e-6..1e6.
    let a = [-1e-6, -1e-3, -1.0, -7.0, -1e4, -1e6];
    let n = a.len();
    let mut rng = common::rng(5);
    let q = common::psd(&mut rng, n, n);
    let exact = DMatrix::from_fn(n, n, |i, j| -q[(i, j)] / (a[i] + a[j]));
    for s in both(&diag(&a)) {
        for x in [
            s.solve_lyapunov(&q).unwrap(),
            s.solve_lyapunov_adjoint(&q).unwrap(),
        ] {
            // componentwise: each entry to ~machine precision
            for i in 0..n {
                for j in 0..n {
                    let e = (x[(i, j)] - exact[(i, j)]).abs() / exact[(i, j)].abs();
                    assert!(e < 1e-13, "X[{i},{j}] = {} vs {}", x[(i, j)], exact[(i, j)]);
                }
            }
        }
    }
}

/// A known limit of the normwise singularity test (`|λi + λj| ≤ n ε ‖T‖_F`): eigenvalues
/// spanning 1e-8..1e8 make the operator's normwise condition number ~1e16, and the equation is
/// reported singular even though it is diagonal and exactly solvable componentwise.
#[test]
fn stiff_spread_beyond_1e16_is_reported_singular() {
    let a = diag(&[-1e-8, -1.0, -1e8]);
    for s in both(&a) {
        match s.solve_lyapunov(&DMatrix::identity(3, 3)) {
            Err(LtiError::SingularLyapunov { sum, tol, .. }) => assert!(sum <= tol),
            other => panic!("expected SingularLyapunov, got {other:?}"),
        }
    }
}

#[test]
fn lyapunov_on_triangular_and_jordan_matches_kronecker() {
    let mut rng = common::rng(17);
    let mut cases = Vec::new();
    for n in [3usize, 6] {
        let mut t = common::uniform(&mut rng, n, n);
        for j in 0..n {
            t[(j, j)] = -0.2 - (j as f64);
            for i in j + 1..n {
                t[(i, j)] = 0.0;
            }
        }
        cases.push(t);
    }
    for n in [2usize, 4, 7] {
        // Jordan block at −0.5 (defective: one eigenvector), and its transpose.
        let mut j = DMatrix::<f64>::identity(n, n) * -0.5;
        for i in 0..n - 1 {
            j[(i, i + 1)] = 1.0;
        }
        cases.push(j.transpose());
        cases.push(j);
    }
    for a in &cases {
        let n = a.nrows();
        let q = common::psd(&mut rng, n, 2) + DMatrix::identity(n, n);
        let xref = common::kron_lyapunov(a, &q);
        let kref = common::kron_lyapunov(&a.transpose(), &q);
        for s in both(a) {
            let x = s.solve_lyapunov(&q).unwrap();
            let k = s.solve_lyapunov_adjoint(&q).unwrap();
            assert!(
                abs_diff_eq!(x, xref, epsilon = 1e-10 * xref.amax()),
                "{a}: {x} vs {xref}"
            );
            assert!(
                abs_diff_eq!(k, kref, epsilon = 1e-10 * kref.amax()),
                "{a}: {k} vs {kref}"
            );
        }
    }
    // 2x2 Jordan block closed form: A = [−a 1; 0 −a], Q = I:
    // X = [ (2a² + 1)/(4a³)  1/(4a²) ; 1/(4a²)  1/(2a) ]
    for a in [1e-3, 0.5, 2.0, 1e3] {
        let x = solve_lyapunov(&dmatrix![-a, 1.0; 0.0, -a], &DMatrix::identity(2, 2)).unwrap();
        let want = dmatrix![(2.0 * a * a + 1.0) / (4.0 * a * a * a), 1.0 / (4.0 * a * a);
                            1.0 / (4.0 * a * a), 1.0 / (2.0 * a)];
        assert!(
            abs_diff_eq!(x, want, epsilon = 1e-12 * want.amax()),
            "a = {a}: {x} vs {want}"
        );
    }
}

/// A badly scaled realization (`T M T⁻¹`, entries 1e-8..1e8) of the same transfer function has
/// the same H2 norm. Measured: the unbalanced factorization loses digits in the small Gramian
/// entries and with them the trace `C P Cᵀ` of eq. (19) (relative errors 7e-8, 3e-4, ... for
/// n = 4, 12, 28); balanced it stays near ε — which is why `h2_norm*` balance.
#[test]
fn h2_norm_is_invariant_under_bad_state_scaling() {
    let mut rng = common::rng(2027);
    for n in [4usize, 12, 28] {
        let m = common::stable(&mut rng, n, 1);
        let b = common::uniform(&mut rng, n, 2);
        let c = common::uniform(&mut rng, 3, n);
        let reference =
            h2_norm_squared(&StateSpace::strictly_proper(m.clone(), b.clone(), c.clone()).unwrap())
                .unwrap();
        let d: Vec<f64> = (0..n)
            .map(|k| 10f64.powf(-4.0 + 8.0 * k as f64 / (n - 1) as f64))
            .collect();
        let a = DMatrix::from_fn(n, n, |i, j| d[i] * m[(i, j)] / d[j]);
        let bs = DMatrix::from_fn(n, 2, |i, j| d[i] * b[(i, j)]);
        let cs = DMatrix::from_fn(3, n, |i, j| c[(i, j)] / d[j]);
        let library = h2_norm_squared(
            &StateSpace::strictly_proper(a.clone(), bs.clone(), cs.clone()).unwrap(),
        )
        .unwrap();
        let trace_with = |s: RealSchur| {
            let p = s.solve_lyapunov(&(&bs * bs.transpose())).unwrap();
            (&cs * p * cs.transpose()).trace()
        };
        let plain = trace_with(RealSchur::new(&a).unwrap());
        let balanced = trace_with(RealSchur::new_balanced(&a).unwrap());
        let rel = |x: f64| (x - reference).abs() / reference;
        println!(
            "n = {n}: H2² relative error unbalanced {:.2e}, balanced {:.2e}, h2_norm_squared {:.2e}",
            rel(plain),
            rel(balanced),
            rel(library)
        );
        assert!(
            relative_eq!(balanced, reference, max_relative = 1e-11),
            "balanced: {:e}",
            rel(balanced)
        );
        assert!(
            relative_eq!(library, reference, max_relative = 1e-11),
            "h2_norm_squared: {:e}",
            rel(library)
        );
        // The unbalanced path is finite but may be inaccurate (documents why we balance).
        assert!(plain.is_finite() && plain >= 0.0);
    }
}

/// Oscillators ẍ + 2ζω ẋ + ω² x = w with ζ → 0 (eigenvalue pair summing to −2ζω → 0):
/// `‖H‖₂² = 1/(4ζω³)` while it is resolvable, then `+∞` or a clear error; never NaN, never
/// negative. Also rotated by a random orthogonal similarity, so the pair is not already in
/// standard form.
#[test]
fn nearly_marginal_oscillators_give_closed_form_infinity_or_error() {
    let mut rng = common::rng(99);
    let q = common::uniform(&mut rng, 2, 2).qr().q();
    let mut resolved = 0;
    let mut refused = 0;
    for k in 1..=20 {
        let zeta = 10f64.powi(-k);
        for omega in [1.0, 50.0] {
            let a0 = dmatrix![0.0, 1.0; -omega * omega, -2.0 * zeta * omega];
            let exact = 1.0 / (4.0 * zeta * omega.powi(3));
            for rotate in [false, true] {
                let (a, b, c) = if rotate {
                    (
                        &q * &a0 * q.transpose(),
                        &q * dmatrix![0.0; 1.0],
                        dmatrix![1.0, 0.0] * q.transpose(),
                    )
                } else {
                    (a0.clone(), dmatrix![0.0; 1.0], dmatrix![1.0, 0.0])
                };
                let sys = StateSpace::strictly_proper(a, b, c).unwrap();
                match h2_norm_squared(&sys) {
                    Ok(j) if j.is_finite() => {
                        assert!(j >= 0.0, "ζ = {zeta:e}: J = {j}");
                        // Conditioning ~ 1/ζ: relative error bounded by ~ n ε ‖A‖ / (ζ ω).
                        let tol = 1e3 * EPS * omega.max(1.0) / zeta + 1e-12;
                        if tol < 0.1 {
                            let e = (j - exact).abs() / exact;
                            assert!(
                                e < tol,
                                "ζ = {zeta:e}, ω = {omega}: rel. error {e:e} > {tol:e}"
                            );
                        }
                        resolved += 1;
                    }
                    Ok(j) => {
                        assert_eq!(j, f64::INFINITY);
                        refused += 1;
                    }
                    Err(LtiError::SingularLyapunov { .. }) | Err(LtiError::NonFinite { .. }) => {
                        refused += 1
                    }
                    Err(e) => panic!("ζ = {zeta:e}: unexpected error {e}"),
                }
            }
        }
    }
    // ζ down to ~1e-12 is resolvable; ζ = 1e-20 is below ε and cannot be.
    assert!(resolved >= 40, "only {resolved} resolved");
    assert!(refused >= 4, "only {refused} refused");
}

/// Eigenvalues summing to (almost) zero inside a larger, rotated matrix: the cost is finite and
/// accurate, `+∞`, or `SingularLyapunov` — never NaN or negative. A slow eigenvalue at
/// `−ε ≤ −1e-14` (about 50 ε_mach ‖A‖ from the axis) is resolved and must give a finite cost;
/// closer ones may be `+∞` or an error. The count guard keeps the test from passing on `+∞`
/// alone (measured: 4 of the 9 cases finite, those with `ε ≥ 1e-14`; 3 of them accurate enough
/// to check against the closed form).
#[test]
fn nearly_unstable_real_modes() {
    let mut rng = common::rng(4);
    let q = common::uniform(&mut rng, 5, 5).qr().q();
    let ks = [2, 6, 10, 14, 15, 16, 17, 20, 300];
    let (mut finite, mut checked) = (0, 0);
    for k in ks {
        let eps = 10f64.powi(-k);
        let resolvable = k <= 14;
        let l = diag(&[-eps, -1.0, -2.0, -3.0, -4.0]);
        let a = &q * &l * q.transpose();
        let b = &q * DMatrix::from_element(5, 1, 1.0);
        let c = DMatrix::from_element(1, 5, 1.0) * q.transpose();
        // Diagonal in the rotated basis with unit b, c: J = Σ_ij 1/(−λi − λj) exactly.
        let lam = [-eps, -1.0, -2.0, -3.0, -4.0];
        let exact: f64 = lam
            .iter()
            .flat_map(|li| lam.iter().map(move |lj| -1.0 / (li + lj)))
            .sum();
        let sys = StateSpace::strictly_proper(a, b, c).unwrap();
        match h2_norm_squared(&sys) {
            Ok(j) if j.is_finite() => {
                finite += 1;
                assert!(j >= 0.0);
                // The slow eigenvalue is computed to ~ 10 ε ‖A‖ absolute.
                let tol = 100.0 * EPS / eps + 1e-12;
                if tol < 0.1 {
                    checked += 1;
                    assert!(
                        relative_eq!(j, exact, max_relative = tol),
                        "ε = {eps:e}: J = {j:e} vs {exact:e} (tol {tol:e})"
                    );
                }
            }
            Ok(j) => {
                assert_eq!(j, f64::INFINITY);
                assert!(!resolvable, "ε = {eps:e}: J = +∞");
            }
            Err(e @ (LtiError::SingularLyapunov { .. } | LtiError::NonFinite { .. })) => {
                assert!(!resolvable, "ε = {eps:e}: {e}");
            }
            Err(e) => panic!("ε = {eps:e}: {e}"),
        }
    }
    let want = ks.iter().filter(|&&k| k <= 14).count();
    assert!(
        finite >= want && checked >= 3,
        "only {finite} of {} cases finite (want {want}), {checked} checked",
        ks.len()
    );
}

/// `C P Cᵀ` overflowing: with `C = [1e300, 1e300]` and `P = ½ [1 −0.9; −0.9 0.81]` the product
/// is `∞ − ∞ = NaN`; the old `j.max(0.0)` turned that into a silent `Ok(0.0)`. Now an error
/// (found by the 10 000-case fuzz run of `output_covariance`).
#[test]
fn overflowing_h2_norm_is_an_error_not_zero() {
    // ‖H‖₂ = 1e300 · √(0.5 · 0.01) fits in f64; ‖H‖₂² = 5e597 and C P Cᵀ do not.
    let sys = StateSpace::strictly_proper(
        diag(&[-1.0, -1.0]),
        dmatrix![1.0; -0.9],
        dmatrix![1e300, 1e300],
    )
    .unwrap();
    assert!(matches!(
        h2_norm_squared(&sys),
        Err(LtiError::NonFinite { .. })
    ));
    let h = lti_core::h2_norm(&sys).unwrap();
    let exact = 1e300 * (0.5f64 * 0.01).sqrt();
    // (the 0.01 is 1 − 1.8 + 0.81: cancellation costs about two digits)
    assert!((h - exact).abs() <= 1e-12 * exact, "{h:e} vs {exact:e}");
    assert!(matches!(
        lti_core::output_covariance(&sys),
        Err(LtiError::NonFinite { .. })
    ));
    // A norm beyond f64::MAX (1e320 / √2) is an error from both.
    let sys =
        StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1e160], dmatrix![1e160]).unwrap();
    for r in [h2_norm_squared(&sys), lti_core::h2_norm(&sys)] {
        assert!(matches!(r, Err(LtiError::NonFinite { .. })), "{r:?}");
    }
    // One step below overflow the square is an ordinary number.
    let sys = StateSpace::strictly_proper(
        diag(&[-1.0, -1.0]),
        dmatrix![1.0; -0.9],
        dmatrix![1e150, 1e150],
    )
    .unwrap();
    let j = h2_norm_squared(&sys).unwrap();
    let exact = 1e300 * 0.5 * (1.0 - 1.8 + 0.81);
    assert!((j - exact).abs() <= 1e-12 * exact, "{j:e} vs {exact:e}");
}

/// The H2 norm is linear in `B` and in `C`: scaling them by 1e-200 .. 1e200 scales the norm
/// exactly so (to rounding), because `B` and `C` enter the Lyapunov solve scaled to unit size;
/// unscaled, `B Bᵀ` underflows to 0 (norm 0) or `C P Cᵀ` overflows (an error) long before the
/// norm leaves the f64 range.
#[test]
fn h2_norm_is_homogeneous_in_b_and_c_across_the_f64_range() {
    let mut r = common::rng(404);
    for n in [1, 4, 9] {
        let a = common::stable(&mut r, n, 1);
        let b0 = common::uniform(&mut r, n, 2);
        let c0 = common::uniform(&mut r, 3, n);
        let h0 = lti_core::h2_norm(
            &StateSpace::strictly_proper(a.clone(), b0.clone(), c0.clone()).unwrap(),
        )
        .unwrap();
        let cov0 = lti_core::output_covariance(
            &StateSpace::strictly_proper(a.clone(), b0.clone(), c0.clone()).unwrap(),
        )
        .unwrap();
        for (sb, sc) in [
            (1e-200, 1.0),
            (1.0, 1e-250),
            (1e200, 1.0),
            (1.0, 1e250),
            (1e-150, 1e150),
            (3e-170, 7e-120),
        ] {
            let sys = StateSpace::strictly_proper(a.clone(), &b0 * sb, &c0 * sc).unwrap();
            let h = lti_core::h2_norm(&sys).unwrap();
            let want = h0 * sb * sc;
            assert!(
                (h - want).abs() <= 1e-13 * want,
                "n = {n}, B x {sb:e}, C x {sc:e}: {h:e} vs {want:e}"
            );
            // The square and the covariance where they are representable.
            let w2 = (h0 * h0) * (sb * sc) * (sb * sc);
            if w2.is_normal() {
                let j = h2_norm_squared(&sys).unwrap();
                assert!((j - w2).abs() <= 1e-13 * w2, "{j:e} vs {w2:e}");
                let cov = lti_core::output_covariance(&sys).unwrap();
                let want_cov = &cov0 * ((sb * sc) * (sb * sc));
                assert!((&cov - &want_cov).amax() <= 1e-13 * want_cov.amax());
            }
        }
    }
}
