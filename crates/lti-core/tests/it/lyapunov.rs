//! Bartels–Stewart Lyapunov solver: residuals on random stable matrices (sizes 1..=40, complex
//! pairs, repeated eigenvalues), exact symmetry, agreement with a dense Kronecker solve for
//! n ≤ 8, closed forms, balancing on badly scaled matrices, and every error variant.
use crate::common;

use lti_core::{solve_lyapunov, solve_lyapunov_adjoint, LtiError, LyapunovWorkspace, RealSchur};
use nalgebra::{dmatrix, DMatrix};
use proptest::prelude::*;

fn is_exactly_symmetric(x: &DMatrix<f64>) -> bool {
    x == &x.transpose()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(64)))]

    /// A X + X Aᵀ + Q = 0 and Aᵀ K + K A + R = 0 on one factorization.
    #[test]
    fn residual_and_symmetry(n in 1usize..=40, seed in any::<u64>(), kind in 0u32..4, m in 1usize..4) {
        let mut r = common::rng(seed);
        let a = common::stable(&mut r, n, kind);
        let q = common::psd(&mut r, n, m);
        let rr = common::psd(&mut r, n, m);
        let s = RealSchur::new(&a).unwrap();
        prop_assert!(s.is_stable());
        let x = s.solve_lyapunov(&q).unwrap();
        let res = common::lyap_residual(&a, &x, &q);
        prop_assert!(res < 1e-12, "direct residual {:e} (n = {}, kind = {})", res, n, kind);
        prop_assert!(is_exactly_symmetric(&x));
        let k = s.solve_lyapunov_adjoint(&rr).unwrap();
        let at = a.transpose();
        let res = common::lyap_residual(&at, &k, &rr);
        prop_assert!(res < 1e-12, "adjoint residual {:e} (n = {}, kind = {})", res, n, kind);
        prop_assert!(is_exactly_symmetric(&k));
        // Balanced factorization solves the same equations.
        let sb = RealSchur::new_balanced(&a).unwrap();
        let xb = sb.solve_lyapunov(&q).unwrap();
        prop_assert!(common::lyap_residual(&a, &xb, &q) < 1e-12);
        let kb = sb.solve_lyapunov_adjoint(&rr).unwrap();
        prop_assert!(common::lyap_residual(&at, &kb, &rr) < 1e-12);
    }

    /// For n ≤ 8 the solution agrees with the dense Kronecker-product solve.
    #[test]
    fn agrees_with_kronecker(n in 1usize..=8, seed in any::<u64>(), kind in 0u32..4) {
        let mut r = common::rng(seed);
        let a = common::stable(&mut r, n, kind);
        let q = common::psd(&mut r, n, 2);
        let x = solve_lyapunov(&a, &q).unwrap();
        let xk = common::kron_lyapunov(&a, &q);
        let rel = (&x - &xk).norm() / xk.norm();
        prop_assert!(rel < 1e-10, "direct vs Kronecker {:e}", rel);
        let k = solve_lyapunov_adjoint(&a, &q).unwrap();
        let kk = common::kron_lyapunov(&a.transpose(), &q);
        let rel = (&k - &kk).norm() / kk.norm();
        prop_assert!(rel < 1e-10, "adjoint vs Kronecker {:e}", rel);
    }
}

/// Large models cross the faer crossover of the products (`kernels::FAER_MIN_MULS`, `96³`
/// multiply-adds) in the basis changes: at n = 120 and 150, plain, balanced and block-split
/// (a block upper-triangular matrix whose split leaves two coupled diagonal blocks), the
/// direct and adjoint solves keep their residuals, and the Schur-coordinate route
/// (`schur_basis_left` + `solve_lyapunov_schur` + `gramian_from_schur`) gives the same `X`.
#[test]
fn large_models_across_the_faer_crossover() {
    for (n, seed) in [(120usize, 7u64), (150, 8)] {
        let mut r = common::rng(seed);
        let mut a = common::stable(&mut r, n, 0);
        // Zero the lower-left block: the split finds two diagonal blocks.
        for i in n / 2..n {
            for j in 0..n / 2 {
                a[(i, j)] = 0.0;
            }
        }
        let g = common::uniform(&mut r, n, 3);
        let q = &g * g.transpose();
        let at = a.transpose();
        for s in [
            RealSchur::new(&a).unwrap(),
            RealSchur::new_balanced(&a).unwrap(),
        ] {
            assert!(s.block_starts().len() >= 2, "n = {n}: no split");
            let x = s.solve_lyapunov(&q).unwrap();
            let res = common::lyap_residual(&a, &x, &q);
            assert!(res < 1e-12, "n = {n}: direct residual {res:e}");
            let k = s.solve_lyapunov_adjoint(&q).unwrap();
            let res = common::lyap_residual(&at, &k, &q);
            assert!(res < 1e-12, "n = {n}: adjoint residual {res:e}");
            let mut ws = LyapunovWorkspace::new(n);
            let mut gs = DMatrix::zeros(n, 3);
            s.schur_basis_left(&g, &mut gs, &mut ws).unwrap();
            let mut y = DMatrix::zeros(n, n);
            s.solve_lyapunov_schur(&gs, &mut y, &mut ws).unwrap();
            let mut x2 = DMatrix::zeros(n, n);
            s.gramian_from_schur(&y, &mut x2, &mut ws).unwrap();
            let diff = (&x2 - &x).amax() / x.amax();
            assert!(
                diff < 1e-10,
                "n = {n}: Schur-coordinate route differs by {diff:e}"
            );
        }
    }
}

#[test]
fn closed_forms() {
    // Scalar: 2 a x + q = 0.
    let x = solve_lyapunov(&dmatrix![-3.0], &dmatrix![2.0]).unwrap();
    assert!((x[(0, 0)] - 1.0 / 3.0).abs() < 1e-16);
    // Diagonal A: X_ij = −Q_ij / (a_i + a_j).
    let d = [-1.0, -2.5, -0.1, -7.0];
    let a = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&d));
    let q = DMatrix::from_fn(4, 4, |i, j| 1.0 + (i + j) as f64);
    let x = solve_lyapunov(&a, &q).unwrap();
    for i in 0..4 {
        for j in 0..4 {
            let want = -q[(i, j)] / (d[i] + d[j]);
            assert!((x[(i, j)] - want).abs() <= 1e-15 * want.abs());
        }
    }
    // Oscillator x'' + 2ζω x' + ω² x = w (unit white noise): controllability Gramian
    // P = diag(1/(4ζω³), 1/(4ζω)) in coordinates (x, x').
    let (z, w) = (0.2, 3.0);
    let a = dmatrix![0.0, 1.0; -w * w, -2.0 * z * w];
    let q = dmatrix![0.0, 0.0; 0.0, 1.0];
    let s = RealSchur::new(&a).unwrap();
    let p = s.solve_lyapunov(&q).unwrap();
    let want = dmatrix![1.0 / (4.0 * z * w * w * w), 0.0; 0.0, 1.0 / (4.0 * z * w)];
    assert!((&p - &want).norm() < 1e-14 * want.norm(), "{p}");
    // Observability Gramian of the same oscillator with C = [1 0] equals, by duality, the
    // controllability Gramian of (Aᵀ, Cᵀ); check it against the Kronecker solve.
    let cq = dmatrix![1.0, 0.0; 0.0, 0.0];
    let k = s.solve_lyapunov_adjoint(&cq).unwrap();
    let kk = common::kron_lyapunov(&a.transpose(), &cq);
    assert!((&k - &kk).norm() < 1e-13 * kk.norm());
}

#[test]
fn into_variants_reuse_and_match() {
    let mut r = common::rng(99);
    for n in [1usize, 2, 7, 28] {
        let a = common::stable(&mut r, n, 1);
        let q = common::psd(&mut r, n, 3);
        let mut s = RealSchur::new(&(DMatrix::identity(n, n) * -1.0)).unwrap();
        s.refactor(&a).unwrap();
        let mut ws = LyapunovWorkspace::new(n);
        let mut x = DMatrix::zeros(n, n);
        s.solve_lyapunov_into(&q, &mut x, &mut ws).unwrap();
        assert_eq!(x, s.solve_lyapunov(&q).unwrap());
        let ptr = x.as_ptr();
        s.solve_lyapunov_adjoint_into(&q, &mut x, &mut ws).unwrap();
        assert_eq!(ptr, x.as_ptr());
        assert_eq!(x, s.solve_lyapunov_adjoint(&q).unwrap());
        // A workspace of the wrong size is resized, not an error.
        let mut small = LyapunovWorkspace::new(0);
        s.solve_lyapunov_into(&q, &mut x, &mut small).unwrap();
        assert_eq!(small.n(), n);
    }
    // n = 0
    let s = RealSchur::new(&DMatrix::zeros(0, 0)).unwrap();
    assert_eq!(s.solve_lyapunov(&DMatrix::zeros(0, 0)).unwrap().len(), 0);
}

#[test]
fn nonsymmetric_q_uses_symmetric_part() {
    let mut r = common::rng(4);
    let a = common::stable(&mut r, 6, 0);
    let q = common::uniform(&mut r, 6, 6);
    let qs = (&q + q.transpose()) * 0.5;
    let x = solve_lyapunov(&a, &q).unwrap();
    assert!(is_exactly_symmetric(&x));
    assert!(common::lyap_residual(&a, &x, &qs) < 1e-13);
}

/// Badly scaled matrices (entries 1e-8..1e8): residual with and without balancing.
///
/// Measured (printed with `--nocapture`), `D M D⁻¹` with `D` spanning 1e-4..1e4 and
/// `Q = D Qm D`: the normwise relative residual is tiny either way (plain ~1e-16, balanced
/// ~1e-21), but the componentwise error of X against the exact `D Y D` is 1e-6..4e-3 without
/// balancing and ~5e-15 with it (n = 4, 12, 28). See docs/reliability.md.
#[test]
fn badly_scaled_balancing() {
    let mut r = common::rng(2024);
    for n in [4usize, 12, 28] {
        let m = common::stable(&mut r, n, 1);
        let d: Vec<f64> = (0..n)
            .map(|k| 10f64.powf(-4.0 + 8.0 * k as f64 / (n - 1) as f64))
            .collect();
        let a = DMatrix::from_fn(n, n, |i, j| d[i] * m[(i, j)] / d[j]);
        let qm = common::psd(&mut r, n, 2);
        let q = DMatrix::from_fn(n, n, |i, j| d[i] * qm[(i, j)] * d[j]);
        // Exact relation: X = D Y D with M Y + Y Mᵀ + Qm = 0 (well scaled, accurate).
        let y = solve_lyapunov(&m, &qm).unwrap();
        let xref = DMatrix::from_fn(n, n, |i, j| d[i] * y[(i, j)] * d[j]);
        let plain = RealSchur::new(&a).unwrap().solve_lyapunov(&q).unwrap();
        let bal = RealSchur::new_balanced(&a)
            .unwrap()
            .solve_lyapunov(&q)
            .unwrap();
        let comp = |x: &DMatrix<f64>| {
            // max_ij |x_ij − xref_ij| / (d_i d_j ‖Y‖_max): componentwise relative error
            let ymax = y.amax();
            (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| (x[(i, j)] - xref[(i, j)]).abs() / (d[i] * d[j] * ymax))
                .fold(0.0, f64::max)
        };
        let (rp, rb) = (
            common::lyap_residual(&a, &plain, &q),
            common::lyap_residual(&a, &bal, &q),
        );
        let (cp, cb) = (comp(&plain), comp(&bal));
        println!("n={n}: residual plain {rp:.2e} balanced {rb:.2e}; componentwise error plain {cp:.2e} balanced {cb:.2e}");
        assert!(rp < 1e-12 && rb < 1e-12);
        assert!(cb < 1e-10, "balanced componentwise error {cb:e}");
        assert!(
            cb <= cp * 1.5 + 1e-14,
            "balancing should not be worse: {cb:e} vs {cp:e}"
        );
    }
}

#[test]
fn errors() {
    let mut r = common::rng(8);
    let a = common::stable(&mut r, 4, 0);
    let s = RealSchur::new(&a).unwrap();
    // mismatched Q
    match s.solve_lyapunov(&DMatrix::zeros(3, 3)) {
        Err(LtiError::DimensionMismatch {
            what: "Q",
            expected,
            got,
        }) => {
            assert_eq!((expected.as_str(), got.as_str()), ("4x4", "3x3"))
        }
        other => panic!("expected DimensionMismatch, got {other:?}"),
    }
    assert!(matches!(
        s.solve_lyapunov_adjoint(&DMatrix::zeros(4, 5)),
        Err(LtiError::DimensionMismatch { what: "Q", .. })
    ));
    // non-finite Q
    let mut q = DMatrix::<f64>::identity(4, 4);
    q[(2, 1)] = f64::NAN;
    assert!(matches!(
        s.solve_lyapunov(&q),
        Err(LtiError::NonFinite {
            what: "Q",
            row: 2,
            col: 1,
            ..
        })
    ));
    // wrong X in the _into form
    let mut x = DMatrix::zeros(2, 2);
    let mut ws = LyapunovWorkspace::new(4);
    assert!(matches!(
        s.solve_lyapunov_into(&DMatrix::identity(4, 4), &mut x, &mut ws),
        Err(LtiError::DimensionMismatch { what: "X", .. })
    ));
    // A non-square / non-finite through the free function
    assert!(matches!(
        solve_lyapunov(&DMatrix::zeros(2, 3), &DMatrix::zeros(2, 2)),
        Err(LtiError::NotSquare { what: "A", .. })
    ));
    assert!(matches!(
        solve_lyapunov(&dmatrix![f64::NAN], &dmatrix![1.0]),
        Err(LtiError::NonFinite { what: "A", .. })
    ));
    // Singular: eigenvalues ±1 (λ1 + λ2 = 0), diagonal and rotated; also a pair ±i.
    let mut rq = common::rng(1);
    let rot = common::uniform(&mut rq, 3, 3).qr().q();
    for a in [
        dmatrix![1.0, 0.0; 0.0, -1.0],
        dmatrix![0.0, 1.0; 1.0, 0.0],
        &rot * dmatrix![1.0, 0.0, 0.0; 0.0, -1.0, 0.0; 0.0, 0.0, -3.0] * rot.transpose(),
        dmatrix![0.0, 2.0; -2.0, 0.0],
    ] {
        let n = a.nrows();
        let s = RealSchur::new(&a).unwrap();
        for res in [
            s.solve_lyapunov(&DMatrix::identity(n, n)),
            s.solve_lyapunov_adjoint(&DMatrix::identity(n, n)),
        ] {
            match res {
                Err(e @ LtiError::SingularLyapunov { .. }) => {
                    let msg = e.to_string();
                    assert!(msg.contains("singular Lyapunov"), "{msg}");
                }
                other => panic!("expected SingularLyapunov for {a}, got {other:?}"),
            }
        }
    }
    // Also a zero eigenvalue alone (λ + λ = 0).
    let s = RealSchur::new(&dmatrix![0.0, 1.0; 0.0, -1.0]).unwrap();
    let e = s.solve_lyapunov(&DMatrix::identity(2, 2)).unwrap_err();
    assert!(e.to_string().contains("0e0"), "{e}");
}

/// Prints the largest relative residuals over sizes 1..=40 and all matrix kinds (run with
/// `cargo test -p lti-core --test it -- --ignored --nocapture residual_report`); the
/// figures are recorded in docs/reliability.md.
#[test]
#[ignore]
fn residual_report() {
    let mut worst = [0.0f64; 4];
    let mut worst_adj = [0.0f64; 4];
    for kind in 0u32..4 {
        for n in 1usize..=40 {
            for rep in 0..3u64 {
                let mut r = common::rng(1000 * n as u64 + 10 * rep + kind as u64);
                let a = common::stable(&mut r, n, kind);
                let q = common::psd(&mut r, n, 2);
                let s = RealSchur::new(&a).unwrap();
                let x = s.solve_lyapunov(&q).unwrap();
                worst[kind as usize] = worst[kind as usize].max(common::lyap_residual(&a, &x, &q));
                let k = s.solve_lyapunov_adjoint(&q).unwrap();
                let at = a.transpose();
                worst_adj[kind as usize] =
                    worst_adj[kind as usize].max(common::lyap_residual(&at, &k, &q));
            }
        }
    }
    println!("max relative residual by kind (direct): {worst:?}");
    println!("max relative residual by kind (adjoint): {worst_adj:?}");
    assert!(worst.iter().chain(&worst_adj).all(|&v| v < 1e-12));
}

#[test]
fn overflowing_solution_is_an_error() {
    // Relative to ‖T‖ = 1e-300 the equation is well posed (tol = n ε ‖T‖ ≈ 2e-316), but
    // X = Q / (2·1e-300) = 5e599 overflows: an error naming X, not an infinite "solution".
    let a = dmatrix![-1e-300];
    let q = dmatrix![1e300];
    match solve_lyapunov(&a, &q) {
        Err(LtiError::NonFinite { what, .. }) => assert!(what.starts_with('X'), "{what}"),
        other => panic!("expected NonFinite X, got {other:?}"),
    }
}
