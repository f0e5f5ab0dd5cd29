//! Real Schur factorization: backward error, orthogonality and the standardized quasi-triangular
//! form on structured and random matrices; eigenvalues against closed forms; error variants.
use crate::common;

use lti_core::{LtiError, RealSchur, SchurOptions};
use nalgebra::{dmatrix, DMatrix};
use proptest::prelude::*;

const EPS: f64 = f64::EPSILON;

/// Checks A = U T Uᵀ (or D U T Uᵀ D⁻¹), Uᵀ U = I, T standardized quasi-triangular, and that the
/// reported eigenvalues are those of the diagonal blocks. Returns the relative backward error.
fn check_schur(a: &DMatrix<f64>, s: &RealSchur) -> f64 {
    let n = a.nrows();
    assert_eq!(s.n(), n);
    let (t, u) = (s.t(), s.u());
    let eye = DMatrix::<f64>::identity(n, n);
    let orth = (u.transpose() * u - &eye).norm();
    assert!(
        orth <= 20.0 * (n as f64) * EPS,
        "‖UᵀU − I‖ = {orth:e} (n = {n})"
    );
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(s.scaling()));
    let di = DMatrix::from_diagonal(&d.diagonal().map(|v| 1.0 / v));
    let back = &d * u * t * u.transpose() * &di;
    let scale = a.norm().max(f64::MIN_POSITIVE);
    let err = if n == 0 {
        0.0
    } else {
        (&back - a).norm() / scale
    };
    // Strictly lower part below the subdiagonal is exactly zero; no two consecutive 2x2 blocks.
    for j in 0..n {
        for i in j + 2..n {
            assert_eq!(t[(i, j)], 0.0, "T[({i},{j})] must be exactly zero");
        }
    }
    let wr = s.eigenvalues_re();
    let wi = s.eigenvalues_im();
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            assert!(
                i + 2 >= n || t[(i + 2, i + 1)] == 0.0,
                "overlapping 2x2 blocks at {i}"
            );
            // standardized: equal diagonal, b·c < 0
            assert_eq!(
                t[(i, i)],
                t[(i + 1, i + 1)],
                "2x2 block at {i}: unequal diagonal"
            );
            assert!(
                t[(i, i + 1)] * t[(i + 1, i)] < 0.0,
                "2x2 block at {i}: b·c ≥ 0"
            );
            let beta = (t[(i, i + 1)].abs() * t[(i + 1, i)].abs()).sqrt();
            assert_eq!(wr[i], t[(i, i)]);
            assert_eq!(wr[i + 1], t[(i, i)]);
            assert!((wi[i] - beta).abs() <= 4.0 * EPS * beta && wi[i] > 0.0);
            assert_eq!(wi[i + 1], -wi[i]);
            i += 2;
        } else {
            assert_eq!(wr[i], t[(i, i)]);
            assert_eq!(wi[i], 0.0);
            i += 1;
        }
    }
    err
}

fn assert_backward(a: &DMatrix<f64>, s: &RealSchur, factor: f64) {
    let n = a.nrows() as f64;
    let err = check_schur(a, s);
    assert!(err <= factor * n.max(1.0) * EPS, "‖A − UTUᵀ‖/‖A‖ = {err:e}");
}

/// Sorted (by real part, then imaginary part) eigenvalues as pairs.
fn sorted_eigs(s: &RealSchur) -> Vec<(f64, f64)> {
    let mut e: Vec<(f64, f64)> = s.eigenvalues().iter().map(|z| (z.re, z.im)).collect();
    e.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    e
}

fn assert_eigs_close(got: &[(f64, f64)], want: &mut [(f64, f64)], tol: f64) {
    // Greedy nearest matching (robust to ties in the sort order).
    assert_eq!(got.len(), want.len());
    let mut used = vec![false; got.len()];
    for w in want.iter() {
        let (k, d) = got
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, g)| (k, (g.0 - w.0).hypot(g.1 - w.1)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        used[k] = true;
        assert!(
            d <= tol,
            "eigenvalue {:?} vs {w:?}: {d:e} > {tol:e}",
            got[k]
        );
    }
}

#[test]
fn empty_and_scalar() {
    let s = RealSchur::new(&DMatrix::zeros(0, 0)).unwrap();
    assert_eq!(s.n(), 0);
    assert!(s.eigenvalues().is_empty());
    assert_eq!(s.spectral_abscissa(), f64::NEG_INFINITY);
    let a = dmatrix![-3.5];
    let s = RealSchur::new(&a).unwrap();
    assert_eq!(s.t()[(0, 0)], -3.5);
    assert_eq!(s.u()[(0, 0)], 1.0);
    assert!(s.is_stable());
    assert!(!RealSchur::new(&dmatrix![0.0]).unwrap().is_stable());
}

#[test]
fn zero_identity_diagonal() {
    for n in [1, 2, 5, 17] {
        let z = DMatrix::<f64>::zeros(n, n);
        let s = RealSchur::new(&z).unwrap();
        check_schur(&z, &s);
        assert!(s.t().iter().all(|&v| v == 0.0));
        let i = DMatrix::<f64>::identity(n, n);
        let s = RealSchur::new(&i).unwrap();
        assert_backward(&i, &s, 4.0);
        assert!(s.eigenvalues().iter().all(|e| e.re == 1.0 && e.im == 0.0));
        let diag: Vec<f64> = (0..n).map(|k| -(k as f64) - 0.5).collect();
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(diag.clone()));
        let s = RealSchur::new(&d).unwrap();
        assert_backward(&d, &s, 4.0);
        let mut want: Vec<(f64, f64)> = diag.iter().map(|&v| (v, 0.0)).collect();
        assert_eigs_close(&sorted_eigs(&s), &mut want, 0.0);
        assert!((s.spectral_abscissa() + 0.5).abs() == 0.0);
    }
}

#[test]
fn already_triangular() {
    let mut r = common::rng(1);
    for n in [2, 6, 20] {
        let mut a = common::uniform(&mut r, n, n);
        for j in 0..n {
            for i in j + 1..n {
                a[(i, j)] = 0.0;
            }
        }
        let s = RealSchur::new(&a).unwrap();
        assert_backward(&a, &s, 20.0);
        let mut want: Vec<(f64, f64)> = (0..n).map(|k| (a[(k, k)], 0.0)).collect();
        // Eigenvalues of a triangular matrix are its diagonal (they may be ill conditioned
        // when diagonal entries are close, hence the loose tolerance).
        assert_eigs_close(&sorted_eigs(&s), &mut want, 1e-8);
    }
}

#[test]
fn defective_jordan_block() {
    for n in [2, 4, 8, 12] {
        let mut a = DMatrix::<f64>::identity(n, n) * -2.0;
        for i in 0..n - 1 {
            a[(i, i + 1)] = 1.0;
        }
        // Perturbation theory: computed eigenvalues lie within ~ (n ε ‖A‖)^(1/n) of -2. A
        // Jordan block is already triangular so QR should return it essentially unchanged.
        let s = RealSchur::new(&a).unwrap();
        assert_backward(&a, &s, 20.0);
        let radius = (20.0 * n as f64 * EPS * 3.0).powf(1.0 / n as f64);
        for e in s.eigenvalues() {
            assert!((e.re + 2.0).hypot(e.im) <= radius, "{e} far from -2");
        }
        // A rotated (non-triangular) Jordan block: Q J Qᵀ.
        let mut r = common::rng(n as u64);
        let q = common::uniform(&mut r, n, n).qr().q();
        let b = &q * &a * q.transpose();
        let s = RealSchur::new(&b).unwrap();
        assert_backward(&b, &s, 50.0);
        let mean = s.eigenvalues().iter().map(|e| e.re).sum::<f64>() / n as f64;
        assert!((mean + 2.0).abs() < 1e-12, "trace/n = {mean}");
        for e in s.eigenvalues() {
            assert!((e.re + 2.0).hypot(e.im) <= 2.0 * radius, "{e} far from -2");
        }
    }
}

#[test]
fn companion_matrix_roots() {
    // p(s) = Π (s + k), k = 1..=6: companion matrix eigenvalues -1..-6.
    let roots: Vec<f64> = (1..=6).map(|k| -(k as f64)).collect();
    let mut coeffs = vec![1.0]; // highest degree first
    for &r in &roots {
        let mut next = vec![0.0; coeffs.len() + 1];
        for (i, &c) in coeffs.iter().enumerate() {
            next[i] += c;
            next[i + 1] -= c * r;
        }
        coeffs = next;
    }
    let n = roots.len();
    let mut a = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        a[(0, j)] = -coeffs[j + 1];
    }
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    let s = RealSchur::new(&a).unwrap();
    assert_backward(&a, &s, 20.0);
    let mut want: Vec<(f64, f64)> = roots.iter().map(|&r| (r, 0.0)).collect();
    assert_eigs_close(&sorted_eigs(&s), &mut want, 1e-9);
    // Companion of s² + 2ζω s + ω²: -ζω ± iω√(1-ζ²)
    let (z, w) = (0.05, 7.0);
    let a = dmatrix![-2.0 * z * w, -w * w; 1.0, 0.0];
    let s = RealSchur::new(&a).unwrap();
    assert_backward(&a, &s, 10.0);
    let wd = w * (1.0f64 - z * z).sqrt();
    assert_eigs_close(
        &sorted_eigs(&s),
        &mut [(-z * w, wd), (-z * w, -wd)],
        1e-13 * w,
    );
}

#[test]
fn tridiagonal_toeplitz_closed_form() {
    // Eigenvalues of tridiag(c, a, b): a + 2√(bc) cos(kπ/(n+1)), complex when bc < 0.
    for &(a, b, c) in &[(-1.0, 2.0, 0.5), (-0.3, 1.5, -2.0), (0.0, 1.0, -1.0)] {
        for n in [3usize, 10, 28] {
            let m = DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    a
                } else if j == i + 1 {
                    b
                } else if i == j + 1 {
                    c
                } else {
                    0.0
                }
            });
            let s = RealSchur::new(&m).unwrap();
            assert_backward(&m, &s, 20.0);
            let bc: f64 = b * c;
            let mut want: Vec<(f64, f64)> = (1..=n)
                .map(|k| {
                    let cs = 2.0 * (k as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos();
                    if bc >= 0.0 {
                        (a + bc.sqrt() * cs, 0.0)
                    } else {
                        (a, (-bc).sqrt() * cs)
                    }
                })
                .collect();
            assert_eigs_close(&sorted_eigs(&s), &mut want, 1e-10);
        }
    }
}

#[test]
fn badly_scaled_with_and_without_balancing() {
    // D M D⁻¹ with D spanning 1e-4..1e4: entries span ~1e-8..1e8, eigenvalues those of M.
    let mut r = common::rng(7);
    for n in [4, 12, 28] {
        let m = common::stable(&mut r, n, 1);
        let d: Vec<f64> = (0..n)
            .map(|k| 10f64.powf(-4.0 + 8.0 * k as f64 / (n - 1) as f64))
            .collect();
        let a = DMatrix::from_fn(n, n, |i, j| d[i] * m[(i, j)] / d[j]);
        let sm = RealSchur::new(&m).unwrap();
        let plain = RealSchur::new(&a).unwrap();
        let bal = RealSchur::new_balanced(&a).unwrap();
        assert!(bal.is_balanced());
        assert!(bal.scaling().iter().all(|v| v.log2().fract() == 0.0));
        let e_plain = check_schur(&a, &plain);
        let e_bal = check_schur(&a, &bal);
        assert!(
            e_plain < 100.0 * n as f64 * EPS,
            "plain backward error {e_plain:e}"
        );
        assert!(
            e_bal < 100.0 * n as f64 * EPS,
            "balanced backward error {e_bal:e}"
        );
        // Balancing recovers the eigenvalues of M to near working accuracy.
        let want = sorted_eigs(&sm);
        let mut w2 = want.clone();
        assert_eigs_close(&sorted_eigs(&bal), &mut w2, 1e-9);
    }
}

#[test]
fn nearly_unstable() {
    // Lightly damped modes -1e-10 ± i ω and a real eigenvalue at -1e-12, rotated.
    let mut l = DMatrix::<f64>::zeros(5, 5);
    l[(0, 0)] = -1e-10;
    l[(1, 1)] = -1e-10;
    l[(0, 1)] = 3.0;
    l[(1, 0)] = -3.0;
    l[(2, 2)] = -1e-12;
    l[(3, 3)] = -2.0;
    l[(4, 4)] = -5.0;
    let mut r = common::rng(3);
    let q = common::uniform(&mut r, 5, 5).qr().q();
    let a = &q * &l * q.transpose();
    let s = RealSchur::new(&a).unwrap();
    assert_backward(&a, &s, 20.0);
    let mut want = [
        (-1e-10, 3.0),
        (-1e-10, -3.0),
        (-1e-12, 0.0),
        (-2.0, 0.0),
        (-5.0, 0.0),
    ];
    assert_eigs_close(&sorted_eigs(&s), &mut want, 1e-13);
}

#[test]
fn refactor_reuses_buffers_and_matches_new() {
    let mut r = common::rng(11);
    let a = common::stable(&mut r, 28, 1);
    let b = common::stable(&mut r, 28, 0);
    let mut s = RealSchur::new(&a).unwrap();
    let (pt, pu) = (s.t().as_ptr(), s.u().as_ptr());
    s.refactor(&b).unwrap();
    assert_eq!(pt, s.t().as_ptr());
    assert_eq!(pu, s.u().as_ptr());
    let fresh = RealSchur::new(&b).unwrap();
    assert_eq!(s.t(), fresh.t());
    assert_eq!(s.u(), fresh.u());
    // size change works too
    s.refactor(&a.view((0, 0), (5, 5)).into_owned()).unwrap();
    assert_eq!(s.n(), 5);
    let mut d = RealSchur::default();
    d.refactor(&b).unwrap();
    assert_eq!(d.t(), fresh.t());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(64)))]
    #[test]
    fn random_matrices_factor(n in 1usize..=40, seed in any::<u64>(), kind in 0u32..5) {
        let mut r = common::rng(seed);
        let a = if kind == 4 {
            // unstructured random matrix (not necessarily stable), entries scaled by 10^k
            common::uniform(&mut r, n, n) * 10f64.powi((seed % 7) as i32 - 3)
        } else {
            common::stable(&mut r, n, kind)
        };
        let s = RealSchur::new(&a).unwrap();
        let err = check_schur(&a, &s);
        prop_assert!(err <= 50.0 * n as f64 * EPS, "backward error {:e}", err);
        // trace = sum of eigenvalues
        let tr: f64 = s.eigenvalues().iter().map(|e| e.re).sum();
        let scale = a.norm() * n as f64;
        prop_assert!((tr - a.trace()).abs() <= 1e-12 * scale.max(1e-300));
        if kind < 4 {
            prop_assert!(s.is_stable());
        }
    }
}

#[test]
fn errors() {
    assert!(matches!(
        RealSchur::new(&DMatrix::zeros(2, 3)),
        Err(LtiError::NotSquare {
            what: "A",
            rows: 2,
            cols: 3
        })
    ));
    let mut a = DMatrix::<f64>::identity(3, 3);
    a[(1, 2)] = f64::NAN;
    match RealSchur::new(&a) {
        Err(LtiError::NonFinite {
            what: "A",
            row: 1,
            col: 2,
            ..
        }) => {}
        other => panic!("expected NonFinite, got {other:?}"),
    }
    a[(1, 2)] = f64::INFINITY;
    assert!(matches!(
        RealSchur::new(&a),
        Err(LtiError::NonFinite { .. })
    ));
    // Iteration cap: a random 10x10 matrix needs more than 0 (or 1 per eigenvalue) iterations.
    let mut r = common::rng(5);
    let b = common::uniform(&mut r, 10, 10);
    for cap in [0, 1] {
        match RealSchur::with_max_iterations(&b, cap) {
            Err(LtiError::SchurNoConvergence {
                n: 10, iterations, ..
            }) => {
                assert_eq!(iterations, 10 * cap)
            }
            other => panic!("expected SchurNoConvergence, got {other:?}"),
        }
    }
    // the default cap succeeds, and a failed refactor does not claim stability
    let mut s = RealSchur::with_options(&b, SchurOptions::default()).unwrap();
    assert_eq!(s.options(), SchurOptions::default());
    let msg = RealSchur::with_max_iterations(&b, 0)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("did not converge") && msg.contains("10x10"),
        "{msg}"
    );
    let mut capped = RealSchur::with_max_iterations(&DMatrix::identity(10, 10), 0).unwrap();
    assert!(capped.refactor(&b).is_err());
    assert!(!capped.is_stable());
    s.refactor(&b).unwrap();
}

#[test]
fn iteration_counts_are_modest() {
    // Francis QR typically needs about 2-4 sweeps per eigenvalue pair; guard against regressions
    // (e.g. broken shifts) that would still converge but slowly.
    let mut r = common::rng(42);
    for n in [8usize, 16, 28, 40] {
        let a = common::stable(&mut r, n, 0);
        let s = RealSchur::new(&a).unwrap();
        println!("n = {n}: {} sweeps", s.iterations());
        assert!(
            s.iterations() <= 4 * n,
            "{} sweeps for n = {n}",
            s.iterations()
        );
    }
}

#[test]
fn huge_entries_error_or_finite_never_nan() {
    // Entries near f64::MAX: the factorization either succeeds with finite factors or
    // reports an error; it never returns NaN as a success and never hangs.
    let mut r = common::rng(77);
    // (the last one: a fuzz case that must not come back Ok with infinite eigenvalues)
    let fuzzed = DMatrix::from_column_slice(
        3,
        3,
        &[
            0.0,
            -2.1767027582214347,
            -2.4661610757255366,
            0.0,
            0.0,
            -0.00911602544999618,
            85735726.63301004,
            f64::MAX,
            0.0,
        ],
    );
    let mats = [1e150, 1e300, 1.7e308]
        .map(|scale| common::uniform(&mut r, 6, 6) * scale)
        .into_iter()
        .chain([fuzzed]);
    for a in mats {
        match RealSchur::new(&a) {
            Ok(s) => {
                assert!(s.t().iter().all(|v| v.is_finite()));
                assert!(s
                    .eigenvalues()
                    .iter()
                    .all(|e| e.re.is_finite() && e.im.is_finite()));
            }
            Err(e) => assert!(
                matches!(
                    e,
                    LtiError::NonFinite { .. } | LtiError::SchurNoConvergence { .. }
                ),
                "{e}"
            ),
        }
    }
}

/// Matrices whose entries are all far from 1 (2^-1000 .. 2^1000 times a well-scaled one) are
/// factored as accurately as the well-scaled one: LAPACK-style scaling of the largest entry
/// into `[2^-459, 2^459]` before the iteration, undone exactly on `T` and the eigenvalues.
/// Without it the shifts overflow to ∞ (entries ~1e300) or underflow to 0 (entries ~1e-300).
#[test]
fn extreme_magnitudes_are_scaled_into_range() {
    let mut r = common::rng(91);
    for (n, kind) in [(6, 0), (12, 1), (9, 3)] {
        let a0 = common::stable(&mut r, n, kind);
        let s0 = RealSchur::new(&a0).unwrap();
        let q = common::psd(&mut r, n, 2);
        let x0 = s0.solve_lyapunov(&q).unwrap();
        for p in [-1000, -700, -480, 470, 700, 1000] {
            let c = 2f64.powi(p);
            let a = &a0 * c; // exact: a power of two
            for balance in [false, true] {
                let s = RealSchur::with_options(&a, SchurOptions::balanced(balance))
                    .unwrap_or_else(|e| panic!("n = {n}, 2^{p}, balance {balance}: {e}"));
                // Back to the well-scaled matrix (exactly) to measure the backward error.
                let got: Vec<(f64, f64)> = sorted_eigs(&s)
                    .into_iter()
                    .map(|(re, im)| (re / c, im / c))
                    .collect();
                let d = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(s.scaling()));
                let di = DMatrix::from_diagonal(&d.diagonal().map(|v| 1.0 / v));
                let back = &d * s.u() * (s.t() / c) * s.u().transpose() * &di;
                let err = (&back - &a0).norm() / a0.norm();
                assert!(
                    err <= 100.0 * n as f64 * EPS,
                    "n = {n}, 2^{p}: backward error {err:e}"
                );
                let mut want = sorted_eigs(&s0);
                let tol = 1e-10 * a0.norm();
                assert_eigs_close(&got, &mut want, tol);
                // Lyapunov: X(c A) = X(A) / c.
                let x = s.solve_lyapunov(&q).unwrap() * c;
                let rel = (&x - &x0).norm() / x0.norm();
                assert!(rel <= 1e-10, "n = {n}, 2^{p}: X off by {rel:e}");
            }
        }
    }
}

/// A random block upper triangular matrix (blocks of the given sizes, each diagonal block dense
/// and irreducible, off-diagonal blocks above dense) hidden by a random symmetric permutation:
/// returns `Pᵀ B P`-style `A` with `A[p[i], p[j]] = B[i, j]`.
fn hidden_block_triangular(r: &mut rand_chacha::ChaCha8Rng, sizes: &[usize]) -> DMatrix<f64> {
    hidden_block_triangular_with_blocks(r, sizes).0
}

/// [`hidden_block_triangular`] and the eigenvalues of its diagonal blocks, each block factored
/// on its own: the spectrum of `A`, computed the way the split factorization computes it.
/// (The unsplit factorization is no reference for it: when blocks have nearby eigenvalues the
/// dense coupling makes that cluster ill-conditioned in `A`, e.g. three eigenvalues within 0.013
/// of −4.82 agreeing only to 1e-7 between the two factorizations, both backward stable.)
fn hidden_block_triangular_with_blocks(
    r: &mut rand_chacha::ChaCha8Rng,
    sizes: &[usize],
) -> (DMatrix<f64>, Vec<(f64, f64)>) {
    let mut eigs = Vec::new();
    use rand::seq::SliceRandom;
    let n: usize = sizes.iter().sum();
    let mut b = DMatrix::zeros(n, n);
    let mut o = 0;
    for &s in sizes {
        // Distinct spectra per block (a common eigenvalue of two blocks would be defective
        // through the coupling and make the unsplit reference inaccurate, not the split one).
        let shift = rand::Rng::random_range(r, 0.0..3.0);
        let blk = common::stable(r, s, 0) - DMatrix::identity(s, s) * shift;
        eigs.extend(sorted_eigs(&RealSchur::new(&blk).unwrap()));
        b.view_mut((o, o), (s, s)).copy_from(&blk);
        if o + s < n {
            let right = common::uniform(r, s, n - o - s);
            b.view_mut((o, o + s), (s, n - o - s)).copy_from(&right);
        }
        o += s;
    }
    let mut p: Vec<usize> = (0..n).collect();
    p.shuffle(r);
    let a = DMatrix::from_fn(n, n, |i, j| {
        let (bi, bj) = (
            p.iter().position(|&x| x == i).unwrap(),
            p.iter().position(|&x| x == j).unwrap(),
        );
        b[(bi, bj)]
    });
    (a, eigs)
}

#[test]
fn block_triangular_splitting_matches_the_full_factorization() {
    // The full car's pattern (16 + 1 + 1 + 4 + 4 + 2) and a few others, each under a random
    // permutation: backward error, orthogonality, standardized form (check_schur) of both the
    // split and the unsplit factorization, the same eigenvalues as the diagonal blocks factored
    // one by one, the detected block sizes, and a Lyapunov solve on the split factorization
    // against the Kronecker reference.
    let mut r = common::rng(2026);
    let patterns: [&[usize]; 5] = [
        &[16, 1, 1, 4, 4, 2],
        &[1, 1, 1, 1, 1],
        &[3, 5],
        &[2, 1, 7, 2],
        &[9],
    ];
    for sizes in patterns {
        for _rep in 0..3 {
            let (a, mut block_eigs) = hidden_block_triangular_with_blocks(&mut r, sizes);
            let n = a.nrows();
            let split = RealSchur::new(&a).unwrap();
            let whole =
                RealSchur::with_options(&a, SchurOptions::default().with_block_triangular(false))
                    .unwrap();
            assert_backward(&a, &split, 50.0);
            assert_backward(&a, &whole, 50.0);
            assert_eq!(whole.block_starts(), &[0, n]);
            // Detected blocks: the same multiset of sizes (the order is one topological order).
            let mut got: Vec<usize> = split
                .block_starts()
                .windows(2)
                .map(|w| w[1] - w[0])
                .collect();
            let mut want = sizes.to_vec();
            got.sort_unstable();
            want.sort_unstable();
            assert_eq!(got, want, "block sizes of {sizes:?}");
            assert_eigs_close(&sorted_eigs(&split), &mut block_eigs, 1e-9 * a.norm());
            let q = common::psd(&mut r, n, 2);
            let x = split.solve_lyapunov(&q).unwrap();
            let xr = common::kron_lyapunov(&a, &q);
            assert!((&x - &xr).norm() <= 1e-10 * xr.norm(), "{sizes:?}");
            assert!(common::lyap_residual(&a, &x, &q) <= 1e-14);
            let xa = split.solve_lyapunov_adjoint(&q).unwrap();
            let xar = common::kron_lyapunov(&a.transpose(), &q);
            assert!((&xa - &xar).norm() <= 1e-10 * xar.norm(), "{sizes:?}");
        }
    }
}

#[test]
fn block_triangular_splitting_with_balancing_and_iteration_cap() {
    let mut r = common::rng(7);
    let a = hidden_block_triangular(&mut r, &[6, 1, 3]);
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(10, |i, _| {
        10f64.powi(i as i32 - 5)
    }));
    let di = DMatrix::from_diagonal(&d.diagonal().map(|v| 1.0 / v));
    let bad = &d * &a * &di;
    let s = RealSchur::new_balanced(&bad).unwrap();
    assert_eq!(s.block_starts().len(), 4);
    assert_backward(&bad, &s, 50.0);
    // Lyapunov solves on the split, balanced factorization (both kinds) against Kronecker.
    let q = common::psd(&mut r, 10, 3);
    for (x, xr) in [
        (
            s.solve_lyapunov(&q).unwrap(),
            common::kron_lyapunov(&bad, &q),
        ),
        (
            s.solve_lyapunov_adjoint(&q).unwrap(),
            common::kron_lyapunov(&bad.transpose(), &q),
        ),
    ] {
        assert!(
            (&x - &xr).norm() <= 1e-9 * xr.norm(),
            "{:e}",
            (&x - &xr).norm() / xr.norm()
        );
    }
    // The iteration budget is shared by the blocks: a zero budget fails on the first block
    // that needs an iteration, naming a row inside the matrix.
    match RealSchur::with_max_iterations(&a, 0) {
        Err(LtiError::SchurNoConvergence {
            n: 10,
            iterations: 0,
            row,
        }) => assert!(row < 10),
        other => panic!("expected SchurNoConvergence, got {other:?}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(24)))]
    #[test]
    fn prop_block_triangular_random_patterns(
        seed in 0u64..1000,
        sizes in proptest::collection::vec(1usize..6, 1..6),
    ) {
        let mut r = common::rng(seed);
        let (a, mut block_eigs) = hidden_block_triangular_with_blocks(&mut r, &sizes);
        let s = RealSchur::new(&a).unwrap();
        let whole = RealSchur::with_options(&a, SchurOptions::default().with_block_triangular(false)).unwrap();
        assert_backward(&a, &s, 50.0);
        assert_backward(&a, &whole, 50.0);
        assert_eigs_close(&sorted_eigs(&s), &mut block_eigs, 1e-9 * a.norm().max(1.0));
        // Never more blocks than the construction has (a random dense block is irreducible).
        prop_assert!(s.block_starts().len() - 1 <= sizes.len());
    }
}
